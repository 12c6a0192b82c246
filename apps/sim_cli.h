#pragma once
// The protocol flags of `dexsynth validate|render|heuristic-grasps` and `dexsynth dataset filter`, and
// their --no-fastpaths.

#include <cmath>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "dexsynth/sim/protocol.h"
#include "dexsynth/sim/validator.h"

namespace dexsynth::cli {

struct ProtocolArgs {
  std::string protocol = "paper";
  double density = NAN, mass = NAN;  ///< NaN: not given
  std::vector<std::string> overrides;
  bool ignore_closing_poses = false;
};

/// Registers --protocol, --density, --mass, --override and a footer listing every preset's constants.
void add_protocol_options(CLI::App* command, ProtocolArgs& args);
Protocol make_protocol(const ProtocolArgs& args);
/// The controller overrides; throws UsageError naming a malformed --override.
ValidateOptions make_validate_options(const ProtocolArgs& args);

/// Registers --no-fastpaths: MuJoCo's own code instead of dexsynth's faster evaluation of it
/// (dexsynth/sim/fast_paths.h; the same results), as DEXSYNTH_NO_FASTPATHS=1 does.
void add_fast_paths_flag(CLI::App* command, bool& no_fast_paths);
/// Switches the fast paths off where --no-fastpaths was given; to be called before any scene is built.
void apply_fast_paths_flag(bool no_fast_paths);

}  // namespace dexsynth::cli
