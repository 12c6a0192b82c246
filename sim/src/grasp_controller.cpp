#include "dexsynth/sim/grasp_controller.h"

#include <functional>

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "dexsynth/core/error.h"
#include "dexsynth/kinematics/forward_kinematics.h"

namespace dexsynth {

ClosingAnalysis derive_closing_directions(const HandModel& model, const Eigen::VectorXd& q_full,
                                          const Eigen::Vector3d& p_WC, const ControllerOptions& options) {
  const int n = model.num_independent();
  HandData data(model);
  forward_kinematics(model, data, q_full);
  // Joint origins (for revolute coordinates the lever arm r of each point) and types per coordinate.
  std::vector<Eigen::Vector3d> o_W(n, Eigen::Vector3d::Zero());
  std::vector<bool> prismatic(n, false);
  for (int k = HandModel::kNumVirtual; k < n; ++k) {
    const int link = model.independent_joint_link(k);
    o_W[k] = data.X_WL[link].translation();
    prismatic[k] = model.link(link).joint.type == JointType::kPrismatic;
  }
  Eigen::VectorXd along = Eigen::VectorXd::Zero(n), scale = Eigen::VectorXd::Zero(n);
  Eigen::Matrix3Xd J;
  const HandPointCloud& cloud = model.point_cloud();
  for (int i = 0; i < cloud.size(); ++i) {
    const int link = cloud.link[i];
    const Eigen::Vector3d p_LP = cloud.p_L.row(i).transpose();
    const Eigen::Vector3d p_WP = data.X_WL[link] * p_LP;
    const Eigen::Vector3d to_centre = p_WC - p_WP;
    const double distance = to_centre.norm();
    if (distance < 1e-9) continue;
    const Eigen::Vector3d u = to_centre / distance;
    point_jacobian(model, data, link, p_LP, J, Coordinates::kIndependent);
    for (int k = HandModel::kNumVirtual; k < n; ++k) {
      const Eigen::Vector3d v = J.col(k);
      const double speed = v.norm();
      if (speed < 1e-12) continue;
      // A rotation moves a point across its lever arm r: compare the motion with the part of the
      // direction to the centre that is across r, so that a finger pointing away from the object still
      // reads as closing, while a sideways (spread) motion reads as near zero.
      Eigen::Vector3d u_across = u;
      const Eigen::Vector3d r = p_WP - o_W[k];
      if (!prismatic[k] && r.norm() > 1e-9) u_across -= u.dot(r.normalized()) * r.normalized();
      along[k] += v.dot(u);
      scale[k] += speed * u_across.norm();
    }
  }
  // Tips each coordinate moves: a coordinate that carries several fingers is a wrist or palm joint.
  Eigen::VectorXi tips_moved = Eigen::VectorXi::Zero(n);
  for (const FingerTip& tip : model.finger_tips()) {
    point_jacobian(model, data, tip.finger_link, tip.p_LT, J, Coordinates::kIndependent);
    for (int k = HandModel::kNumVirtual; k < n; ++k)
      if (J.col(k).norm() > 1e-12) ++tips_moved[k];
  }

  ClosingAnalysis analysis;
  analysis.direction = Eigen::VectorXi::Zero(n);
  analysis.score = Eigen::VectorXd::Zero(n);
  for (int k = HandModel::kNumVirtual; k < n; ++k) {
    const Joint& joint = model.link(model.independent_joint_link(k)).joint;
    const double score = scale[k] > 0.0 ? along[k] / scale[k] : 0.0;
    analysis.score[k] = score;
    int direction = 0;
    if (tips_moved[k] < options.max_tips_moved && std::abs(score) > options.min_score)
      direction = score > 0.0 ? 1 : -1;
    if (auto it = options.overrides.find(joint.name); it != options.overrides.end()) {
      require_input(it->second >= -1 && it->second <= 1,
                    "controller override for joint '" + joint.name + "': must be -1, 0 or +1");
      direction = it->second;
    }
    analysis.direction[k] = direction;
  }
  return analysis;
}

std::optional<PaperRule> paper_rule(const std::string& hand_kind, const HandModel& model) {
  PaperRule rule;
  rule.hand = hand_kind;
  auto add_all = [&](const std::vector<std::string>& excluded,
                     const std::function<Eigen::Vector3d(const std::string&)>& direction_of) {
    for (int i = HandModel::kNumVirtual; i < model.num_full(); ++i) {
      const Joint& joint = model.link(model.full_joint_link(i)).joint;
      if (std::find(excluded.begin(), excluded.end(), joint.name) != excluded.end()) continue;
      rule.link_direction[joint.name] = direction_of(joint.name);
    }
  };
  if (hand_kind == "allegro") {
    add_all({"joint_0.0", "joint_4.0", "joint_8.0", "joint_13.0"},
            [](const std::string&) { return Eigen::Vector3d(0, 0, 1); });
  } else if (hand_kind == "shadow") {
    add_all({"WRJ2", "WRJ1"}, [](const std::string& name) {
      return name == "THJ5" ? Eigen::Vector3d(1, 0, 0) : Eigen::Vector3d(0, 0, 1);
    });
  } else if (hand_kind == "barrett") {
    // The paper's bh_j11 / bh_j21 are the spread joints: finger_1_prox_joint / finger_2_prox_joint here.
    add_all({"finger_1_prox_joint", "finger_2_prox_joint"},
            [](const std::string&) { return Eigen::Vector3d(-1, 0, 0); });
  } else if (hand_kind == "leap") {
    add_all({"13"}, [](const std::string& name) {
      if (name == "0" || name == "4" || name == "8") return Eigen::Vector3d(1, 0, 0);
      if (name == "1" || name == "5" || name == "9" || name == "12" || name == "14")
        return Eigen::Vector3d(0, 1, 0);
      return Eigen::Vector3d(0, -1, 0);
    });
  } else {
    return std::nullopt;
  }
  return rule;
}

ClosingDirections paper_closing_directions(const HandModel& model, const PaperRule& rule,
                                           const Eigen::VectorXd& q_full, const Eigen::Vector3d& p_WC) {
  HandData data(model);
  forward_kinematics(model, data, q_full);
  ClosingDirections direction = ClosingDirections::Zero(model.num_independent());
  for (int i = HandModel::kNumVirtual; i < model.num_full(); ++i) {
    const int link = model.full_joint_link(i);
    const Joint& joint = model.link(link).joint;
    if (joint.is_mimic()) continue;
    const auto it = rule.link_direction.find(joint.name);
    if (it == rule.link_direction.end()) continue;
    const Eigen::Matrix3d& R_WL = data.X_WL[link].linear();
    const Eigen::Vector3d axis_W = R_WL * joint.axis_J;
    const Eigen::Vector3d d_W = R_WL * it->second;
    const Eigen::Vector3d to_centre = (p_WC - data.X_WL[link].translation()).normalized();
    direction[joint.independent_index] = axis_W.cross(d_W).dot(to_centre) >= 0.0 ? 1 : -1;
  }
  return direction;
}

ControllerTargets controller_targets(const HandModel& model, const Eigen::VectorXd& q_full,
                                     const ClosingDirections& direction, double outer_fraction,
                                     double inner_fraction) {
  require_input(q_full.size() == model.num_full(), "controller: q has " + std::to_string(q_full.size()) +
                                                       " values, hand needs " +
                                                       std::to_string(model.num_full()));
  const Eigen::VectorXd q = model.independent_from_full(q_full);
  const Eigen::VectorXd lower = model.independent_lower(), upper = model.independent_upper();
  Eigen::VectorXd outer = q, inner = q;
  for (int k = HandModel::kNumVirtual; k < q.size(); ++k) {
    if (direction[k] == 0 || !std::isfinite(lower[k]) || !std::isfinite(upper[k])) continue;
    const double open_limit = direction[k] > 0 ? lower[k] : upper[k];
    const double close_limit = direction[k] > 0 ? upper[k] : lower[k];
    outer[k] = q[k] + outer_fraction * (open_limit - q[k]);
    inner[k] = q[k] + inner_fraction * (close_limit - q[k]);
  }
  ControllerTargets targets{model.full_from_independent(outer), model.full_from_independent(inner)};
  // Followers of held leaders keep the values they were given.
  for (int i = 0; i < model.num_full(); ++i) {
    const Joint& joint = model.link(model.full_joint_link(i)).joint;
    if (!joint.is_mimic() || direction[joint.independent_index] != 0) continue;
    targets.q_outer[i] = targets.q_inner[i] = q_full[i];
  }
  // Virtual joints are not touched.
  targets.q_outer.head<HandModel::kNumVirtual>() = q_full.head<HandModel::kNumVirtual>();
  targets.q_inner.head<HandModel::kNumVirtual>() = q_full.head<HandModel::kNumVirtual>();
  return targets;
}

}  // namespace dexsynth
