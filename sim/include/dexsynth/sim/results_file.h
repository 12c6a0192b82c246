#pragma once
// The validation results file: the input grasps, one entry per grasp of every GraspResult field, and
// the protocol's constants.
//
// Datasets (n grasps, F = num_full, D = number of force directions, K = num_independent):
//   q (n x F, float64), success (n, uint8), filter_success (n, uint8), failure (n, string),
//   displacement (n x D, m), rotation (n x D, rad; NaN where not run), final_distance (n, m),
//   grasp_penetration, initial_penetration, grasp_self_penetration, initial_self_penetration (n, m; self:
//   NaN without hand self-collision), closing_displacement (n, m), closing_rotation (n, rad; the object at
//   the end of closing, from its start), penetration_flagged (n, uint8),
//   contacts_after_closing, links_in_contact (n, int32), diverged (n, uint8), warnings (n, string,
//   "; "-joined), q_final (n x F, base in the object's final frame), q_outer, q_inner (n x F),
//   closing_direction (n x K, int32: +1, -1, 0).
// Root attributes: joint_names, hand, object, protocol (JSON of every constant), protocol_name,
// object_mass, object_volume, simulator, dexsynth_version.

#include <filesystem>
#include <string>
#include <vector>

#include "dexsynth/io/grasp_file.h"
#include "dexsynth/io/hdf5_table.h"
#include "dexsynth/sim/validator.h"

namespace dexsynth {

/// The per-grasp datasets above (all but q) as table arrays, each name prefixed by `prefix` ("paper/").
Table validation_table(const std::vector<GraspResult>& results, const HandModel& hand,
                       const Protocol& protocol, const std::string& prefix = "");

/// Writes the results file (atomically).
void write_validation_results(const std::filesystem::path& path, const GraspSet& grasps,
                              const std::vector<GraspResult>& results, const SimScene& scene,
                              const std::string& version = "");

}  // namespace dexsynth
