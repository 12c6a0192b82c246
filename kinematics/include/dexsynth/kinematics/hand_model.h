#pragma once
// HandModel: an immutable kinematic tree built from a URDF, with six virtual root joints, virtual fingertip
// links, per-link geometry and the paper's 512-point robot point cloud. Algorithms that fill a HandData
// from a configuration live in forward_kinematics.h.
//
// Coordinates. The full vector q_full = [x, y, z, roll, pitch, yaw, URDF joints...] holds every movable
// joint, URDF joints in depth-first order (children in file order), mimic followers included: this is
// the layout of the paper's data. The independent vector q (what a solver moves) drops the mimic
// followers, which are set from their leader as multiplier * leader + offset. Without mimic joints the
// two are the same. Base pose: X_WB = Trans(x, y, z) Rx(roll) Ry(pitch) Rz(yaw).

#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "dexsynth/geometry/shape.h"

namespace dexsynth {

enum class JointType { kFixed, kRevolute, kContinuous, kPrismatic };
const char* to_string(JointType type);

/// The joint between a link and its parent link.
struct Joint {
  std::string name;
  JointType type = JointType::kFixed;
  Eigen::Vector3d axis_J = Eigen::Vector3d::UnitZ();       ///< unit axis in the joint frame J (= child frame)
  Eigen::Isometry3d X_PJ = Eigen::Isometry3d::Identity();  ///< parent link frame to J at zero position
  int full_index = -1;                                     ///< index in q_full; -1 for a fixed joint
  int independent_index = -1;  ///< index in q of this joint, or of its leader for a mimic follower
  double lower = -std::numeric_limits<double>::infinity();  ///< limits; infinite for continuous joints
  double upper = std::numeric_limits<double>::infinity();
  std::string mimic_of;           ///< name of the URDF joint it follows; empty when independent
  double mimic_multiplier = 1.0;  ///< q_full[full_index] = multiplier * q[independent_index] + offset
  double mimic_offset = 0.0;      ///< (compounded along chains of mimic joints)
  bool is_virtual = false;        ///< one of the six root joints dexsynth inserts

  bool is_movable() const { return type != JointType::kFixed; }
  bool is_mimic() const { return !mimic_of.empty(); }
};

/// A piece of visual or collision geometry fixed on a link.
struct LinkGeometry {
  Shape shape;
  Eigen::Isometry3d X_LG = Eigen::Isometry3d::Identity();  ///< shape frame G in the link frame L
};

/// A link's mass properties as its URDF <inertial> gives them.
struct LinkInertial {
  double mass = 0.0;
  Eigen::Vector3d p_LCm = Eigen::Vector3d::Zero();  ///< centre of mass in the link frame
  Eigen::Matrix3d I_L = Eigen::Matrix3d::Zero();    ///< inertia about the centre of mass, link axes
};

struct Link {
  std::string name;
  int parent = -1;  ///< index of the parent link; -1 only for the first virtual link (its parent is world)
  Joint joint;      ///< joint from the parent (or world) to this link
  std::vector<int> children;
  std::vector<LinkGeometry> visuals;
  std::vector<LinkGeometry> collisions;
  /// From the URDF; absent when it has none or its mass is not positive and finite (and for virtual links).
  std::optional<LinkInertial> inertial;
  bool is_virtual = false;  ///< inserted by dexsynth: the virtual root chain and the fingertip links

