#include "dexsynth/solver/closing_poses.h"

#include <algorithm>
#include <string>

#include <Eigen/Cholesky>

#include "dexsynth/core/error.h"
#include "dexsynth/energies/friction_cone.h"
#include "dexsynth/kinematics/forward_kinematics.h"

namespace dexsynth {

std::vector<Eigen::Vector3d> balanced_squeeze_forces(const std::vector<Eigen::Vector3d>& p_W,
                                                     const std::vector<Eigen::Vector3d>& inward_W,
                                                     const Eigen::Vector3d& centre_W, double length_scale,
                                                     double normal_force, double friction) {
  constexpr int kEdges = kFrictionConeEdges;
  const int n = static_cast<int>(p_W.size());
  const double inverse_scale = 1.0 / length_scale;
  WrenchMatrix G(6, kEdges * n);
  Wrench base = Wrench::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& c = inward_W[i];
    const Eigen::Vector3d arm = (p_W[i] - centre_W) * inverse_scale;
    base.head<3>() += normal_force * c;
    base.tail<3>() += normal_force * arm.cross(c);
    set_friction_cone_wrenches(G, i, c, arm, friction);
  }
  // A small price on the extra force (10 N costs as much as 0.3 N left unbalanced).
  const NonnegativeLeastSquaresResult extra = solve_nonnegative_least_squares(G, -base, 1e-3);
  std::vector<Eigen::Vector3d> forces(n);
  for (int i = 0; i < n; ++i) {
    forces[i] = normal_force * inward_W[i];
    for (int e = 0; e < kEdges; ++e) forces[i] += extra.x[kEdges * i + e] * G.col(kEdges * i + e).head<3>();
  }
  return forces;
}

ClosingPoses closing_poses(const HandModel& hand, const ObjectField& field, const Eigen::VectorXd& q_full,
                           const std::vector<LinkPoint>& contacts, const ClosingPoseOptions& options) {
  require_input(q_full.size() == hand.num_full(), "closing_poses: q has " + std::to_string(q_full.size()) +
                                                      " values, hand '" + hand.name() + "' needs " +
                                                      std::to_string(hand.num_full()));
  const int num = hand.num_independent(), fingers = num - HandModel::kNumVirtual;
  const Eigen::VectorXd q_grasp = hand.independent_from_full(q_full);
  const Eigen::VectorXd lower = hand.independent_lower(), upper = hand.independent_upper();
  HandData data(hand);
  forward_kinematics(hand, data, q_full);
  // Each contact's outward normal and its position at the grasp: the pre-grasp moves every contact
  // pregrasp_distance along its normal. Only the normal motion is asked for: a finger with fewer joints than
  // three (Barrett, Inspire) can still leave the surface, sliding along it as its joints allow.
  std::vector<Eigen::Vector3d> normal_W, p_grasp_W;
  std::vector<double> phi;
  for (const LinkPoint& contact : contacts) {
    const Eigen::Vector3d p_W = data.X_WL[contact.link] * contact.p_L;
    Eigen::Vector3d gradient;
    phi.push_back(field.signed_distance(p_W, &gradient, nullptr));
    const double norm = gradient.norm();
    normal_W.push_back(norm > 1e-12 ? Eigen::Vector3d(gradient / norm) : Eigen::Vector3d::Zero());
    p_grasp_W.push_back(p_W);
  }

  Eigen::Matrix3Xd J_WP;
  const int rows = static_cast<int>(contacts.size());
  Eigen::MatrixXd J(rows, fingers);
  Eigen::VectorXd residual(rows);
  auto evaluate = [&](const Eigen::VectorXd& q_ind, const Eigen::VectorXd& offsets) {
    forward_kinematics(hand, data, hand.full_from_independent(q_ind));
    for (int c = 0; c < rows; ++c) {
      const Eigen::Vector3d p_W = data.X_WL[contacts[c].link] * contacts[c].p_L;
      residual[c] = normal_W[c].dot(p_W - p_grasp_W[c]) - offsets[c];
      point_jacobian(hand, data, contacts[c].link, contacts[c].p_L, J_WP);
      J.row(c) = normal_W[c].transpose() * J_WP.rightCols(fingers);
    }
  };
  // Projected Gauss-Newton from the grasp: the base stays where the grasp put it, the fingers within their
  // limits. Contact c moves offsets[c] along its normal. Returns the largest error left.
  auto fit = [&](const Eigen::VectorXd& offsets, Eigen::VectorXd& q) {
    q = q_grasp;
    if (rows == 0) return 0.0;
    for (int iteration = 0; iteration < options.iterations; ++iteration) {
      evaluate(q, offsets);
      Eigen::MatrixXd JtJ = J.transpose() * J;
      const double scale = std::max(JtJ.diagonal().maxCoeff(), 1e-12);
      JtJ.diagonal().array() += options.damping * scale;
      const Eigen::VectorXd step = JtJ.ldlt().solve(-J.transpose() * residual);
      q.tail(fingers) = (q.tail(fingers) + step).cwiseMax(lower.tail(fingers)).cwiseMin(upper.tail(fingers));
    }
    evaluate(q, offsets);
    return residual.cwiseAbs().maxCoeff();
  };
  ClosingPoses poses;
  Eigen::VectorXd q_pregrasp, q_squeeze;
  poses.max_offset_error = fit(Eigen::VectorXd::Constant(rows, options.pregrasp_distance), q_pregrasp);
  if (options.squeeze_force <= 0.0) {
    poses.max_offset_error = std::max(
        poses.max_offset_error, fit(Eigen::VectorXd::Constant(rows, -options.squeeze_distance), q_squeeze));
  } else {
    // Where the fingers stop, every contact on the surface; from there the controller's joint torques
    // kp (q_squeeze - q_touch) equal J^T f, the torques that hold the balanced forces f against the object.
    poses.max_offset_error =
        std::max(poses.max_offset_error, fit(-Eigen::Map<Eigen::VectorXd>(phi.data(), rows), q_squeeze));
    std::vector<Eigen::Vector3d> p_touch_W(rows), inward_W(rows);
    for (int c = 0; c < rows; ++c) {
      p_touch_W[c] = data.X_WL[contacts[c].link] * contacts[c].p_L;
      inward_W[c] = -normal_W[c];
    }
    poses.q_touch = hand.full_from_independent(q_squeeze);
    poses.squeeze_forces_W = balanced_squeeze_forces(p_touch_W, inward_W, field.centre_of_mass(),
                                                     field.length_scale(), options.squeeze_force);
    Eigen::VectorXd torque = Eigen::VectorXd::Zero(fingers);
    for (int c = 0; c < rows; ++c) {
      point_jacobian(hand, data, contacts[c].link, contacts[c].p_L, J_WP);
      torque += J_WP.rightCols(fingers).transpose() * poses.squeeze_forces_W[c];
      poses.squeeze_net_wrench.head<3>() += poses.squeeze_forces_W[c];
      poses.squeeze_net_wrench.tail<3>() +=
          (p_touch_W[c] - field.centre_of_mass()).cross(poses.squeeze_forces_W[c]);
    }
    q_squeeze.tail(fingers) = (q_squeeze.tail(fingers) + torque / options.squeeze_stiffness)
                                  .cwiseMax(lower.tail(fingers))
                                  .cwiseMin(upper.tail(fingers));
  }
  poses.q_pregrasp = hand.full_from_independent(q_pregrasp);
  poses.q_squeeze = hand.full_from_independent(q_squeeze);
  return poses;
}

}  // namespace dexsynth
