#include "dexsynth/solver/closing_poses.h"

#include <algorithm>
#include <string>

#include <Eigen/Cholesky>

#include "dexsynth/core/error.h"
#include "dexsynth/kinematics/forward_kinematics.h"

namespace dexsynth {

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
  for (const LinkPoint& contact : contacts) {
    const Eigen::Vector3d p_W = data.X_WL[contact.link] * contact.p_L;
    Eigen::Vector3d gradient;
    field.signed_distance(p_W, &gradient, nullptr);
    const double norm = gradient.norm();
    normal_W.push_back(norm > 1e-12 ? Eigen::Vector3d(gradient / norm) : Eigen::Vector3d::Zero());
    p_grasp_W.push_back(p_W);
  }

  Eigen::Matrix3Xd J_WP;
  const int rows = static_cast<int>(contacts.size());
  Eigen::MatrixXd J(rows, fingers);
  Eigen::VectorXd residual(rows);
  auto evaluate = [&](const Eigen::VectorXd& q_ind, double offset) {
    forward_kinematics(hand, data, hand.full_from_independent(q_ind));
    for (int c = 0; c < rows; ++c) {
      const Eigen::Vector3d p_W = data.X_WL[contacts[c].link] * contacts[c].p_L;
      residual[c] = normal_W[c].dot(p_W - p_grasp_W[c]) - offset;
      point_jacobian(hand, data, contacts[c].link, contacts[c].p_L, J_WP);
      J.row(c) = normal_W[c].transpose() * J_WP.rightCols(fingers);
    }
  };
  // Projected Gauss-Newton from the grasp: the base stays where the grasp put it, the fingers within their
  // limits. Returns the largest error left.
  auto fit = [&](double offset, Eigen::VectorXd& q) {
    q = q_grasp;
    if (rows == 0) return 0.0;
    for (int iteration = 0; iteration < options.iterations; ++iteration) {
      evaluate(q, offset);
      Eigen::MatrixXd JtJ = J.transpose() * J;
      const double scale = std::max(JtJ.diagonal().maxCoeff(), 1e-12);
      JtJ.diagonal().array() += options.damping * scale;
      const Eigen::VectorXd step = JtJ.ldlt().solve(-J.transpose() * residual);
      q.tail(fingers) = (q.tail(fingers) + step).cwiseMax(lower.tail(fingers)).cwiseMin(upper.tail(fingers));
    }
    evaluate(q, offset);
    return residual.cwiseAbs().maxCoeff();
  };
  ClosingPoses poses;
  Eigen::VectorXd q_pregrasp, q_squeeze;
  poses.max_offset_error =
      std::max(fit(options.pregrasp_distance, q_pregrasp), fit(-options.squeeze_distance, q_squeeze));
  poses.q_pregrasp = hand.full_from_independent(q_pregrasp);
  poses.q_squeeze = hand.full_from_independent(q_squeeze);
  return poses;
}

}  // namespace dexsynth
