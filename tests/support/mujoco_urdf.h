#pragma once
// MuJoCo as an independent reference for dexsynth's kinematics: loads the same URDF into MuJoCo 2.2.2 and
// maps its bodies and joints to a HandModel's links and q_full coordinates by name. Header-only, shared by
// tests/kinematics and bench/kinematics (which adds tests/ to its include path); it throws
// std::runtime_error and never uses GoogleTest, so benchmarks can use it too.
//
// How the URDF is loaded. MuJoCo's URDF import fuses links joined by fixed joints into their parent and
// strips mesh paths to file names by default. A `<mujoco><compiler .../></mujoco>` element inserted into an
// in-memory copy (MuJoCo's virtual file system: nothing is written, so a read-only assets folder is fine)
// keeps every link as its own body (fusestatic="false"), keeps the relative mesh paths (strippath="false")
// and resolves them against the original URDF's folder (meshdir, which MuJoCo 2.2.2's URDF import
// honours). Visual geometry is discarded, inertias violating the triangle inequality are balanced, and
// boundmass / boundinertia let links without <inertial> move. MuJoCo ignores <mimic>: callers set
// followers from HandModel::full_from_independent. By default MuJoCo has no virtual joints: the URDF root
// body is welded to MuJoCo's world, so MuJoCo's world is dexsynth's base frame B. With
// load_mujoco_urdf_with_virtual_joints the copy also gets dexsynth's six virtual joints (same names, axes
// and order: x, y, z prismatic, roll, pitch, yaw revolute, X_WB = Trans Rx Ry Rz) above the URDF root, so
// MuJoCo's world is dexsynth's world and every coordinate of q_full has a MuJoCo joint.

#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "dexsynth/kinematics/hand_model.h"

