#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include <tbb/task_arena.h>

#include "dexsynth/core/error.h"
#include "dexsynth/core/parallel.h"
#include "dexsynth/dro/refine.h"
#include "dexsynth/energies/grasp_energy.h"
#include "dexsynth/energies/hand_collision.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dro_internal.h"

namespace dexsynth::dro {

RefineInput RefineInput::matrix(Eigen::MatrixXd distances, Points3 object_W, std::vector<int> rows) {
  RefineInput input;
  input.kind = Kind::kMatrix;
  input.distances = std::move(distances);
  input.object_W = std::move(object_W);
  input.rows = std::move(rows);
  return input;
}

RefineInput RefineInput::points(Points3 points_W, std::vector<int> rows) {
  RefineInput input;
  input.kind = Kind::kPoints;
  input.points_W = std::move(points_W);
  input.rows = std::move(rows);
  return input;
}

RefineInput RefineInput::configuration(Eigen::VectorXd q_full) {
  RefineInput input;
  input.kind = Kind::kConfiguration;
  input.q_full = std::move(q_full);
  return input;
}

SynthesisOptions refinement_synthesis_defaults() {
  SynthesisOptions options;
  options.nlopt.relative_x_tolerance = 1e-4;
  return options;
}

SynthesisResult RefineResult::as_synthesis_result() const {
  SynthesisResult result;
  for (const RefinedGrasp& refined : grasps) result.grasps.push_back(refined.grasp);
  result.term_names = term_names;
  result.seconds = seconds;
  return result;
}

namespace internal {

constexpr double kDegree = M_PI / 180.0;

Refiner::Refiner(const HandModel& hand_in, const SynthesisObject& object_in, const RefineOptions& options_in)
    : hand(hand_in), object(object_in), options(options_in), palm(estimate_palm_frame(hand_in)) {
  const SynthesisOptions& synthesis = options.synthesis;
  require_input(options.target_weight >= 0 && std::isfinite(options.target_weight),
                "refine: target_weight must be a finite number >= 0");
  require_input(options.contact_passes >= 1, "refine: contact_passes must be >= 1");
  require_input(!hand.finger_tips().empty(), "refine: hand '" + hand.name() + "' has no fingertips");
  if (synthesis.solver == RefinementSolver::kNlopt) check_nlopt_algorithm(synthesis.nlopt.algorithm);
  if (synthesis.link_penetration) link_penetration = LinkPenetration::of(hand, object);
  candidates = synthesis_contact_candidates(hand, synthesis);
}

GraspEnergy Refiner::energy(const std::optional<PalmConstraint>& palm_constraint,
                            const std::optional<TableConstraint>& table,
                            std::shared_ptr<const EnergyTerm> target) const {
  // The terms of `synthesize` with these constraints, then the targets.
  SynthesisOptions synthesis = options.synthesis;
  synthesis.palm = palm_constraint;
  synthesis.table = table;
  GraspEnergy energy =
      build_synthesis_energy(hand, object, palm, synthesis, link_penetration ? &*link_penetration : nullptr);
  if (target) energy.add(std::move(target), options.target_weight);
  return energy;
}

std::vector<std::string> Refiner::term_names(const std::optional<PalmConstraint>& palm_constraint,
                                             const std::optional<TableConstraint>& table, bool target) const {
  std::shared_ptr<const EnergyTerm> term;
  if (target) term = std::make_shared<TargetPointTerm>(std::vector<LinkPoint>{}, Points3(0, 3));
  return energy(palm_constraint, table, term).term_names();
}

void Refiner::check(const RefineInput& input, const std::string& where) const {
  switch (input.kind) {
    case RefineInput::Kind::kMatrix: {
      check_matrix(hand, input.distances, input.object_W, input.rows, where);
      // A cloud of another object (or another frame) would multilaterate fine and grasp nothing.
      int near = 0;
      std::vector<double> distance;
      for (Eigen::Index j = 0; j < input.object_W.rows(); ++j) {
        distance.push_back(
            std::abs(object.field.signed_distance(input.object_W.row(j).transpose(), nullptr, nullptr)));
        if (distance.back() <= 0.01) ++near;
      }
      std::nth_element(distance.begin(), distance.begin() + distance.size() / 2, distance.end());
      require_input(near >= 0.9 * input.object_W.rows(),
                    where + ": object_points do not match the object: " + std::to_string(near) + " of " +
                        std::to_string(input.object_W.rows()) +
                        " lie within 1 cm of its surface (at least 90 % must; median distance " +
                        std::to_string(1000 * distance[distance.size() / 2]) + " mm)");
      break;
    }
    case RefineInput::Kind::kPoints: {
      const Eigen::Index expected =
          input.rows.empty() ? hand.point_cloud().size() : static_cast<Eigen::Index>(input.rows.size());
      require_input(input.points_W.rows() == expected,
                    where + ": points has " + std::to_string(input.points_W.rows()) + " rows, hand '" +
                        hand.name() + "' needs " + std::to_string(expected));
      require_input(input.points_W.allFinite(), where + ": points has a NaN or infinite coordinate");
      for (int row : input.rows)
        require_input(row >= 0 && row < hand.point_cloud().size(),
                      where + ": robot_indices holds " + std::to_string(row) + ", outside the cloud");
      break;
    }
    case RefineInput::Kind::kConfiguration:
      require_input(input.q_full.size() == hand.num_full(),
                    where + ": q has " + std::to_string(input.q_full.size()) + " values, hand '" +
                        hand.name() + "' needs " + std::to_string(hand.num_full()));
      require_input(input.q_full.allFinite(), where + ": q has a NaN or infinite value");
      break;
  }
}

Recovery Refiner::recover(const RefineInput& input) const {
  if (input.kind == RefineInput::Kind::kConfiguration) return {};
  const Points3 points = input.kind == RefineInput::Kind::kMatrix
                             ? multilaterate(input.distances, input.object_W, options.multilateration)
                             : input.points_W;
  return recover_pose(hand, points, input.rows, options.recovery, options.synthesis);
}

std::vector<int> Refiner::nearest_contacts(const Eigen::VectorXd& q, HandData& data) const {
  forward_kinematics(hand, data, hand.full_from_independent(q));
  return candidates.nearest_to_surface(data, object.field);
}

RefinedGrasp Refiner::run(const RefineInput& input, const Recovery& recovery,
                          const std::optional<PalmConstraint>& palm_constraint,
                          const std::optional<TableConstraint>& table,
                          const Eigen::VectorXd* start_override) const {
  RefinedGrasp out;
  out.recovery = recovery;
  out.start_q_full = start_override                                    ? *start_override
                     : input.kind == RefineInput::Kind::kConfiguration ? input.q_full
                                                                       : recovery.q_full;
  const SynthesisOptions& synthesis = options.synthesis;
  HandData data(hand);

  // The target term: the recovered points, or the start's own cloud for a configuration.
  std::shared_ptr<const EnergyTerm> target;
  if (options.target_weight > 0) {
    const HandPointCloud& cloud = hand.point_cloud();
    std::vector<LinkPoint> points;
    Points3 targets;
    if (input.kind == RefineInput::Kind::kConfiguration || start_override) {
      targets = robot_points(hand, out.start_q_full);
      for (int k = 0; k < cloud.size(); ++k) points.push_back({cloud.link[k], cloud.p_L.row(k).transpose()});
    } else {
      targets = recovery.points_W;
      for (Eigen::Index i = 0; i < targets.rows(); ++i) {
        const int k = input.rows.empty() ? static_cast<int>(i) : input.rows[i];
        points.push_back({cloud.link[k], cloud.p_L.row(k).transpose()});
      }
    }
    target = std::make_shared<TargetPointTerm>(points, targets);
  }
  const GraspEnergy grasp_energy = energy(palm_constraint, table, target);

  const Eigen::VectorXd lower = hand.independent_lower(), upper = hand.independent_upper();
  Eigen::VectorXd q = hand.independent_from_full(out.start_q_full).cwiseMax(lower).cwiseMin(upper);
  std::vector<int> choice = nearest_contacts(q, data);
  GraspEnergy::Evaluation current;
  grasp_energy.evaluate(q, candidates.select(choice), data, current, false);
  out.start_energy = current.value;
  SynthesizedGrasp& grasp = out.grasp;
  grasp.seed = synthesis.seed;
  grasp.explore_energy = current.value;
  if (synthesis.solver != RefinementSolver::kExploreOnly) {
    for (int pass = 0; pass < options.contact_passes; ++pass) {
      const GraspProblem problem(grasp_energy, candidates.select(choice));
      const SolveSummary summary = synthesis.solver == RefinementSolver::kIpopt
                                       ? solve_with_ipopt(problem, q, synthesis.ipopt).summary
                                       : solve_with_nlopt(problem, q, synthesis.nlopt);
      if (pass == 0) {
        grasp.summary = summary;
      } else {
        // One summary for all passes: counts and times add up, status and energies are the last pass's.
        const SolveSummary first = grasp.summary;
        grasp.summary = summary;
        grasp.summary.iterations += first.iterations;
        grasp.summary.evaluations += first.evaluations;
        grasp.summary.seconds += first.seconds;
        grasp.summary.cpu_seconds += first.cpu_seconds;
        grasp.summary.initial_energy = first.initial_energy;
      }
      if (summary.final_energy <= current.value || !std::isfinite(current.value)) q = summary.q;
      grasp_energy.evaluate(q, candidates.select(choice), data, current, false);
      // Contacts chosen again at the solution; a changed set is solved again from there.
      const std::vector<int> next = nearest_contacts(q, data);
      if (next == choice || pass + 1 == options.contact_passes) break;
      choice = next;
      grasp_energy.evaluate(q, candidates.select(choice), data, current, false);
    }
  }
  const std::vector<LinkPoint> contacts = candidates.select(choice);
  grasp_energy.evaluate(q, contacts, data, current, false);
  grasp.q_full = hand.full_from_independent(q);
  grasp.energy = current.value;
  grasp.terms = current.term_values;
  grasp.contacts = choice;
  out.ranking_energy = current.value;
  if (target) out.ranking_energy -= current.term_values.back();
  grasp.summary.final_terms = current.term_values;
  grasp.summary.final_energy = current.value;
  grasp.summary.q = q;
  measure_contact_gap_and_penetration(hand, object.field, contacts, data, grasp);
  add_closing_poses(hand, object.field, contacts, options.synthesis.closing_poses, grasp);
  return out;
}

std::optional<PalmConstraint> Refiner::palm_constraint() const { return options.synthesis.palm; }
std::optional<TableConstraint> Refiner::table_constraint() const { return options.synthesis.table; }

}  // namespace internal

RefinedGrasp refine(const HandModel& hand, const SynthesisObject& object, const RefineInput& input,
                    const RefineOptions& options) {
  const internal::Refiner refiner(hand, object, options);
  refiner.check(input, "refine input");
  return refiner.run(input, refiner.recover(input), refiner.palm_constraint(), refiner.table_constraint());
}

RefineResult refine_batch(const HandModel& hand, const SynthesisObject& object,
                          const std::vector<RefineInput>& inputs, const RefineOptions& options) {
  const auto begin = std::chrono::steady_clock::now();
  const internal::Refiner refiner(hand, object, options);
  for (size_t i = 0; i < inputs.size(); ++i) refiner.check(inputs[i], "refine input " + std::to_string(i));
  RefineResult result;
  result.term_names =
      refiner.term_names(refiner.palm_constraint(), refiner.table_constraint(), options.target_weight > 0);
  result.grasps.resize(inputs.size());
  tbb::task_arena arena(options.synthesis.threads > 0 ? options.synthesis.threads
                                                      : tbb::task_arena::automatic);
  arena.execute([&] {
    parallel_for_each_index(size_t{0}, inputs.size(), [&](size_t i) {
      result.grasps[i] = refiner.run(inputs[i], refiner.recover(inputs[i]), refiner.palm_constraint(),
                                     refiner.table_constraint());
    });
  });
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  return result;
}

}  // namespace dexsynth::dro
