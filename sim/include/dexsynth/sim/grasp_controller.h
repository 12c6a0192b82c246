#pragma once
// The grasp controller of seed D: from a grasp q, an opened q_outer to start from and a tighter q_inner
// to aim at. Per joint it needs to know whether increasing the joint closes the hand on the object;
// dexsynth derives that from the kinematics (any URDF), and keeps the paper's hand-written rules for a
// cross-check.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dexsynth/kinematics/hand_model.h"

namespace dexsynth {

/// Per independent coordinate: +1 increasing closes, -1 decreasing closes, 0 held at the grasp value.
using ClosingDirections = Eigen::VectorXi;

struct ControllerOptions {
  /// A joint moves only when |closing score| exceeds this; below it its motion is mostly tangential
  /// (a spread joint) and it is held. The score, in [-1, 1], is sum(v . u) / sum(|v| |u_across|) over
  /// the points the coordinate moves: v a point's velocity per unit increase, u its unit direction to the
  /// object centre, u_across the part of u across the point's lever arm from the joint (all of u for a
  /// prismatic joint). Flexion of a finger scores near +-1 even when the finger points away from the
  /// object; a spread joint, whose motion is sideways, near 0.
  double min_score = 0.3;
  /// Joints whose subtree holds this many finger tips or more are wrist or palm joints and are held.
  int max_tips_moved = 2;
  /// Per-hand override by URDF joint name: +1, -1 or 0 replaces the derived direction. Optional.
  std::map<std::string, int> overrides;
};

/// The derived rule's verdict on each independent coordinate at one grasp.
struct ClosingAnalysis {
  ClosingDirections direction;  ///< size num_independent; virtual joints 0
  Eigen::VectorXd score;        ///< closing score per coordinate (0 for virtual and held-by-rule joints)
};

/// Derives the closing direction of every independent coordinate at the grasp q_full, for an object
/// centre p_WC (world = object frame). Uses the hand's point cloud: each point's velocity per unit
/// increase of the coordinate (mimic followers included, through the independent Jacobian) against its
/// direction to p_WC.
ClosingAnalysis derive_closing_directions(const HandModel& model, const Eigen::VectorXd& q_full,
                                          const Eigen::Vector3d& p_WC, const ControllerOptions& options = {});

/// The paper's rule for one hand: a link direction d in the child link frame per URDF joint (absent:
/// excluded), and a joint closes when (axis_W x d_W) . (direction from the joint to the centre) > 0.
struct PaperRule {
  std::string hand;
  std::map<std::string, Eigen::Vector3d> link_direction;  ///< by URDF joint name; excluded joints absent
};

/// The paper's rules for Allegro, ShadowHand, Barrett and LEAP, with the joint names of the shared
/// dex-urdf models (`allegro`, `shadow`, `barrett`, `leap`). Returns nullopt for other hands.
std::optional<PaperRule> paper_rule(const std::string& hand_kind, const HandModel& model);

/// Applies a paper rule at q_full: directions per independent coordinate (0 where excluded).
ClosingDirections paper_closing_directions(const HandModel& model, const PaperRule& rule,
                                           const Eigen::VectorXd& q_full, const Eigen::Vector3d& p_WC);

/// q_outer and q_inner (both full, size num_full) from a grasp. On the independent coordinates, with
/// `low`/`high` the joint limits: direction +1: outer = q + outer_fraction (low - q), inner = q +
/// inner_fraction (high - q); -1 mirrored; 0 unchanged (virtual joints always). Followers from leaders.
/// Unlimited joints are held.
struct ControllerTargets {
  Eigen::VectorXd q_outer, q_inner;
};
ControllerTargets controller_targets(const HandModel& model, const Eigen::VectorXd& q_full,
                                     const ClosingDirections& direction, double outer_fraction = 0.25,
                                     double inner_fraction = 0.15);

}  // namespace dexsynth
