#pragma once
// Forward kinematics and analytic Jacobians over a HandModel. HandData holds what one configuration
// produces; one HandData per thread.

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "dexsynth/kinematics/hand_model.h"

namespace dexsynth {

/// Buffers filled by forward_kinematics for one configuration.
struct HandData {
  explicit HandData(const HandModel& model);

  Eigen::VectorXd q_full;               ///< the configuration last evaluated (size num_full)
  std::vector<Eigen::Isometry3d> X_WL;  ///< pose of every link in world
  std::vector<Eigen::Vector3d> axis_W;  ///< every link's joint axis in world (unit; zero if fixed)
};

/// Which coordinates the Jacobian columns refer to.
enum class Coordinates {
  kIndependent,  ///< q: num_independent columns; a mimic follower adds multiplier x its column to its leader
  kFull,         ///< q_full: num_full columns, every joint its own column
};

/// Poses every link for q_full (size num_full()).
void forward_kinematics(const HandModel& model, HandData& data,
                        const Eigen::Ref<const Eigen::VectorXd>& q_full);

/// Translational Jacobian of the point P fixed on `link` at p_LP (link frame), at the configuration last
/// passed to forward_kinematics: dp_WP/dq. J_WP is resized to 3 x (num_independent or num_full).
void point_jacobian(const HandModel& model, const HandData& data, int link, const Eigen::Vector3d& p_LP,
                    Eigen::Matrix3Xd& J_WP, Coordinates columns = Coordinates::kIndependent);

/// Rotational Jacobian of `link`: the angular velocity w_WL = Jw_WL dq/dt. Resized to 3 x columns.
void rotational_jacobian(const HandModel& model, const HandData& data, int link, Eigen::Matrix3Xd& Jw_WL,
                         Coordinates columns = Coordinates::kIndependent);

/// The robot point cloud (HandModel::point_cloud()) posed at the last configuration: N x 3 in world.
Points3 posed_point_cloud(const HandModel& model, const HandData& data);

/// Batched forward kinematics: one HandData per row of Q_full (n x num_full), computed in parallel.
/// The result does not depend on the thread count.
std::vector<HandData> forward_kinematics_batch(const HandModel& model, const Eigen::MatrixXd& Q_full);

/// Batched point cloud: row block i (N rows) is the cloud for configuration Q_full.row(i).
Points3 posed_point_cloud_batch(const HandModel& model, const Eigen::MatrixXd& Q_full);

}  // namespace dexsynth
