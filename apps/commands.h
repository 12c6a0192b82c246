#pragma once
// Each command family registers its subcommands on the top-level app.

#include <CLI/CLI.hpp>

namespace dexsynth::cli {

/// `dexsynth hand info|fk`.
void add_hand_commands(CLI::App& app);
void add_object_commands(CLI::App& app);   ///< `dexsynth object info|sdf|grid-error`
void add_sim_commands(CLI::App& app);      ///< `dexsynth validate|render|heuristic-grasps`
void add_generate_command(CLI::App& app);  ///< `dexsynth generate`
void add_dataset_commands(CLI::App& app);  ///< `dexsynth dataset build|merge|filter|stats|export`
void add_dro_commands(CLI::App& app);      ///< `dexsynth refine`, `dexsynth dro matrix|perturb`

}  // namespace dexsynth::cli
