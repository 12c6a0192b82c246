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
  /// N: at the squeeze every contact presses with at least this normal force, the forces balanced against
  /// each other (`balanced_squeeze_forces`), instead of aiming squeeze_distance inside; 0: the distance.
  double squeeze_force = 2.0;
  /// N m / rad: the finger joints' stiffness of the position controller the forces are made for (the
  /// strict test's finger kp): q_squeeze = q_touch + J^T f / stiffness.
  double squeeze_stiffness = 5.0;
};

struct ClosingPoses {
  Eigen::VectorXd q_pregrasp;     ///< full configuration; the base pose is the grasp's
  Eigen::VectorXd q_squeeze;      ///< every contact squeeze_distance inside, within the joint limits
  double max_offset_error = 0.0;  ///< m: the largest error of a contact's normal offset, either pose
  /// With squeeze_force: where the fingers stop, every contact on the surface (full configuration), each
  /// contact's force on the object at the squeeze (N, world frame, at the contact at q_touch), and the net
  /// wrench they leave (force in N, torque in N m; zero when the contacts can balance each other).
  Eigen::VectorXd q_touch;
  std::vector<Eigen::Vector3d> squeeze_forces_W;
  Eigen::Matrix<double, 6, 1> squeeze_net_wrench = Eigen::Matrix<double, 6, 1>::Zero();
};

/// Contact forces that press every contact (at p_W[i], inward unit normal inward_W[i]) with at least
/// `normal_force` and cancel each other's net force and torque about `centre_W` as far as friction
/// cones of coefficient `friction` allow: each contact's base force normal_force * inward_W[i], plus the
/// cheapest non-negative combination of cone edges that cancels the base forces' net wrench (torques
/// divided by `length_scale`). A position controller that presses with these forces leaves a held object
/// at rest, where equal squeezes push it towards the stiffer fingers.
std::vector<Eigen::Vector3d> balanced_squeeze_forces(const std::vector<Eigen::Vector3d>& p_W,
                                                     const std::vector<Eigen::Vector3d>& inward_W,
                                                     const Eigen::Vector3d& centre_W, double length_scale,
                                                     double normal_force, double friction = 0.5);

/// The poses of the grasp q_full whose contacts are `contacts` (link points; the synthesis' chosen
/// candidates): the finger joints (never the six virtual joints) are moved by damped least squares so
/// that each contact point p moves pregrasp_distance along n, the field's unit gradient at p (its motion
/// along the surface is free), within the joint limits; at the squeeze, squeeze_distance against n.
/// Joints that move no contact keep their value; a contact whose joints are at their limits stays short
/// of the distance. With squeeze_force > 0 the squeeze is instead q_touch (every contact fitted onto the
/// surface) plus J^T f / squeeze_stiffness for the balanced forces f. Throws InputError for a q of the
/// wrong size.
ClosingPoses closing_poses(const HandModel& hand, const ObjectField& field, const Eigen::VectorXd& q_full,
                           const std::vector<LinkPoint>& contacts, const ClosingPoseOptions& options = {});

}  // namespace dexsynth
