#include "dexsynth/dataset/synthesis_table.h"

#include <algorithm>
#include <limits>

#include <nlohmann/json.hpp>

#include <tbb/enumerable_thread_specific.h>

#include "dexsynth/core/error.h"
#include "dexsynth/kinematics/hand_model.h"
#include "dexsynth/sim/protocol.h"
#include "dexsynth/sim/scene.h"
#include "dexsynth/sim/sim_object.h"
#include "dexsynth/sim/validator.h"

namespace dexsynth {

Table synthesis_table(const HandModel& hand, const SynthesisResult& result) {
  const int n = static_cast<int>(result.grasps.size());
  const int num_terms = static_cast<int>(result.term_names.size());
  Eigen::MatrixXd q(n, hand.num_full()), terms(n, num_terms);
  Eigen::MatrixXi contacts(n, n > 0 ? static_cast<int>(result.grasps[0].contacts.size()) : 0);
  // Pre-grasp and squeeze when synthesis made them (NaN rows for a grasp that has none).
  const bool with_poses =
      std::any_of(result.grasps.begin(), result.grasps.end(),
                  [](const SynthesizedGrasp& grasp) { return grasp.q_pregrasp.size() > 0; });
  Eigen::MatrixXd q_pregrasp = Eigen::MatrixXd::Constant(with_poses ? n : 0, hand.num_full(),
                                                         std::numeric_limits<double>::quiet_NaN());
  Eigen::MatrixXd q_squeeze = q_pregrasp;
  // No solve times: they differ run to run, and the same seed must give the same bytes.
  std::vector<double> energy, explore_energy, contact_distance, penetration, initial_energy, final_energy;
  std::vector<std::int32_t> iterations, converged, attempt, attempts;
  std::vector<std::uint64_t> seeds;
  std::vector<std::string> status;
  for (int i = 0; i < n; ++i) {
    const SynthesizedGrasp& grasp = result.grasps[i];
    q.row(i) = grasp.q_full.transpose();
    if (with_poses && grasp.q_pregrasp.size() == hand.num_full()) {
      q_pregrasp.row(i) = grasp.q_pregrasp.transpose();
      q_squeeze.row(i) = grasp.q_squeeze.transpose();
    }
    for (int t = 0; t < num_terms; ++t) terms(i, t) = grasp.terms[t];
    for (size_t f = 0; f < grasp.contacts.size(); ++f) contacts(i, static_cast<int>(f)) = grasp.contacts[f];
    seeds.push_back(grasp.seed);
    attempt.push_back(grasp.attempt);
    attempts.push_back(grasp.attempts);
    energy.push_back(grasp.energy);
    explore_energy.push_back(grasp.explore_energy);
    contact_distance.push_back(grasp.max_contact_distance);
    penetration.push_back(grasp.max_penetration);
    initial_energy.push_back(grasp.summary.initial_energy);
    final_energy.push_back(grasp.summary.final_energy);
    iterations.push_back(grasp.summary.iterations);
    converged.push_back(grasp.summary.converged ? 1 : 0);
    status.push_back(grasp.summary.status.empty() ? "explore-only" : grasp.summary.status);
  }
  Table table;
  table.arrays["q"] = Array::from(q);
  if (with_poses) {
    table.arrays["q_pregrasp"] = Array::from(q_pregrasp);
    table.arrays["q_squeeze"] = Array::from(q_squeeze);
  }
  table.arrays["seed"] = Array::from(std::move(seeds));
  table.arrays["synthesis_attempt"] = Array::from(std::move(attempt));
  table.arrays["synthesis_attempts"] = Array::from(std::move(attempts));
  table.arrays["energy"] = Array::from(std::move(energy));
  Array& terms_array = table.arrays["energy_terms"] = Array::from(terms);
  terms_array.attributes["term_names"] = nlohmann::json(result.term_names).dump();
  for (int t = 0; t < num_terms; ++t)
    table.arrays["energy_" + result.term_names[t]] =
        Array::from(std::vector<double>(terms.col(t).data(), terms.col(t).data() + n));
  table.arrays["explore_energy"] = Array::from(std::move(explore_energy));
  table.arrays["max_contact_distance"] = Array::from(std::move(contact_distance));
  table.arrays["max_contact_distance"].attributes["units"] = "m";
  table.arrays["max_penetration"] = Array::from(std::move(penetration));
  table.arrays["max_penetration"].attributes["units"] = "m";
  table.arrays["solver_initial_energy"] = Array::from(std::move(initial_energy));
  table.arrays["solver_final_energy"] = Array::from(std::move(final_energy));
  table.arrays["solver_iterations"] = Array::from(std::move(iterations));
  table.arrays["solver_converged"] = Array::from(std::move(converged));
  table.arrays["solver_status"] = Array::from(std::move(status));
  table.arrays["contacts"] = Array::from(contacts);
  table.string_attributes["joint_names"] = {hand.full_joint_names(), false};
  table.string_attributes["term_names"] = {result.term_names, false};
  table.set_attribute("hand", hand.name());
  return table;
}

namespace {

bool is_procedural(const std::string& source) {
  return !std::filesystem::exists(source) && source.find(':') != std::string::npos;
}

}  // namespace

ObjectModel load_object_model(const std::string& source, const ObjectOptions& options) {
  return is_procedural(source) ? ObjectModel::procedural(ProceduralShape::parse(source), 64, options)
                               : ObjectModel::from_mesh_file(source, options);
}

SynthesisTarget load_synthesis_target(const std::string& source, const std::string& distance,
                                      std::uint64_t seed, const std::filesystem::path& grid_file,
                                      bool solid_with_pieces) {
  ObjectOptions object_options;
  object_options.grid_file = grid_file;
  object_options.solid_with_pieces = solid_with_pieces;
  // Without a run's own file, the user's grid cache: a mesh seen before loads in milliseconds.
  if (grid_file.empty()) object_options.grid_cache_directory = default_grid_cache_directory();
  // A procedural shape's distance is analytic: its grid would be built for nothing.
  if (is_procedural(source) && (distance == "default" || distance == "analytic"))
    object_options.build_grid = false;
  SynthesisTarget target;
  target.model = std::make_unique<ObjectModel>(load_object_model(source, object_options));
  const DistanceMode mode =
      distance == "default"  ? ObjectModelField::default_mode(*target.model)
      : distance == "cached" ? DistanceMode::kCached
      : distance == "exact"  ? DistanceMode::kExact
      : distance == "analytic"
          ? DistanceMode::kAnalytic
          : throw InputError("distance mode '" + distance + "': expected default, cached, exact or analytic");
  target.field = std::make_unique<ObjectModelField>(*target.model, mode);
  Random surface_random(seed ^ 0x5eed5eedULL);
  target.surface = target.model->sample_surface(4096, surface_random);
  return target;
}

struct SimulatedPenetrationCheck::State {
  SimScene scene;
  tbb::enumerable_thread_specific<std::unique_ptr<SimData>> data;  // one mjData per thread

