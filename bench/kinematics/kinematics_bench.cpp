// Forward kinematics and Jacobians, dexsynth against MuJoCo 2.2.2 on the same URDF (loaded as in
// tests/kinematics/test_mujoco_fk.cpp, through tests/support/mujoco_urdf.h), for Allegro (left) and
// Shadow (right). Per hand, side by side:
//   Fk            dexsynth forward_kinematics            | MuJoCo qpos copy + mj_kinematics
//   FkJacobians20 ... + 20 translational point Jacobians | ... + mj_comPos + 20 x (point to world, mj_jac)
//   PointCloudFk  ... + posed_point_cloud (512 points)   | ... + 512 points mapped by xmat / xpos
// Each iteration takes the next configuration of a pre-generated seeded table. dexsynth's Jacobians have the
// six virtual base columns too (MuJoCo's model has no base joints); both fill one 3 x nv block per point.
//
// Run: DEXSYNTH_ASSETS=/work/shared/assets build/bench/kinematics/kinematics_bench
//        --benchmark_repetitions=10 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>
#include <Eigen/Core>

#include "bench_support.h"
#include "dexsynth/core/random.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dexsynth/kinematics/hand_model.h"
#include "support/mujoco_urdf.h"

namespace dexsynth {
namespace {

constexpr int kTableSize = 1024;  // a power of two: the next row is (i + 1) & (kTableSize - 1)
constexpr int kJacobianPoints = 20;

struct HandFixture {
  explicit HandFixture(const std::filesystem::path& urdf)
      : model(HandModel::from_urdf(urdf)),
        data(model),
        mj_model(testing::load_mujoco_urdf(urdf)),
        mj_data(testing::make_mujoco_data(mj_model.get())),
        map(testing::correspond(model, mj_model.get())) {
    Random random(7);
    const Eigen::VectorXd lower = model.independent_lower(), upper = model.independent_upper();
    for (int row = 0; row < kTableSize; ++row) {
      Eigen::VectorXd q(model.num_independent());
      for (int i = 0; i < q.size(); ++i)
        q[i] = random.uniform(std::isfinite(lower[i]) ? lower[i] : -M_PI,
                              std::isfinite(upper[i]) ? upper[i] : M_PI);
      for (int i = 0; i < 3; ++i) q[i] = random.uniform(-0.3, 0.3);
      q_full.push_back(model.full_from_independent(q));
      std::vector<mjtNum> qpos(mj_model->qpos0, mj_model->qpos0 + mj_model->nq);
      for (int k = 0; k < model.num_full(); ++k)
        if (map.qpos_of_full[k] >= 0) qpos[map.qpos_of_full[k]] = q_full.back()[k];
      mj_qpos.push_back(std::move(qpos));
    }
    choose_jacobian_points();
    for (int k = 0; k < model.point_cloud().size(); ++k)
      cloud_body.push_back(map.body_of_link[model.point_cloud().link[k]]);
    J_WP.assign(kJacobianPoints, Eigen::Matrix3Xd::Zero(3, model.num_full()));
    mj_jacp.assign(static_cast<size_t>(kJacobianPoints) * 3 * mj_model->nv, 0.0);
    mj_cloud.resize(model.point_cloud().size(), 3);
  }

  /// 20 points of the robot point cloud on the finger links (links whose subtree holds exactly one
  /// fingertip), evenly spaced in cloud order, which is grouped by link: they spread over the fingers.
  void choose_jacobian_points() {
    std::vector<int> tips_below(model.num_links(), 0);
    for (const FingerTip& tip : model.finger_tips())
      for (int link = tip.tip_link; link >= 0; link = model.link(link).parent) ++tips_below[link];
    const HandPointCloud& cloud = model.point_cloud();
    std::vector<int> on_fingers;
    for (int k = 0; k < cloud.size(); ++k)
      if (tips_below[cloud.link[k]] == 1 && !model.link(cloud.link[k]).is_virtual) on_fingers.push_back(k);
    if (on_fingers.size() < kJacobianPoints) throw std::runtime_error("too few cloud points on finger links");
    for (int j = 0; j < kJacobianPoints; ++j) {
      const int k = on_fingers[j * on_fingers.size() / kJacobianPoints];
      point_link.push_back(cloud.link[k]);
      point_body.push_back(map.body_of_link[cloud.link[k]]);
      p_LP.emplace_back(cloud.p_L.row(k).transpose());
    }
  }

  int next(int& row) const { return row = (row + 1) & (kTableSize - 1); }

