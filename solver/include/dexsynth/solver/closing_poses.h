#pragma once
// The pre-grasp and squeeze poses of a grasp, as BODex and Dexonomy store them: at the pre-grasp every
// contact stands `pregrasp_distance` off the surface along the object's outward normal; at the squeeze each
// contact aims as far inside (BODex's squeeze is 2 q - q_pregrasp; fitted instead, because that mirror in
// joint space leaves the joint limits, and clamped it can move a contact outwards). A controller that closes
// pre-grasp -> grasp -> squeeze brings the fingers onto the object together and presses along the planned
// contact normals, instead of sweeping from a fixed fraction of every joint's range.

#include <vector>

#include <Eigen/Core>

#include "dexsynth/energies/object_field.h"
#include "dexsynth/energies/terms.h"
#include "dexsynth/kinematics/hand_model.h"

namespace dexsynth {

struct ClosingPoseOptions {
  double pregrasp_distance = 0.005;  ///< m, each contact's offset along the outward normal; 0: no poses
  double squeeze_distance = 0.005;   ///< m, how far inside each contact aims at the squeeze
  int iterations = 8;                ///< Gauss-Newton steps of the damped least-squares fit
  double damping = 1e-4;             ///< Levenberg damping, relative to the largest diagonal of J^T J
};

struct ClosingPoses {
  Eigen::VectorXd q_pregrasp;     ///< full configuration; the base pose is the grasp's
  Eigen::VectorXd q_squeeze;      ///< every contact squeeze_distance inside, within the joint limits
  double max_offset_error = 0.0;  ///< m: the largest error of a contact's normal offset, either pose
};

/// The poses of the grasp q_full whose contacts are `contacts` (link points; the synthesis' chosen
/// candidates): the finger joints (never the six virtual joints) are moved by damped least squares so
/// that each contact point p moves pregrasp_distance along n, the field's unit gradient at p (its motion
/// along the surface is free), within the joint limits; at the squeeze, squeeze_distance against n.
/// Joints that move no contact keep their value; a contact whose joints are at their limits stays short
/// of the distance. Throws InputError for a q of the wrong size.
ClosingPoses closing_poses(const HandModel& hand, const ObjectField& field, const Eigen::VectorXd& q_full,
                           const std::vector<LinkPoint>& contacts, const ClosingPoseOptions& options = {});

}  // namespace dexsynth
