#include "dexsynth/sim/closing.h"

#include <algorithm>
#include <cmath>

#include <mujoco/mujoco.h>

#include "dexsynth/core/error.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dexsynth/sim/validator.h"

namespace dexsynth {
namespace {

/// The hand at q_full and the object at its start pose, then MuJoCo's collision detection.
void pose_and_collide(const SimScene& scene, mjData* d, const Eigen::VectorXd& q_full) {
  for (int i = 0; i < q_full.size(); ++i) d->qpos[scene.qpos_address(i)] = q_full[i];
  mjtNum* object = d->qpos + scene.object_qpos();
  object[0] = object[1] = object[2] = 0.0;
  object[3] = 1.0;
  object[4] = object[5] = object[6] = 0.0;
  mj_kinematics(scene.model(), d);
  mj_collision(scene.model(), d);
}

}  // namespace

Eigen::VectorXd close_until_contact(const SimScene& scene, const Eigen::VectorXd& q_open,
                                    const ClosingDirections& direction, const ClosingOptions& options) {
  const HandModel& hand = scene.hand();
  const mjModel* m = scene.model();
  require_input(q_open.size() == hand.num_full(), "close_until_contact: q has the wrong size");
  const int n = hand.num_independent();
  // Which independent coordinates move each MuJoCo body.
  std::vector<std::vector<int>> movers(m->nbody);
  for (int b = 0; b < m->nbody; ++b) {
    const int link = scene.link_of_body(b);
    if (link < 0) continue;
    for (int joint_link : hand.supporting_joint_links(link)) {
      const Joint& joint = hand.link(joint_link).joint;
      if (!joint.is_virtual) movers[b].push_back(joint.independent_index);
    }
  }
  mjData* d = mj_makeData(m);
  auto touching = [&](const Eigen::VectorXd& q_full) {
    std::vector<bool> blocked(n, false);
    pose_and_collide(scene, d, q_full);
    for (int k = 0; k < d->ncon; ++k) {
      const mjContact& c = d->contact[k];
      int hand_geom = -1;
      if (scene.is_hand_geom(c.geom1) && scene.is_object_geom(c.geom2)) hand_geom = c.geom1;
      if (scene.is_hand_geom(c.geom2) && scene.is_object_geom(c.geom1)) hand_geom = c.geom2;
      if (hand_geom < 0 || c.dist > -options.contact_depth) continue;
      for (int coordinate : movers[m->geom_bodyid[hand_geom]]) blocked[coordinate] = true;
    }
    return blocked;
  };

  Eigen::VectorXd q = hand.independent_from_full(q_open);
  const Eigen::VectorXd lower = hand.independent_lower(), upper = hand.independent_upper();
  std::vector<bool> locked(n, true);
  for (int k = HandModel::kNumVirtual; k < n; ++k) locked[k] = direction[k] == 0;
  const std::vector<bool> initially = touching(hand.full_from_independent(q));
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    bool moved = false;
    for (int k = HandModel::kNumVirtual; k < n; ++k) {
      if (locked[k]) continue;
      Eigen::VectorXd trial = q;
      trial[k] = std::clamp(q[k] + direction[k] * options.step, lower[k], upper[k]);
      if (trial[k] == q[k]) {
        locked[k] = true;
        continue;
      }
      const std::vector<bool> blocked = touching(hand.full_from_independent(trial));
      if (blocked[k] && !initially[k]) {
        locked[k] = true;
        continue;
      }
      q = trial;
      moved = true;
    }
    if (!moved) break;
  }
  mj_deleteData(d);
  Eigen::VectorXd q_full = hand.full_from_independent(q);
  q_full.head<HandModel::kNumVirtual>() = q_open.head<HandModel::kNumVirtual>();
  return q_full;
}

Eigen::VectorXd place_and_close(const SimScene& scene, const Eigen::VectorXd& q_start,
                                const Eigen::Vector3d& rotation, const ClosingOptions& options) {
  const HandModel& hand = scene.hand();
  const mjModel* m = scene.model();
  require_input(q_start.size() == hand.num_full(), "place_and_close: q has the wrong size");
  // Palm centroid, and the fingertips' centroid in a closed hand: of the two mirrored configurations
  // 0.25 / 0.75 of the way between the limits, the one whose tips gather closest together.
  HandData data(hand);
  auto tips_at = [&](double fraction, double& spread) {
    Eigen::VectorXd q_joints =
        hand.independent_lower() + fraction * (hand.independent_upper() - hand.independent_lower());
    for (int k = 0; k < q_joints.size(); ++k)
      if (!std::isfinite(q_joints[k]) || k < HandModel::kNumVirtual) q_joints[k] = 0.0;
    forward_kinematics(hand, data, hand.full_from_independent(q_joints));
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const FingerTip& tip : hand.finger_tips()) centroid += data.X_WL[tip.finger_link] * tip.p_LT;
    centroid /= std::max<double>(1.0, static_cast<double>(hand.finger_tips().size()));
    spread = 0.0;
    for (const FingerTip& tip : hand.finger_tips())
      spread += (data.X_WL[tip.finger_link] * tip.p_LT - centroid).norm();
    return centroid;
  };
  double spread_a = 0.0, spread_b = 0.0;
  const Eigen::Vector3d tips_a = tips_at(0.75, spread_a), tips_b = tips_at(0.25, spread_b);
  const Eigen::Vector3d tips = spread_a <= spread_b ? tips_a : tips_b;
  Eigen::VectorXd q = q_start;
  q.head<HandModel::kNumVirtual>().setZero();
  forward_kinematics(hand, data, q);
  Eigen::Vector3d palm = Eigen::Vector3d::Zero();
  int palm_points = 0;
  const HandPointCloud& cloud = hand.point_cloud();
  for (int i = 0; i < cloud.size(); ++i) {
    bool fixed = true;
    for (int joint_link : hand.supporting_joint_links(cloud.link[i]))
      fixed &= hand.link(joint_link).joint.is_virtual;
    if (!fixed) continue;
    palm += data.X_WL[cloud.link[i]] * Eigen::Vector3d(cloud.p_L.row(i).transpose());
    ++palm_points;
  }
  require_input(palm_points > 0 && !hand.finger_tips().empty(),
                "place_and_close: hand has no palm or no tips");
  palm /= palm_points;
  const Eigen::Vector3d centre = 0.5 * (palm + tips);
  const Eigen::Vector3d away = (palm - tips).normalized();

  const Eigen::Matrix3d R = rotation_xyz(rotation);
  const Eigen::Vector3d p_WCm = scene.object_mass().p_OCm;
  mjData* d = mj_makeData(m);
  auto penetrates = [&](const Eigen::VectorXd& q_full) {
    pose_and_collide(scene, d, q_full);
    for (int k = 0; k < d->ncon; ++k) {
      const mjContact& c = d->contact[k];
      if ((scene.is_hand_geom(c.geom1) && scene.is_object_geom(c.geom2)) ||
          (scene.is_hand_geom(c.geom2) && scene.is_object_geom(c.geom1)))
        return true;
    }
    return false;
  };
  double backoff = 0.0;
  for (int i = 0; i < 100; ++i, backoff += 0.002) {
    // The object centre at the hand point centre - backoff away: the hand backs away from it.
    q.head<3>() = p_WCm - R * (centre - backoff * away);
    q.segment<3>(3) = rotation;
    if (!penetrates(q)) break;
  }
  mj_deleteData(d);
  const ClosingAnalysis closing = derive_closing_directions(hand, q, p_WCm);
  return close_until_contact(scene, q, closing.direction, options);
}

}  // namespace dexsynth