  bool has_geometry() const { return !visuals.empty() || !collisions.empty(); }
};

/// The distal end of a finger, found from the geometry (see HandModel::tip_links()).
struct FingerTip {
  int tip_link = -1;     ///< the virtual tip link
  int finger_link = -1;  ///< the link with geometry it is fixed to
  Eigen::Vector3d p_LT;  ///< tip point in the finger link's frame
};

/// The paper's robot point cloud: points fixed on links, in a fixed order (grouped by link).
struct HandPointCloud {
  std::vector<int> link;  ///< link index of each point
  Points3 p_L;            ///< each point in its link's frame
  int size() const { return static_cast<int>(link.size()); }
};

struct HandModelOptions {
  int samples_per_link = 512;              ///< area-weighted samples on each link's surface
  int point_cloud_size = 512;              ///< points kept by farthest-point sampling over the union
  std::uint64_t seed = 0;                  ///< seed of the surface sampling
  double virtual_translation_limit = 1.0;  ///< |x|, |y|, |z| bounds of the base in metres
  double virtual_rotation_limit = 3.141592653589793;  ///< |roll|, |pitch|, |yaw| bounds in radians
  /// Extra directories searched for `package://NAME/...` meshes (ROS_PACKAGE_PATH is searched too).
  std::vector<std::filesystem::path> package_paths;
};

class HandModel {
 public:
  /// Builds the model from a URDF file. Throws InputError naming the file and element for anything it
  /// cannot model: floating or planar joints, a kinematic loop or a link with two parents, a missing
  /// collision mesh file, lower > upper, a zero axis, a mimic of an unknown joint, a name clash with the
  /// virtual joints. A missing or unreadable visual mesh only adds a warning: sampling then falls back to
  /// the link's collision geometry.
  static HandModel from_urdf(const std::filesystem::path& urdf_path, const HandModelOptions& options = {});

  const std::string& name() const { return name_; }
  const std::filesystem::path& source_path() const { return source_path_; }
  const std::vector<std::string>& warnings() const { return warnings_; }
  /// Names this model's contents within the process: every load gets a new id, copies share it (a model
  /// never changes after loading). Caches of derived data (the collision hulls) key on it.
  std::uint64_t id() const { return id_; }

  /// Links in topological order (a parent before its children); the first five are the virtual
  /// chain (x, y, z, roll, pitch; the yaw joint carries the URDF root), then the URDF root, the URDF links
  /// depth first, and the virtual tip links last.
  const std::vector<Link>& links() const { return links_; }
  int num_links() const { return static_cast<int>(links_.size()); }
  const Link& link(int index) const { return links_[index]; }
  /// Index of a link by name, or -1.
  int find_link(const std::string& name) const;
  /// Index of the URDF root link (the hand base B).
  int base_link() const { return base_link_; }

  int num_full() const { return static_cast<int>(full_joint_links_.size()); }
  int num_independent() const { return static_cast<int>(independent_joint_links_.size()); }
  static constexpr int kNumVirtual = 6;
  /// Link whose joint is coordinate i of q_full / of q.
  int full_joint_link(int i) const { return full_joint_links_[i]; }
  int independent_joint_link(int i) const { return independent_joint_links_[i]; }
  std::vector<std::string> full_joint_names() const;
  std::vector<std::string> independent_joint_names() const;

  /// Bounds of q_full and q (joint limits; virtual joints per the options; continuous joints infinite).
  Eigen::VectorXd full_lower() const;
  Eigen::VectorXd full_upper() const;
  Eigen::VectorXd independent_lower() const;
  Eigen::VectorXd independent_upper() const;

  /// q_full from q: mimic followers computed from their leaders.
  Eigen::VectorXd full_from_independent(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// q from q_full: the leaders' values (followers are read, not checked).
  Eigen::VectorXd independent_from_full(const Eigen::Ref<const Eigen::VectorXd>& q_full) const;
  /// The paper's canonical configuration: virtual joints 0, others lower * 0.75 + upper * 0.25 (0 for
  /// unlimited joints), followers from their leaders. Size num_full().
  Eigen::VectorXd canonical_full_configuration() const;

  const std::vector<FingerTip>& finger_tips() const { return finger_tips_; }
  const HandPointCloud& point_cloud() const { return point_cloud_; }
  const HandModelOptions& options() const { return options_; }

  /// Per link: the movable-joint links on its path from the world, root first (itself included when
  /// its own joint moves). Used by the Jacobians.
  const std::vector<int>& supporting_joint_links(int link) const { return supporting_joint_links_[link]; }

 private:
  friend class HandModelBuilder;
  HandModel() = default;

  std::uint64_t id_ = 0;
  std::string name_;
  std::filesystem::path source_path_;
  std::vector<std::string> warnings_;
  std::vector<Link> links_;
  int base_link_ = -1;
  std::vector<int> full_joint_links_;
  std::vector<int> independent_joint_links_;
  std::vector<FingerTip> finger_tips_;
  HandPointCloud point_cloud_;
  HandModelOptions options_;
  std::vector<std::vector<int>> supporting_joint_links_;
};

}  // namespace dexsynth