namespace dexsynth::testing {

struct MjModelDeleter {
  void operator()(mjModel* model) const { mj_deleteModel(model); }
};
struct MjDataDeleter {
  void operator()(mjData* data) const { mj_deleteData(data); }
};
using MjModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;

namespace detail {

/// Position just after the `>` that closes the `<robot ...>` start tag, skipping comments, processing
/// instructions and `>` inside quoted attribute values; npos when there is none.
inline std::size_t after_robot_start_tag(const std::string& xml) {
  std::size_t at = 0;
  while ((at = xml.find('<', at)) != std::string::npos) {
    if (xml.compare(at, 4, "<!--") == 0) {
      at = xml.find("-->", at);
      if (at == std::string::npos) return at;
      continue;
    }
    if (xml.compare(at, 2, "<?") == 0) {
      at = xml.find("?>", at);
      if (at == std::string::npos) return at;
      continue;
    }
    const bool is_robot = xml.compare(at, 6, "<robot") == 0 && at + 6 < xml.size() &&
                          (std::isspace(static_cast<unsigned char>(xml[at + 6])) || xml[at + 6] == '>');
    if (!is_robot) {
      ++at;
      continue;
    }
    char quote = 0;
    for (std::size_t i = at + 6; i < xml.size(); ++i) {
      if (quote != 0) {
        if (xml[i] == quote) quote = 0;
      } else if (xml[i] == '"' || xml[i] == '\'') {
        quote = xml[i];
      } else if (xml[i] == '>') {
        return i + 1;
      }
    }
    return std::string::npos;
  }
  return std::string::npos;
}

}  // namespace detail

/// What is inserted at the top of the URDF copy.
struct MujocoUrdfOptions {
  /// Empty: the URDF as it is. Otherwise the name of the URDF root link, above which dexsynth's six
  /// virtual joints and links are inserted, hanging from a new fixed root link kVirtualAnchor.
  std::string virtual_joints_above;
};

/// Root link of the inserted virtual chain (welded to MuJoCo's world).
inline constexpr const char* kVirtualAnchor = "dexsynth_mujoco_anchor";
/// A URDF root link named "world" is MuJoCo's world body, which cannot move: with virtual joints the copy
/// renames it to this.
inline constexpr const char* kRenamedWorldRoot = "dexsynth_urdf_root_world";

namespace detail {

/// dexsynth's virtual chain as URDF text, ending in `root` (see HandModelBuilder::add_virtual_chain).
inline std::string virtual_chain(const std::string& root) {
  const char* names[6] = {"x", "y", "z", "roll", "pitch", "yaw"};
  const char* axes[3] = {"1 0 0", "0 1 0", "0 0 1"};
  std::string text = "<link name=\"" + std::string(kVirtualAnchor) + "\"/>";
  std::string parent = kVirtualAnchor;
  for (int i = 0; i < 6; ++i) {
    const std::string child = i == 5 ? root : "virtual_" + std::string(names[i]) + "_link";
    if (i < 5) text += "<link name=\"" + child + "\"/>";
    text += "<joint name=\"virtual_" + std::string(names[i]) + "\" type=\"" +
            (i < 3 ? "prismatic" : "revolute") + "\"><parent link=\"" + parent + "\"/><child link=\"" +
            child + "\"/><axis xyz=\"" + axes[i % 3] +
            "\"/><limit lower=\"-10\" upper=\"10\" effort=\"1\" velocity=\"1\"/></joint>";
    parent = child;
  }
  return text;
}

}  // namespace detail

/// The URDF text with the MuJoCo compiler element (and, if asked, the virtual chain) inserted (see the
/// file comment). Throws when the file cannot be read, has no <robot> element, or already carries a
/// <mujoco> element.
inline std::string urdf_for_mujoco(const std::filesystem::path& urdf_path,
                                   const MujocoUrdfOptions& options = {}) {
  const std::filesystem::path absolute = std::filesystem::absolute(urdf_path).lexically_normal();
  std::ifstream stream(absolute);
  if (!stream) throw std::runtime_error("cannot read URDF '" + absolute.string() + "'");
  std::stringstream buffer;
  buffer << stream.rdbuf();
  std::string xml = buffer.str();
  if (xml.find("<mujoco") != std::string::npos)
    throw std::runtime_error("URDF '" + absolute.string() + "' already has a <mujoco> element");
  std::string root = options.virtual_joints_above;
  if (root == "world") {
    // Only the root's own <link name=...> and the <parent link=...> of its child joints name it.
    const std::regex link_name(R"((<link\s+name\s*=\s*)(["'])world\2)");
    const std::regex parent_link(R"((<parent\s+link\s*=\s*)(["'])world\2)");
    xml = std::regex_replace(xml, link_name, std::string("$1$2") + kRenamedWorldRoot + "$2");
    xml = std::regex_replace(xml, parent_link, std::string("$1$2") + kRenamedWorldRoot + "$2");
    root = kRenamedWorldRoot;
  }
  const std::size_t insert_at = detail::after_robot_start_tag(xml);
  if (insert_at == std::string::npos)
    throw std::runtime_error("URDF '" + absolute.string() + "': no <robot> start tag");
  if (xml[insert_at - 2] == '/') throw std::runtime_error("URDF '" + absolute.string() + "': empty <robot/>");
  const std::string mesh_dir = absolute.parent_path().string() + "/";
  std::string inserted =
      "<mujoco><compiler fusestatic=\"false\" strippath=\"false\" balanceinertia=\"true\" "
      "discardvisual=\"true\" boundmass=\"1e-6\" boundinertia=\"1e-12\" meshdir=\"" +
      mesh_dir + "\"/></mujoco>";
  if (!root.empty()) inserted += detail::virtual_chain(root);
  xml.insert(insert_at, inserted);
  return xml;
}

/// Loads the URDF into MuJoCo as described in the file comment. Throws with MuJoCo's message on failure.
inline MjModelPtr load_mujoco_urdf(const std::filesystem::path& urdf_path,
                                   const MujocoUrdfOptions& options = {}) {
  const std::string xml = urdf_for_mujoco(urdf_path, options);
  // mjVFS holds 2000 file names of 1000 bytes: too big for the stack.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const std::string name = urdf_path.filename().string();
  if (mj_makeEmptyFileVFS(vfs.get(), name.c_str(), static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("MuJoCo: cannot add '" + name + "' to its virtual file system");
  std::memcpy(vfs->filedata[vfs->nfile - 1], xml.data(), xml.size());
  char error[1024] = "";
  mjModel* model = mj_loadXML(name.c_str(), vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (model == nullptr)
    throw std::runtime_error("MuJoCo could not load URDF '" + urdf_path.string() + "': " + error);
  return MjModelPtr(model);
}

/// The hand's URDF with dexsynth's virtual joints in MuJoCo too: MuJoCo's world is dexsynth's world.
inline MjModelPtr load_mujoco_urdf_with_virtual_joints(const HandModel& hand) {
  return load_mujoco_urdf(hand.source_path(), {.virtual_joints_above = hand.link(hand.base_link()).name});
}

inline MjDataPtr make_mujoco_data(const mjModel* model) { return MjDataPtr(mj_makeData(model)); }

/// Correspondence between a HandModel and the MuJoCo model of the same URDF, by name.
struct MujocoCorrespondence {
  std::vector<int> body_of_link;    ///< per dexsynth link: MuJoCo body id, -1 where MuJoCo has none
  std::vector<int> qpos_of_full;    ///< per q_full index: MuJoCo qpos address, -1 where MuJoCo has none
  std::vector<int> dof_of_full;     ///< per q_full index: MuJoCo dof (Jacobian column), -1 where none
  int base_body = -1;               ///< MuJoCo body of the URDF root link
  bool has_virtual_joints = false;  ///< whether MuJoCo's model has the six virtual joints
};

/// Maps by name (dexsynth's virtual links and joints map only when the model was loaded with them; the
/// virtual tip links never do). Throws when a URDF link or moving joint has no MuJoCo counterpart, or
/// when a MuJoCo body (other than its world and the virtual anchor) or joint is left unmatched.
inline MujocoCorrespondence correspond(const HandModel& hand, const mjModel* model) {
  MujocoCorrespondence map;
  map.body_of_link.assign(hand.num_links(), -1);
  map.qpos_of_full.assign(hand.num_full(), -1);
  map.dof_of_full.assign(hand.num_full(), -1);
  map.has_virtual_joints = mj_name2id(model, mjOBJ_BODY, kVirtualAnchor) >= 0;
  std::vector<bool> body_matched(model->nbody, false), joint_matched(model->njnt, false);
  body_matched[0] = true;
  if (map.has_virtual_joints) body_matched[mj_name2id(model, mjOBJ_BODY, kVirtualAnchor)] = true;
  for (int i = 0; i < hand.num_links(); ++i) {
    const Link& link = hand.link(i);
    const bool renamed = map.has_virtual_joints && i == hand.base_link() && link.name == "world";
    const int body = mj_name2id(model, mjOBJ_BODY, renamed ? kRenamedWorldRoot : link.name.c_str());
    if (body < 0 && !link.is_virtual)
      throw std::runtime_error("MuJoCo model has no body for link '" + link.name + "'");
    if (body < 0) continue;
    map.body_of_link[i] = body;
    body_matched[body] = true;
  }
  for (int k = 0; k < hand.num_full(); ++k) {
    const Joint& joint = hand.link(hand.full_joint_link(k)).joint;
    const int id = mj_name2id(model, mjOBJ_JOINT, joint.name.c_str());
    if (id < 0 && !joint.is_virtual)
      throw std::runtime_error("MuJoCo model has no joint '" + joint.name + "'");
    if (id < 0) continue;
    const int expected = joint.type == JointType::kPrismatic ? mjJNT_SLIDE : mjJNT_HINGE;
    if (model->jnt_type[id] != expected)
      throw std::runtime_error("MuJoCo joint '" + joint.name + "' has another type than in dexsynth");
    map.qpos_of_full[k] = model->jnt_qposadr[id];
    map.dof_of_full[k] = model->jnt_dofadr[id];
    joint_matched[id] = true;
  }
  // A URDF root named "world" (Shadow's) is MuJoCo's world body itself when loaded as it is.
  map.base_body = map.body_of_link[hand.base_link()];
  for (int body = 0; body < model->nbody; ++body)
    if (!body_matched[body])
      throw std::runtime_error("MuJoCo body '" + std::string(mj_id2name(model, mjOBJ_BODY, body)) +
                               "' matches no link of the HandModel");
  for (int id = 0; id < model->njnt; ++id)
    if (!joint_matched[id])
      throw std::runtime_error("MuJoCo joint '" + std::string(mj_id2name(model, mjOBJ_JOINT, id)) +
                               "' matches no joint of the HandModel");
  return map;
}

/// Writes q_full (followers included) into qpos: every coordinate MuJoCo has (the virtual ones only when
/// it was loaded with them).
inline void set_qpos(const MujocoCorrespondence& map, const Eigen::Ref<const Eigen::VectorXd>& q_full,
                     mjData* data) {
  for (int k = 0; k < static_cast<int>(map.qpos_of_full.size()); ++k)
    if (map.qpos_of_full[k] >= 0) data->qpos[map.qpos_of_full[k]] = q_full[k];
}

/// Pose of a MuJoCo body in MuJoCo's world (after mj_kinematics).
inline Eigen::Isometry3d body_pose(const mjData* data, int body) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>>(data->xmat + 9 * body);
  X.translation() = Eigen::Map<const Eigen::Vector3d>(data->xpos + 3 * body);
  return X;
}

}  // namespace dexsynth::testing
