#pragma once
// The synthesis options of `dexsynth generate` and `dexsynth dataset build` (one set of flags, one
// meaning), and the progress line of long commands.

#include <chrono>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "dexsynth/solver/synthesis.h"

namespace dexsynth::cli {

struct SynthesisArgs {
  std::string solver = "nlopt:LD_SLSQP", palm_direction, distance = "default", contact_file, solid = "mesh";
  int threads = 0, explore_steps = -1, candidates = 24, contact_links = 1;
  double palm_cone = 30.0, table_height = NAN;
  bool link_penetration = true;
  double pregrasp_distance = ClosingPoseOptions{}.pregrasp_distance;
  double squeeze_distance = ClosingPoseOptions{}.squeeze_distance;
  double squeeze_force = ClosingPoseOptions{}.squeeze_force;
  double squeeze_stiffness = ClosingPoseOptions{}.squeeze_stiffness;
  int attempts = RetryOptions{}.max_attempts;
  double retry_piece_depth = RetryOptions{}.max_piece_penetration;
  double retry_wrench = RetryOptions{}.max_wrench_resistance;
  double retry_pregrasp = RetryOptions{}.max_pregrasp_distance;
  std::string retry_check = "simulator";
  double retry_closing_move = RetryOptions{}.max_closing_displacement;
  double retry_closing_turn_degrees = RetryOptions{}.max_closing_rotation * 180.0 / std::numbers::pi;
  std::vector<std::string> ipopt_options, nlopt_options, weights;

  /// --solid mesh+pieces: grasps made against the mesh united with its convex pieces.
  bool solid_with_pieces() const { return solid == "mesh+pieces"; }
};

/// Registers --solver, --palm-direction, --palm-cone, --table, --threads, --explore-steps, --candidates,
/// --distance, --ipopt-option, --nlopt-option, --weight, --link-penetration, --contacts.
void add_synthesis_options(CLI::App* command, SynthesisArgs& args);

/// The SynthesisOptions the flags ask for, over `defaults` (num_grasps and seed left to the caller); throws
/// InputError naming the flag.
SynthesisOptions make_synthesis_options(const SynthesisArgs& args, const SynthesisOptions& defaults = {});

/// A progress line on stderr (only on a terminal unless `force`): done / total, rate, ETA, a label.
class ProgressLine {
 public:
  ProgressLine(std::string what, std::string unit, bool enabled);
  void update(long done, long total, const std::string& label = "");
  void finish();

 private:
  std::string what_, unit_;
  bool enabled_;
  long first_done_ = -1;
  std::chrono::steady_clock::time_point begin_, last_;
};

/// Whether progress should be shown: stderr is a terminal and --quiet was not given, or --progress was.
bool show_progress(bool quiet, bool forced);

}  // namespace dexsynth::cli
