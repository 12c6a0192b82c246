// Validations per second per core: one thread runs validate_grasp on a fixed set of grasps (each iteration
// the next one), per hand and protocol. Grasps: the demo hand's analytic enclosing grasp of a cylinder;
// for the shared hands, place_and_close around the ContactDB `spheremedium` at 8 seeded orientations (so
// the mix of held and dropped grasps is what the heuristic gives). items_per_second is validations per
// second on one core; the `held` counter is the fraction of the set that succeeded.
//
// Run: DEXSYNTH_ASSETS=/work/shared/assets build/bench/sim/sim_bench --benchmark_repetitions=3
//        --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <map>
#include <memory>

#include "bench_support.h"
#include "dexsynth/core/random.h"
#include "dexsynth/sim/closing.h"
#include "dexsynth/sim/collision.h"
#include "dexsynth/sim/validator.h"
#include "sim_fixtures.h"

namespace dexsynth {
namespace {

struct Fixture {
  std::unique_ptr<HandModel> hand;
  SimObject object;
  std::unique_ptr<SimScene> scene;
  std::unique_ptr<SimData> data;
  std::vector<Eigen::VectorXd> grasps;
  double held = 0.0;
};

std::filesystem::path hand_urdf(const std::string& label) {
  const auto hands = bench::shared_assets() / "hands";
  if (label == "demo") return std::filesystem::path(DEXSYNTH_SOURCE_DIR) / "assets/demo_hand/demo_hand.urdf";
  if (label == "allegro") return hands / "allegro_hand/allegro_hand_left.urdf";
  if (label == "shadow") return hands / "shadow_hand/shadow_hand_right.urdf";
  if (label == "leap") return hands / "leap_hand/leap_hand_right.urdf";
  if (label == "barrett") return hands / "barrett_hand/bhand_model.urdf";
  return hands / "inspire_hand/inspire_hand_right.urdf";
}

Fixture& fixture(const std::string& label, const std::string& protocol, bool predefined_pairs) {
  static std::map<std::string, std::unique_ptr<Fixture>> cache;
  std::unique_ptr<Fixture>& f = cache[label + "/" + protocol + (predefined_pairs ? "" : "/broadphase")];
  if (f) return *f;
  f = std::make_unique<Fixture>();
  f->hand = std::make_unique<HandModel>(HandModel::from_urdf(hand_urdf(label)));
  f->object = label == "demo" ? testing::cylinder_object_along_y(0.022, 0.07)
                              : load_sim_object(bench::shared_assets() / "objects/contactdb/spheremedium");
  SceneOptions options;
  options.predefined_contact_pairs = predefined_pairs;
  f->scene =
      std::make_unique<SimScene>(SimScene::build(*f->hand, f->object, Protocol::preset(protocol), options));
  f->data = std::make_unique<SimData>(*f->scene);
  if (label == "demo") {
    f->grasps.push_back(testing::demo_enclosing_grasp(*f->scene, testing::demo_object_centre(0.022, 0.022)));
  } else {
    Random random(2024);
    for (int g = 0; g < 8; ++g) {
      const Eigen::Vector3d angles(random.uniform(-3.1, 3.1), random.uniform(-1.5, 1.5),
                                   random.uniform(-3.1, 3.1));
      f->grasps.push_back(place_and_close(*f->scene, f->hand->canonical_full_configuration(), angles));
    }
  }
  int held = 0;
  for (const auto& q : f->grasps) held += validate_grasp(*f->scene, *f->data, q).success;
  f->held = static_cast<double>(held) / f->grasps.size();
  return *f;
}

void BM_Validate(benchmark::State& state, const std::string& hand, const std::string& protocol,
                 bool reuse_closing, bool faster_mujoco, bool predefined_pairs) {
  Fixture& f = fixture(hand, protocol, predefined_pairs);
  set_warm_started_convex_collision(faster_mujoco);
  set_simd_blas(faster_mujoco);
  ValidateOptions options;
  options.reuse_closing = reuse_closing;
  size_t next = 0;
  for (auto _ : state) {
    const GraspResult r = validate_grasp(*f.scene, *f.data, f.grasps[next], options);
    benchmark::DoNotOptimize(r.success);
    next = (next + 1) % f.grasps.size();
  }
  set_warm_started_convex_collision(true);
  set_simd_blas(true);
  state.SetItemsProcessed(state.iterations());
  state.counters["held"] = f.held;
}

void register_all() {
  for (const char* hand : {"demo", "allegro", "shadow", "leap", "barrett", "inspire"})
    for (const char* protocol : {"paper", "paper_broadphase", "paper_mujoco_own", "strict",
                                 "strict_mujoco_own", "strict_close_per_direction"}) {
      // strict_close_per_direction: strict with ValidateOptions::reuse_closing off; *_broadphase: the
      // scene without predefined contact pairs (SceneOptions::predefined_contact_pairs), so MuJoCo's
      // broadphase finds them; *_mujoco_own: that, and MuJoCo's own convex collision and BLAS instead of
      // the warm-started collision and the AVX ones (dexsynth/sim/collision.h). All give the same results
      // (tested): they are the befores of those changes.
      const std::string name(protocol);
      const std::string preset = name.substr(0, name.find('_'));
      const bool reuse = name.find("close_per_direction") == std::string::npos;
      const bool warm = name.find("mujoco_own") == std::string::npos;
      const bool pairs = name.find("broadphase") == std::string::npos && warm;
      benchmark::RegisterBenchmark((std::string("Validate/") + hand + "/" + protocol).c_str(), BM_Validate,
                                   std::string(hand), preset, reuse, warm, pairs)
          ->Unit(benchmark::kMillisecond)
          ->Iterations(8)
          ->MeasureProcessCPUTime();
    }
}

}  // namespace
}  // namespace dexsynth

int main(int argc, char** argv) {
  dexsynth::register_all();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
