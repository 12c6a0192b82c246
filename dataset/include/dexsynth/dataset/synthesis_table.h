#pragma once
// What synthesis produces, as the per-grasp columns of a grasp file or dataset chunk (docs/FORMAT.md),
// and the object as synthesis reads it. Shared by `dexsynth generate` and `dexsynth dataset build`.

#include <filesystem>
#include <memory>
#include <string>

#include "dexsynth/energies/object_model_field.h"
#include "dexsynth/geometry/object_model.h"
#include "dexsynth/io/hdf5_table.h"
#include "dexsynth/solver/options_json.h"
#include "dexsynth/solver/synthesis.h"

namespace dexsynth {

/// Per grasp: q (n x num_full), seed (uint64), energy, energy_terms (n x terms, attribute term_names) and
/// energy_<term> for each, explore_energy, max_contact_distance, max_penetration, solver_initial_energy,
/// solver_final_energy, solver_iterations, solver_converged, solver_status, contacts
/// (n x fingers, candidate index). Root attributes: joint_names, hand, term_names.
Table synthesis_table(const HandModel& hand, const SynthesisResult& result);

/// MuJoCo's depths of one hand in one object's scene (the strict protocol's), and its closing there, for
/// synthesis's retries (SynthesisObject::simulated_depths, simulated_closing); thread-safe. `hand` must
/// outlive it.
class SimulatedPenetrationCheck {
 public:
  SimulatedPenetrationCheck(const HandModel& hand, const ObjectModel& object);
  ~SimulatedPenetrationCheck();
  SimulatedDepths depths(const Eigen::VectorXd& q_full) const;
  /// The strict test's own closing of the grasp from q_pregrasp to q_squeeze (validate_grasp's first
  /// 0.8 s, ValidateOptions::closing_only).
  SimulatedClosing closing(const Eigen::VectorXd& q_full, const Eigen::VectorXd& q_pregrasp,
                           const Eigen::VectorXd& q_squeeze) const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// The check synthesis's retries read for `hand` in `object` where `options` ask for it
/// (RetryOptions::simulator_depths, max_attempts > 1), else null.
/// Builds the scene (a second or two on hands with many meshes).
std::shared_ptr<const SimulatedPenetrationCheck> retry_check(const HandModel& hand, const ObjectModel& object,
                                                             const SynthesisOptions& options);
/// As SynthesisObject::simulated_depths (null for a null check).
std::function<SimulatedDepths(const Eigen::VectorXd&)> depths_function(
    std::shared_ptr<const SimulatedPenetrationCheck> check);
/// As SynthesisObject::simulated_closing (null for a null check).
std::function<SimulatedClosing(const Eigen::VectorXd&, const Eigen::VectorXd&, const Eigen::VectorXd&)>
closing_function(std::shared_ptr<const SimulatedPenetrationCheck> check);

/// An object loaded for synthesis: the model, its distance field and 4096 surface samples.
struct SynthesisTarget {
  std::unique_ptr<ObjectModel> model;
  std::unique_ptr<ObjectModelField> field;
  SurfaceSamples surface;
  /// Null, or the simulator's depths for the hand being synthesised (prepare_retries).
  std::shared_ptr<const SimulatedPenetrationCheck> simulator;
  bool simulator_closing = false;  ///< the retries also read the simulator's closing (prepare_retries)
  /// With the model's convex pieces, which the simulator collides with (SynthesisObject::simulated_pieces),
  /// and the simulator's depths and closing where prepare_retries made them.
  SynthesisObject view() const;
  /// Where `options` retry with the simulator's depths (retry_check): the retries of synthesis for `hand`
  /// (which must outlive this target) then check MuJoCo's own depths of the hand in the object and in
  /// itself, as the strict test does, instead of their probes, and (RetryOptions::checks_closing) its
  /// closing. Otherwise the probes.
  void prepare_retries(const HandModel& hand, const SynthesisOptions& options) {
    simulator = retry_check(hand, *model, options);
    simulator_closing = options.retry.checks_closing();
  }
};

/// The object of `source`, a mesh file or a procedural spec (sphere:0.04), in the frame synthesis uses.
ObjectModel load_object_model(const std::string& source, const ObjectOptions& options = {});

/// `source` is a mesh file or a procedural spec; `distance` is default|cached|exact|analytic; the
/// surface samples come from `seed`. A non-empty `grid_file` caches the distance grid there.
/// `solid_with_pieces`: the distance is to the mesh united with its convex pieces (ObjectOptions); a
/// procedural shape's analytic distance ignores it.
SynthesisTarget load_synthesis_target(const std::string& source, const std::string& distance,
                                      std::uint64_t seed, const std::filesystem::path& grid_file = {},
                                      bool solid_with_pieces = false);

}  // namespace dexsynth