  SimData& local_data() {
    std::unique_ptr<SimData>& local = data.local();
    if (!local) local = std::make_unique<SimData>(scene);
    return *local;
  }
};

SimulatedPenetrationCheck::SimulatedPenetrationCheck(const HandModel& hand, const ObjectModel& object)
    : state_(new State{SimScene::build(hand, sim_object_from_model(object), Protocol::strict()), {}}) {}

SimulatedPenetrationCheck::~SimulatedPenetrationCheck() = default;

SimulatedDepths SimulatedPenetrationCheck::depths(const Eigen::VectorXd& q_full) const {
  const PenetrationDepths depths = penetration_depths(state_->scene, state_->local_data(), q_full);
  return {depths.object, depths.self};
}

SimulatedClosing SimulatedPenetrationCheck::closing(const Eigen::VectorXd& q_full,
                                                    const Eigen::VectorXd& q_pregrasp,
                                                    const Eigen::VectorXd& q_squeeze) const {
  ValidateOptions options;
  options.closing_only = true;
  const ControllerTargets poses{q_pregrasp, q_squeeze};
  const GraspResult r = validate_grasp(state_->scene, state_->local_data(), q_full, options, &poses);
  const bool failed =
      !r.failure.empty() || !std::isfinite(r.closing_displacement) || !std::isfinite(r.closing_rotation);
  return {r.closing_displacement, r.closing_rotation, failed};
}

std::shared_ptr<const SimulatedPenetrationCheck> retry_check(const HandModel& hand, const ObjectModel& object,
                                                             const SynthesisOptions& options) {
  if (!options.retry.simulator_depths || options.retry.max_attempts <= 1) return nullptr;
  return std::make_shared<const SimulatedPenetrationCheck>(hand, object);
}

std::function<SimulatedDepths(const Eigen::VectorXd&)> depths_function(
    std::shared_ptr<const SimulatedPenetrationCheck> check) {
  if (!check) return nullptr;
  return [check](const Eigen::VectorXd& q_full) { return check->depths(q_full); };
}

std::function<SimulatedClosing(const Eigen::VectorXd&, const Eigen::VectorXd&, const Eigen::VectorXd&)>
closing_function(std::shared_ptr<const SimulatedPenetrationCheck> check) {
  if (!check) return nullptr;
  return [check](const Eigen::VectorXd& q_full, const Eigen::VectorXd& q_pregrasp,
                 const Eigen::VectorXd& q_squeeze) { return check->closing(q_full, q_pregrasp, q_squeeze); };
}

SynthesisObject SynthesisTarget::view() const {
  SynthesisObject object{*field, surface, &model->convex_pieces().pieces, depths_function(simulator)};
  if (simulator_closing) object.simulated_closing = closing_function(simulator);
  return object;
}

}  // namespace dexsynth