  HandModel model;
  HandData data;
  testing::MjModelPtr mj_model;
  testing::MjDataPtr mj_data;
  testing::MujocoCorrespondence map;
  std::vector<Eigen::VectorXd> q_full;       // the table, dexsynth's layout
  std::vector<std::vector<mjtNum>> mj_qpos;  // the same configurations in MuJoCo's qpos layout
  std::vector<int> point_link, point_body;
  std::vector<Eigen::Vector3d> p_LP;
  std::vector<Eigen::Matrix3Xd> J_WP;
  std::vector<mjtNum> mj_jacp;
  std::vector<int> cloud_body;
  Points3 mj_cloud;
};

HandFixture& fixture(const std::string& label) {
  static std::map<std::string, std::unique_ptr<HandFixture>> cache;
  auto found = cache.find(label);
  if (found != cache.end()) return *found->second;
  const std::filesystem::path hands = bench::shared_assets() / "hands";
  const std::filesystem::path urdf = label == "allegro_left" ? hands / "allegro_hand/allegro_hand_left.urdf"
                                                             : hands / "shadow_hand/shadow_hand_right.urdf";
  return *cache.emplace(label, std::make_unique<HandFixture>(urdf)).first->second;
}

void dexsynth_fk(benchmark::State& state, const std::string& label) {
  HandFixture& f = fixture(label);
  int row = 0;
  for (auto _ : state) {
    forward_kinematics(f.model, f.data, f.q_full[f.next(row)]);
    benchmark::DoNotOptimize(f.data.X_WL.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}

void mujoco_fk(benchmark::State& state, const std::string& label) {
  HandFixture& f = fixture(label);
  const mjModel* m = f.mj_model.get();
  mjData* d = f.mj_data.get();
  int row = 0;
  for (auto _ : state) {
    mju_copy(d->qpos, f.mj_qpos[f.next(row)].data(), m->nq);
    mj_kinematics(m, d);
    benchmark::DoNotOptimize(d->xpos);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}

void dexsynth_fk_jacobians(benchmark::State& state, const std::string& label) {
  HandFixture& f = fixture(label);
  int row = 0;
  for (auto _ : state) {
    forward_kinematics(f.model, f.data, f.q_full[f.next(row)]);
    for (int j = 0; j < kJacobianPoints; ++j)
      point_jacobian(f.model, f.data, f.point_link[j], f.p_LP[j], f.J_WP[j], Coordinates::kFull);
    benchmark::DoNotOptimize(f.J_WP.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}

void mujoco_fk_jacobians(benchmark::State& state, const std::string& label) {
  HandFixture& f = fixture(label);
  const mjModel* m = f.mj_model.get();
  mjData* d = f.mj_data.get();
  int row = 0;
  for (auto _ : state) {
    mju_copy(d->qpos, f.mj_qpos[f.next(row)].data(), m->nq);
    mj_kinematics(m, d);
    mj_comPos(m, d);
    for (int j = 0; j < kJacobianPoints; ++j) {
      const int body = f.point_body[j];
      mjtNum p_W[3];
      mju_rotVecMat(p_W, f.p_LP[j].data(), d->xmat + 9 * body);
      mju_addTo3(p_W, d->xpos + 3 * body);
      mj_jac(m, d, f.mj_jacp.data() + static_cast<size_t>(j) * 3 * m->nv, nullptr, p_W, body);
    }
    benchmark::DoNotOptimize(f.mj_jacp.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}

void dexsynth_point_cloud(benchmark::State& state, const std::string& label) {
  HandFixture& f = fixture(label);
  int row = 0;
  for (auto _ : state) {
    forward_kinematics(f.model, f.data, f.q_full[f.next(row)]);
    Points3 p_W = posed_point_cloud(f.model, f.data);
    benchmark::DoNotOptimize(p_W.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}

void mujoco_point_cloud(benchmark::State& state, const std::string& label) {
  HandFixture& f = fixture(label);
  const mjModel* m = f.mj_model.get();
  mjData* d = f.mj_data.get();
  const HandPointCloud& cloud = f.model.point_cloud();
  int row = 0;
  for (auto _ : state) {
    mju_copy(d->qpos, f.mj_qpos[f.next(row)].data(), m->nq);
    mj_kinematics(m, d);
    for (int k = 0; k < cloud.size(); ++k) {
      const int body = f.cloud_body[k];
      const Eigen::Vector3d p_L = cloud.p_L.row(k).transpose();
      mjtNum p_W[3];
      mju_rotVecMat(p_W, p_L.data(), d->xmat + 9 * body);
      mju_addTo3(p_W, d->xpos + 3 * body);
      f.mj_cloud.row(k) << p_W[0], p_W[1], p_W[2];
    }
    benchmark::DoNotOptimize(f.mj_cloud.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}

void register_benchmarks() {
  using Function = void (*)(benchmark::State&, const std::string&);
  const std::pair<const char*, Function> pairs[][2] = {
      {{"Fk", dexsynth_fk}, {"Fk", mujoco_fk}},
      {{"FkJacobians20", dexsynth_fk_jacobians}, {"FkJacobians20", mujoco_fk_jacobians}},
      {{"PointCloudFk512", dexsynth_point_cloud}, {"PointCloudFk512", mujoco_point_cloud}},
  };
  for (const std::string label : {"allegro_left", "shadow_right"}) {
    for (const auto& pair : pairs) {
      const char* implementation[2] = {"dexsynth", "mujoco"};
      for (int i = 0; i < 2; ++i) {
        const std::string name = std::string(pair[i].first) + "/" + label + "/" + implementation[i];
        benchmark::RegisterBenchmark(name.c_str(), pair[i].second, label);
      }
    }
  }
}

}  // namespace
}  // namespace dexsynth

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  dexsynth::register_benchmarks();
  try {
    benchmark::RunSpecifiedBenchmarks();
  } catch (const std::exception& error) {
    std::cerr << "kinematics_bench: " << error.what() << "\n";
    return 1;
  }
  benchmark::Shutdown();
  return 0;
}
