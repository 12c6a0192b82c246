#pragma once
// The MuJoCo scene of one hand and one object under one protocol, generated as MJCF text from the
// HandModel (not MuJoCo's URDF import) and compiled in memory through MuJoCo's virtual file system.
//
// Layout. The URDF root body carries the six virtual joints (slide x, y, z; hinge x, y, z, in that
// order, which MuJoCo composes as Trans(x, y, z) Rx Ry Rz, the HandModel's base pose); each URDF link is
// a body at its joint frame X_PJ with a hinge or slide joint on axis_J; every joint (mimic followers and,
// under position control, the virtual joints) has a position actuator. Collision geometry: boxes,
// spheres and cylinders as MuJoCo primitives, meshes as their convex hull (MuJoCo builds it from the
// vertices). The object is a free body made of its convex pieces with the mass properties computed by
// compute_mass_properties: mass Protocol::object_mass when set, else SimObject::mass_override, else
// Protocol::density x volume (the protocol's density is the one used; SimObject::density is not). Hand-hand
// contacts are off for pairs of links that touch at the zero and canonical configurations (palm-to-thumb-base
// overlaps in most URDFs).

#include <memory>
#include <string>
#include <vector>

#include "dexsynth/kinematics/hand_model.h"
#include "dexsynth/sim/protocol.h"
#include "dexsynth/sim/sim_object.h"

struct mjModel_;
struct mjData_;

namespace dexsynth {

struct SceneOptions {
  /// Adds lights, colours and an offscreen buffer of this size (pixels) for rendering.
  bool for_rendering = false;
  int offscreen_width = 640, offscreen_height = 480;
  /// Lists every hand-object geom pair for MuJoCo (collision="predefined") instead of leaving them to its
  /// broadphase, where the hand does not collide with itself and hand and object geoms share their
  /// contact parameters: the same contacts in the same order, so the same simulation to the bit, without
  /// the broadphase's cost. Ignored otherwise.
  bool predefined_contact_pairs = true;
};

class SimScene {
 public:
  /// Builds and compiles the scene. `hand` must outlive the scene. Throws InputError when MuJoCo refuses
  /// the generated model (its message is included) or the object has no volume.
  static SimScene build(const HandModel& hand, const SimObject& object, const Protocol& protocol,
                        const SceneOptions& options = {});
  SimScene(SimScene&&) noexcept = default;
  SimScene& operator=(SimScene&&) noexcept = default;
  SimScene(const SimScene&) = delete;
  SimScene& operator=(const SimScene&) = delete;

  const mjModel_* model() const { return model_.get(); }
  const HandModel& hand() const { return *hand_; }
  const Protocol& protocol() const { return protocol_; }
  const SimMassProperties& object_mass() const { return object_mass_; }
  const std::string& object_name() const { return object_name_; }
  /// The generated MJCF (mesh vertices inline), for inspection.
  const std::string& mjcf() const { return mjcf_; }

  /// Per q_full index: qpos address, dof address, actuator (-1 when the joint has none).
  int qpos_address(int full_index) const { return qpos_of_full_[full_index]; }
  int dof_address(int full_index) const { return dof_of_full_[full_index]; }
  int actuator(int full_index) const { return actuator_of_full_[full_index]; }
  int object_body() const { return object_body_; }
  int object_qpos() const { return object_qpos_; }  ///< 7 values: position, quaternion w x y z
  int object_dof() const { return object_dof_; }    ///< 6 values
  int hand_target_mocap() const { return mocap_; }  ///< mocap index of the weld target, -1 if none
  /// Under Protocol::rigid_wrist: the link welded too (the deepest link holding every finger tip, when
  /// movable joints lie between it and the root: ShadowHand's palm) and its mocap index; -1 if none.
  int palm_link() const { return palm_link_; }
  int palm_target_mocap() const { return palm_mocap_; }
  /// Under BaseHold::kWeld, writes the weld targets of the grasp q_full (num_full values) into d's
  /// mocap_pos / mocap_quat: the root at the grasp's base pose and, when welded, the palm at its pose
  /// at q_full (dexsynth FK). Does nothing under position control.
  void set_hold_targets(mjData_* d, const Eigen::VectorXd& q_full) const;
  /// MuJoCo body of a hand link (-1 for the virtual links), and the link of a body (-1 for others).
  int body_of_link(int link) const { return body_of_link_[link]; }
  int link_of_body(int body) const { return link_of_body_[body]; }
  bool is_hand_geom(int geom) const { return geom_role_[geom] == 1; }
  bool is_object_geom(int geom) const { return geom_role_[geom] == 2; }
  /// Hand body pairs whose contacts were switched off (touching at rest), as link names.
  const std::vector<std::pair<std::string, std::string>>& excluded_pairs() const { return excluded_pairs_; }

 private:
  SimScene() = default;
  // Deletes a compiled model, forgetting first what the convex collision remembers of it (a new model can
  // be allocated where this one was).
  struct ModelDeleter {
    void operator()(mjModel_* model) const;
  };
  std::unique_ptr<mjModel_, ModelDeleter> model_;
  const HandModel* hand_ = nullptr;
  Protocol protocol_;
  SimMassProperties object_mass_;
  std::string object_name_;
  std::string mjcf_;
  std::vector<int> qpos_of_full_, dof_of_full_, actuator_of_full_;
  int object_body_ = -1, object_qpos_ = -1, object_dof_ = -1, mocap_ = -1;
  int palm_mocap_ = -1, palm_link_ = -1;
  std::vector<int> geom_role_;
  std::vector<int> body_of_link_, link_of_body_;  // 0 other, 1 hand, 2 object
  std::vector<std::pair<std::string, std::string>> excluded_pairs_;
};

/// Routes MuJoCo's warnings and errors away from stdout and MUJOCO_LOG.TXT (errors become C++
/// exceptions). Called by SimScene::build; idempotent and thread-safe.
void install_mujoco_handlers();

}  // namespace dexsynth
