#include "dexsynth/sim/closing.h"

#include <algorithm>
#include <cmath>

#include <mujoco/mujoco.h>

#include "dexsynth/core/error.h"

namespace dexsynth {

Eigen::VectorXd close_until_contact(const SimScene& scene, const Eigen::VectorXd& q_open,
                                    const ClosingDirections& direction, const ClosingOptions& options) {
  const HandModel& hand = scene.hand();
  const mjModel* m = scene.model();
  require_input(q_open.size() == hand.num_full(), "close_until_contact: q has the wrong size");
  const int n = hand.num_independent();
  // Which independent coordinates move each MuJoCo body.
  std::vector<std::vector<int>> movers(m->nbody);
  for (int b = 0; b < m->nbody; ++b) {
    const char* name = mj_id2name(m, mjOBJ_BODY, b);
    const int link = name ? hand.find_link(name) : -1;
    if (link < 0) continue;
    for (int joint_link : hand.supporting_joint_links(link)) {
      const Joint& joint = hand.link(joint_link).joint;
      if (!joint.is_virtual) movers[b].push_back(joint.independent_index);
    }
  }
  mjData* d = mj_makeData(m);
  auto touching = [&](const Eigen::VectorXd& q_full) {
    std::vector<bool> blocked(n, false);
    for (int i = 0; i < q_full.size(); ++i) d->qpos[scene.qpos_address(i)] = q_full[i];
    mjtNum* object = d->qpos + scene.object_qpos();
    object[0] = object[1] = object[2] = 0.0;
    object[3] = 1.0;
    object[4] = object[5] = object[6] = 0.0;
    mj_kinematics(m, d);
    mj_collision(m, d);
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

}  // namespace dexsynth
