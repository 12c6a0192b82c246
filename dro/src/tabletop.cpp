#include <chrono>
#include <cmath>

#include <tbb/task_arena.h>
#include <Eigen/Geometry>

#include "dexsynth/core/error.h"
#include "dexsynth/core/hash.h"
#include "dexsynth/core/parallel.h"
#include "dexsynth/dro/refine.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dro_internal.h"

namespace dexsynth::dro {
namespace {

/// `count` unit vectors from `from` to `to` along the great circle (slerp), ends included.
std::vector<Eigen::Vector3d> slerp_directions(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                                              int count) {
  const Eigen::Quaterniond turn = Eigen::Quaterniond::FromTwoVectors(from, to);
  std::vector<Eigen::Vector3d> directions;
  for (int i = 0; i < count; ++i) {
    const double t = count > 1 ? static_cast<double>(i) / (count - 1) : 0.0;
    directions.push_back((Eigen::Quaterniond::Identity().slerp(t, turn) * from).normalized());
  }
  return directions;
}

/// q_full with the base turned about `centre_W` by R_W (the fingers unchanged).
Eigen::VectorXd turned(const HandModel& hand, const Eigen::VectorXd& q_full, const Eigen::Matrix3d& R_W,
                       const Eigen::Vector3d& centre_W) {
  HandData data(hand);
  forward_kinematics(hand, data, q_full);
  Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
  turn.linear() = R_W;
  turn.translation() = centre_W - R_W * centre_W;
  const Eigen::Isometry3d X_WB = turn * data.X_WL[hand.base_link()];
  Eigen::VectorXd q = q_full;
  q.head<3>() = X_WB.translation();
  q.segment<3>(3) = X_WB.linear().eulerAngles(0, 1, 2);
  return q;
}

}  // namespace

TabletopResult tabletop(const HandModel& hand, const SynthesisObject& object,
                        const std::vector<RefineInput>& inputs, const TabletopOptions& options) {
  const auto begin = std::chrono::steady_clock::now();
  const int n = options.orientations;
  require_input(n >= 1, "tabletop: orientations must be >= 1");
  require_input(options.top >= 1, "tabletop: top must be >= 1");
  require_input(inputs.empty() || inputs.size() == 1 || static_cast<int>(inputs.size()) == n,
                "tabletop: give no input, one, or one per orientation (" + std::to_string(n) + "), not " +
                    std::to_string(inputs.size()));
  require_input(options.top_down_W.norm() > 1e-9 && options.side_W.norm() > 1e-9,
                "tabletop: the palm directions must be non-zero");
  TabletopResult result;
  result.palm_directions_W =
      slerp_directions(options.top_down_W.normalized(), options.side_W.normalized(), n);
  double height = options.table_height;
  if (std::isnan(height)) {
    require_input(object.surface.points.rows() > 0, "tabletop: the object has no surface samples");
    height = object.surface.points.col(2).minCoeff();
  }
  const TableConstraint table{Eigen::Vector3d::UnitZ(), height};
  auto palm_at = [&](int i) {
    return PalmConstraint{result.palm_directions_W[i], options.palm_cone_degrees};
  };
  const SynthesisOptions& synthesis = options.refine.synthesis;
  result.candidates.grasps.resize(n);
  tbb::task_arena arena(synthesis.threads > 0 ? synthesis.threads : tbb::task_arena::automatic);

  if (inputs.empty()) {
    // No prediction: each orientation's grasp is synthesised under its palm cone (seed's initialiser,
    // exploration and polish), grasp i seeded by (seed, i).
    std::vector<std::string> names;
    arena.execute([&] {
      parallel_for_each_index(0, n, [&](int i) {
        SynthesisOptions one = synthesis;
        one.num_grasps = 1;
        one.first_index = static_cast<std::uint64_t>(i);
        one.threads = 1;
        one.palm = palm_at(i);
        one.table = table;
        one.initial_q_full.clear();
        const SynthesisResult made = synthesize(hand, object, one);
        RefinedGrasp& refined = result.candidates.grasps[i];
        refined.grasp = made.grasps[0];
        refined.start_energy = made.grasps[0].explore_energy;
        refined.ranking_energy = made.grasps[0].energy;
        if (i == 0) names = made.term_names;
      });
    });
    result.candidates.term_names = names;
  } else {
    const internal::Refiner refiner(hand, object, options.refine);
    for (size_t i = 0; i < inputs.size(); ++i)
      refiner.check(inputs[i], "tabletop input " + std::to_string(i));
    result.candidates.term_names = refiner.term_names(palm_at(0), table, options.refine.target_weight > 0);
    // One input: recovered once, then turned about the centre of mass so its palm faces each direction.
    Recovery shared;
    Eigen::VectorXd shared_q;
    Eigen::Vector3d approach_W = Eigen::Vector3d::Zero();
    if (inputs.size() == 1) {
      shared = refiner.recover(inputs[0]);
      shared_q = inputs[0].kind == RefineInput::Kind::kConfiguration ? inputs[0].q_full : shared.q_full;
      HandData data(hand);
      forward_kinematics(hand, data, shared_q);
      approach_W = data.X_WL[refiner.palm.link].linear() * refiner.palm.approach_P;
    }
    arena.execute([&] {
      parallel_for_each_index(0, n, [&](int i) {
        if (inputs.size() == 1) {
          const Eigen::Matrix3d R =
              Eigen::Quaterniond::FromTwoVectors(approach_W, result.palm_directions_W[i]).toRotationMatrix();
          const Eigen::VectorXd start = turned(hand, shared_q, R, object.field.centre_of_mass());
          result.candidates.grasps[i] = refiner.run(inputs[0], shared, palm_at(i), table, &start);
        } else {
          result.candidates.grasps[i] = refiner.run(inputs[i], refiner.recover(inputs[i]), palm_at(i), table);
        }
      });
    });
  }
  std::vector<double> energies;
  for (const RefinedGrasp& grasp : result.candidates.grasps) energies.push_back(grasp.ranking_energy);
  const std::vector<int> order = rank_by_energy(energies);
  result.top.assign(order.begin(), order.begin() + std::min<size_t>(options.top, order.size()));
  result.candidates.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  return result;
}

}  // namespace dexsynth::dro
