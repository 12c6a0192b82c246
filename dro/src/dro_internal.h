#pragma once
// What refine and tabletop share: the per-batch state of a refinement (palm frame, candidates, collision
// hulls) and its steps.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dexsynth/dro/refine.h"
#include "dexsynth/energies/grasp_energy.h"
#include "dexsynth/solver/synthesis.h"

namespace dexsynth::dro::internal {

struct Refiner {
  Refiner(const HandModel& hand, const SynthesisObject& object, const RefineOptions& options);

  /// The energy of `synthesize` with these constraints, plus `target` (null: none) last.
  GraspEnergy energy(const std::optional<PalmConstraint>& palm, const std::optional<TableConstraint>& table,
                     std::shared_ptr<const EnergyTerm> target) const;
  std::vector<std::string> term_names(const std::optional<PalmConstraint>& palm,
                                      const std::optional<TableConstraint>& table, bool target) const;
  /// Throws InputError naming `where` for a bad input.
  void check(const RefineInput& input, const std::string& where) const;
  /// Multilateration and pose recovery (empty for a configuration).
  Recovery recover(const RefineInput& input) const;
  /// Per finger, the candidate nearest the surface at independent q.
  std::vector<int> nearest_contacts(const Eigen::VectorXd& q, HandData& data) const;
  /// The refinement from the recovered (or given, or `start_override`) configuration.
  RefinedGrasp run(const RefineInput& input, const Recovery& recovery,
                   const std::optional<PalmConstraint>& palm, const std::optional<TableConstraint>& table,
                   const Eigen::VectorXd* start_override = nullptr) const;
  std::optional<PalmConstraint> palm_constraint() const;
  std::optional<TableConstraint> table_constraint() const;

  const HandModel& hand;
  const SynthesisObject& object;
  const RefineOptions& options;
  PalmFrame palm;
  std::optional<LinkPenetration> link_penetration;  ///< with options.synthesis.link_penetration
  ContactCandidates candidates;
};

}  // namespace dexsynth::dro::internal
