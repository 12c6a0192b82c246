#pragma once
// Pictures of grasps through MuJoCo's offscreen rendering (OSMesa, headless): the hand's collision
// geometry (what the simulator sees: primitives, and meshes as their convex hulls) and the object's
// convex pieces, from a few camera angles, optionally before and after the success test.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dexsynth/sim/protocol.h"
#include "dexsynth/sim/sim_object.h"
#include "dexsynth/sim/validator.h"

namespace dexsynth {

/// An 8-bit RGB image, rows top to bottom.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  ///< width x height x 3
};

struct RenderOptions {
  int view_width = 400, view_height = 400;  ///< pixels per view
  /// Camera (azimuth, elevation) in degrees per view (MuJoCo's free camera about the object's centre).
  std::vector<std::pair<double, double>> views = {{150.0, -25.0}, {60.0, -20.0}, {-90.0, -60.0}};
  double distance = 0.0;  ///< camera distance, m; 0: from the scene's size
  bool after = false;     ///< add a second row: the state at the end of the protocol's test
};

/// True when dexsynth was built with rendering (DEXSYNTH_WITH_RENDERING).
bool rendering_available();

/// Renders the grasp q_full (object frame = world): one row with one tile per view, and with `after`
/// a second row after running `protocol`'s test on it (the object where the test left it; the test's
/// result is returned in `result` when non-null). `poses` are the grasp's own pre-grasp and squeeze, as
/// validate_grasp takes them, so that the picture shows the test `validate` runs. Throws InputError when
/// rendering is not available or the offscreen context cannot be made.
Image render_grasp(const HandModel& hand, const SimObject& object, const Protocol& protocol,
                   const Eigen::VectorXd& q_full, const RenderOptions& options = {},
                   GraspResult* result = nullptr, const ControllerTargets* poses = nullptr);

/// Writes an RGB PNG (libpng). Throws InputError when the file cannot be written.
void write_png(const std::filesystem::path& path, const Image& image);

}  // namespace dexsynth
