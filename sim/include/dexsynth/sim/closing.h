#pragma once
// A kinematic closing heuristic: from an open configuration, every closing joint turns in small steps
// until a link it moves touches the object or it reaches its limit. It makes plausible grasps for
// tests, benchmarks and pictures without the optimiser; it is not a grasp synthesiser.

#include <Eigen/Core>

#include "dexsynth/sim/grasp_controller.h"
#include "dexsynth/sim/scene.h"

namespace dexsynth {

struct ClosingOptions {
  double step = 0.01;             ///< rad (or m) per iteration and joint
  double contact_depth = 0.0005;  ///< a link touches when it penetrates the object by more than this, m
  int max_iterations = 400;
};

/// Closes the hand from q_open (q_full, object at the world origin) along `direction` (per independent
/// coordinate; 0 stays) and returns the q_full at which each joint stopped. Hand links already
/// penetrating the object at q_open do not stop their joints.
Eigen::VectorXd close_until_contact(const SimScene& scene, const Eigen::VectorXd& q_open,
                                    const ClosingDirections& direction, const ClosingOptions& options = {});

/// A plausible grasp for any hand without the optimiser: the hand at `q_start` (q_full; its base pose is
/// replaced) is placed with the midpoint of its palm centroid and fingertip centroid on the object's
/// centre of mass, backed away along the palm-to-fingertips direction until no hand link penetrates the
/// object, then closed with close_until_contact along the derived closing directions. `rotation` (intrinsic
/// XYZ angles) turns the hand about the object first.
Eigen::VectorXd place_and_close(const SimScene& scene, const Eigen::VectorXd& q_start,
                                const Eigen::Vector3d& rotation = Eigen::Vector3d::Zero(),
                                const ClosingOptions& options = {});

}  // namespace dexsynth
