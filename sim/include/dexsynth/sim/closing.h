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

}  // namespace dexsynth
