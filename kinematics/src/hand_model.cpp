#include "dexsynth/kinematics/hand_model.h"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include <console_bridge/console.h>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include "dexsynth/core/error.h"
#include "dexsynth/kinematics/forward_kinematics.h"

namespace dexsynth {

const char* to_string(JointType type) {
  switch (type) {
    case JointType::kFixed:
      return "fixed";
    case JointType::kRevolute:
      return "revolute";
    case JointType::kContinuous:
      return "continuous";
    case JointType::kPrismatic:
      return "prismatic";
  }
  return "unknown";
}

int HandModel::find_link(const std::string& link_name) const {
  for (int i = 0; i < num_links(); ++i)
    if (links_[i].name == link_name) return i;
  return -1;
}

std::vector<std::string> HandModel::full_joint_names() const {
  std::vector<std::string> names;
  for (int link_index : full_joint_links_) names.push_back(links_[link_index].joint.name);
  return names;
}

std::vector<std::string> HandModel::independent_joint_names() const {
  std::vector<std::string> names;
  for (int link_index : independent_joint_links_) names.push_back(links_[link_index].joint.name);
  return names;
}

Eigen::VectorXd HandModel::full_lower() const {
  Eigen::VectorXd lower(num_full());
  for (int i = 0; i < num_full(); ++i) lower[i] = links_[full_joint_links_[i]].joint.lower;
  return lower;
}

Eigen::VectorXd HandModel::full_upper() const {
  Eigen::VectorXd upper(num_full());
  for (int i = 0; i < num_full(); ++i) upper[i] = links_[full_joint_links_[i]].joint.upper;
  return upper;
}

Eigen::VectorXd HandModel::independent_lower() const {
  Eigen::VectorXd lower(num_independent());
  for (int i = 0; i < num_independent(); ++i) lower[i] = links_[independent_joint_links_[i]].joint.lower;
  return lower;
}

Eigen::VectorXd HandModel::independent_upper() const {
  Eigen::VectorXd upper(num_independent());
  for (int i = 0; i < num_independent(); ++i) upper[i] = links_[independent_joint_links_[i]].joint.upper;
  return upper;
}

Eigen::VectorXd HandModel::full_from_independent(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  require_input(q.size() == num_independent(),
                "hand '" + name_ + "': expected " + std::to_string(num_independent()) +
                    " independent joint values, got " + std::to_string(q.size()));
  Eigen::VectorXd q_full(num_full());
  for (int i = 0; i < num_full(); ++i) {
    const Joint& joint = links_[full_joint_links_[i]].joint;
    q_full[i] = joint.mimic_multiplier * q[joint.independent_index] + joint.mimic_offset;
  }
  return q_full;
}

Eigen::VectorXd HandModel::independent_from_full(const Eigen::Ref<const Eigen::VectorXd>& q_full) const {
  require_input(q_full.size() == num_full(), "hand '" + name_ + "': expected " + std::to_string(num_full()) +
                                                 " joint values (full vector), got " +
                                                 std::to_string(q_full.size()));
  Eigen::VectorXd q(num_independent());
  for (int i = 0; i < num_independent(); ++i)
    q[i] = q_full[links_[independent_joint_links_[i]].joint.full_index];
  return q;
}

Eigen::VectorXd HandModel::canonical_full_configuration() const {
  Eigen::VectorXd q(num_independent());
  for (int i = 0; i < num_independent(); ++i) {
    const Joint& joint = links_[independent_joint_links_[i]].joint;
    const bool limited = std::isfinite(joint.lower) && std::isfinite(joint.upper);
    q[i] = joint.is_virtual || !limited ? 0.0 : 0.75 * joint.lower + 0.25 * joint.upper;
  }
  return full_from_independent(q);
}

// ---------------------------------------------------------------------------------------------------------
// Building from a URDF.

namespace {

/// Collects what urdfdom logs through console_bridge, so its reasons reach our exception text instead of
/// stderr. console_bridge's handler is global: the mutex keeps concurrent loads apart.
class CapturedUrdfLog : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages += (messages.empty() ? "" : "; ") + text;
  }
  std::string messages;
};
std::mutex urdf_parser_mutex;

Eigen::Isometry3d to_isometry(const urdf::Pose& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

struct RawJoint {
  std::string name, type, parent, child;
  int line = 0;
};

}  // namespace

class HandModelBuilder {
 public:
  HandModelBuilder(const std::filesystem::path& urdf_path, const HandModelOptions& options)
      : path_(urdf_path), file_(urdf_path.string()) {
    model_.options_ = options;
    model_.source_path_ = urdf_path;
  }

  HandModel build() {
    require_input(std::filesystem::is_regular_file(path_), "URDF '" + file_ + "': file not found");
    require_input(model_.options_.samples_per_link > 0, "hand options: samples_per_link must be positive");
    require_input(model_.options_.point_cloud_size > 0, "hand options: point_cloud_size must be positive");
    std::ifstream stream(path_);
    std::stringstream buffer;
    buffer << stream.rdbuf();
    const std::string xml = buffer.str();
    require_input(!xml.empty(), "URDF '" + file_ + "': file is empty");

    const std::vector<RawJoint> raw_joints = read_raw_structure(xml);
    urdf::ModelInterfaceSharedPtr urdf_model = parse_with_urdfdom(xml);
    model_.name_ = urdf_model->getName();
    static std::atomic<std::uint64_t> next_id{1};
    model_.id_ = next_id.fetch_add(1);

    add_virtual_chain();
    add_urdf_subtree(*urdf_model, raw_joints, urdf_model->getRoot()->name, kLastVirtualLink,
                     /*joint=*/nullptr);
    assign_coordinates();
    add_finger_tips();
    compute_supporting_joints();
    sample_point_cloud();
    return std::move(model_);
  }

 private:
  std::map<std::string, Eigen::Vector3d> inertial_rpy_;  // link name -> its <inertial><origin rpy>
  static constexpr int kLastVirtualLink = 4;  // virtual_pitch_link; the yaw joint carries the URDF root

  std::string where(const std::string& element) const { return "URDF '" + file_ + "', " + element; }

  /// Every number of the attributes URDF defines as numbers is a whole number token: urdfdom reads
  /// `xyz="0 0.01junk 0"` as 0 0.01 0 (a fuzz_urdf input), so a typo would move a link silently. The
  /// counts and ranges are urdfdom's and the later checks' to judge.
  void require_numeric_attributes(const tinyxml2::XMLElement* element) const {
    static const std::map<std::string, std::vector<std::string>> kNumeric = {
        {"origin", {"xyz", "rpy"}},
        {"axis", {"xyz"}},
        {"box", {"size"}},
        {"cylinder", {"radius", "length"}},
        {"sphere", {"radius"}},
        {"mesh", {"scale"}},
        {"limit", {"lower", "upper", "effort", "velocity"}},
        {"mimic", {"multiplier", "offset"}},
        {"mass", {"value"}},
        {"inertia", {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"}},
        {"dynamics", {"damping", "friction"}},
        {"safety_controller", {"soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity"}},
        {"calibration", {"rising", "falling"}},
        {"color", {"rgba"}}};
    for (; element != nullptr; element = element->NextSiblingElement()) {
      if (const auto found = kNumeric.find(element->Name()); found != kNumeric.end()) {
        for (const std::string& attribute : found->second) {
          const char* text = element->Attribute(attribute.c_str());
          if (text == nullptr) continue;
          std::istringstream tokens(text);
          for (std::string token; tokens >> token;) {
            // from_chars: the C locale's numbers whatever the process's locale (as urdfdom reads them).
            const char* begin = token.data() + (token[0] == '+' ? 1 : 0);
            const char* end = token.data() + token.size();
            double value = 0.0;
            const auto [stop, error] = std::from_chars(begin, end, value);
            require_input(begin != end && error == std::errc() && stop == end,
                          where("line " + std::to_string(element->GetLineNum()) + ", <" + element->Name() +
                                " " + attribute + "=\"" + text + "\">") +
                              ": '" + token + "' is not a number");
          }
        }
      }
      require_numeric_attributes(element->FirstChildElement());
    }
  }

  /// The file order of joints (urdfdom keeps them in a name-sorted map) and the tree checks urdfdom
  /// does not make: two parents for one link, loops, floating and planar joints.
  std::vector<RawJoint> read_raw_structure(const std::string& xml) {
    tinyxml2::XMLDocument document;
    if (document.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS) {
      throw InputError("URDF '" + file_ + "': not valid XML (" + std::string(document.ErrorStr()) + ")");
    }
    const tinyxml2::XMLElement* robot = document.FirstChildElement("robot");
    require_input(robot != nullptr, "URDF '" + file_ + "': no <robot> element");
    require_numeric_attributes(robot->FirstChildElement());
    std::vector<RawJoint> joints;
    std::map<std::string, std::string> parent_of;
    for (const tinyxml2::XMLElement* element = robot->FirstChildElement("joint"); element != nullptr;
         element = element->NextSiblingElement("joint")) {
      RawJoint joint;
      joint.name = element->Attribute("name") ? element->Attribute("name") : "";
      joint.type = element->Attribute("type") ? element->Attribute("type") : "";
      joint.line = element->GetLineNum();
      const tinyxml2::XMLElement* parent = element->FirstChildElement("parent");
      const tinyxml2::XMLElement* child = element->FirstChildElement("child");
      const std::string at = where("joint '" + joint.name + "' (line " + std::to_string(joint.line) + ")");
      require_input(parent && parent->Attribute("link"), at + ": missing <parent link=...>");
      require_input(child && child->Attribute("link"), at + ": missing <child link=...>");
      joint.parent = parent->Attribute("link");
      joint.child = child->Attribute("link");
      require_input(joint.type != "floating",
                    at + ": floating joints cannot be modelled (the base pose is already given by the six "
                         "virtual joints dexsynth inserts)");
      require_input(joint.type != "planar", at + ": planar joints cannot be modelled");
      if (parent_of.count(joint.child)) {
        throw InputError(at + ": link '" + joint.child + "' already has parent '" + parent_of[joint.child] +
                         "'; a link with two parents makes a kinematic loop, which cannot be modelled");
      }
      parent_of[joint.child] = joint.parent;
      joints.push_back(joint);
    }
    // The inertial frames' rpy as written: urdfdom keeps only a quaternion, whose matrix differs from the
    // rpy product in the last bits, and MuJoCo's simulation amplifies those.
    for (const tinyxml2::XMLElement* element = robot->FirstChildElement("link"); element != nullptr;
         element = element->NextSiblingElement("link")) {
      const tinyxml2::XMLElement* inertial = element->FirstChildElement("inertial");
      const tinyxml2::XMLElement* origin = inertial ? inertial->FirstChildElement("origin") : nullptr;
      const char* rpy = origin ? origin->Attribute("rpy") : nullptr;
      Eigen::Vector3d values = Eigen::Vector3d::Zero();
      if (rpy && element->Attribute("name") &&
          std::sscanf(rpy, "%lf %lf %lf", &values.x(), &values.y(), &values.z()) == 3)
        inertial_rpy_[element->Attribute("name")] = values;
    }
    for (const auto& [child, parent] : parent_of) {
      std::set<std::string> seen{child};
      for (std::string link = parent; parent_of.count(link); link = parent_of[link]) {
        require_input(seen.insert(link).second,
                      where("link '" + child + "'") + ": kinematic loop through link '" + link + "'");
      }
    }
    return joints;
  }

  urdf::ModelInterfaceSharedPtr parse_with_urdfdom(const std::string& xml) {
    std::lock_guard<std::mutex> lock(urdf_parser_mutex);
    CapturedUrdfLog log;
    console_bridge::useOutputHandler(&log);
    urdf::ModelInterfaceSharedPtr parsed = urdf::parseURDF(xml);
    console_bridge::restorePreviousOutputHandler();
    if (!parsed || !parsed->getRoot()) {
      throw InputError("URDF '" + file_ + "': urdfdom could not parse it" +
                       (log.messages.empty() ? std::string() : " (" + log.messages + ")"));
    }
    return parsed;
  }

  void add_virtual_chain() {
    const char* names[6] = {"virtual_x",    "virtual_y",     "virtual_z",
                            "virtual_roll", "virtual_pitch", "virtual_yaw"};
    for (int i = 0; i < 5; ++i) {
      Link link;
      link.name = std::string(names[i]) + "_link";
      link.parent = i - 1;
      link.is_virtual = true;
      link.joint = virtual_joint(names[i], i);
      if (i > 0) model_.links_[i - 1].children.push_back(i);
      model_.links_.push_back(std::move(link));
    }
    yaw_joint_ = virtual_joint(names[5], 5);
    for (const char* name : names)
      reserved_names_.insert(name), reserved_names_.insert(std::string(name) + "_link");
  }

  Joint virtual_joint(const std::string& name, int axis) const {
    Joint joint;
    joint.name = name;
    joint.is_virtual = true;
    joint.type = axis < 3 ? JointType::kPrismatic : JointType::kRevolute;
    joint.axis_J = Eigen::Vector3d::Unit(axis % 3);
    const double limit =
        axis < 3 ? model_.options_.virtual_translation_limit : model_.options_.virtual_rotation_limit;
    joint.lower = -limit;
    joint.upper = limit;
    return joint;
  }

  void add_urdf_subtree(const urdf::ModelInterface& urdf_model, const std::vector<RawJoint>& raw_joints,
                        const std::string& link_name, int parent_index, const urdf::Joint* urdf_joint) {
    const urdf::LinkConstSharedPtr urdf_link = urdf_model.getLink(link_name);
    require_input(urdf_link != nullptr, where("link '" + link_name + "'") + ": referenced but not defined");
    Link link;
    link.name = link_name;
    link.parent = parent_index;
    if (urdf_joint == nullptr) {
      link.joint = yaw_joint_;
      model_.base_link_ = model_.num_links();
    } else {
      require_input(
          !reserved_names_.count(urdf_joint->name),
          where("joint '" + urdf_joint->name + "'") + ": name clashes with a virtual joint of dexsynth");
      link.joint = convert_joint(*urdf_joint);
    }
    require_input(!reserved_names_.count(link_name),
                  where("link '" + link_name + "'") + ": name clashes with a virtual link of dexsynth");
    for (const auto& visual : urdf_link->visual_array)
      add_geometry(link, *visual->geometry, visual->origin, false);
    for (const auto& collision : urdf_link->collision_array)
      add_geometry(link, *collision->geometry, collision->origin, true);
    if (urdf_link->inertial) {
      const auto rpy = inertial_rpy_.find(link_name);  // (Eigen's default vector is not zero)
      link.inertial = convert_inertial(*urdf_link->inertial,
                                       rpy == inertial_rpy_.end() ? Eigen::Vector3d::Zero() : rpy->second);
    }
    const int index = model_.num_links();
    model_.links_[parent_index].children.push_back(index);
    model_.links_.push_back(std::move(link));
    for (const RawJoint& raw : raw_joints) {
      if (raw.parent != link_name) continue;
      const urdf::JointConstSharedPtr child_joint = urdf_model.getJoint(raw.name);
      require_input(child_joint != nullptr,
                    where("joint '" + raw.name + "'") + ": not understood by urdfdom");
      add_urdf_subtree(urdf_model, raw_joints, raw.child, index, child_joint.get());
    }
  }

  Joint convert_joint(const urdf::Joint& source) {
    const std::string at = where("joint '" + source.name + "'");
    Joint joint;
    joint.name = source.name;
    joint.X_PJ = to_isometry(source.parent_to_joint_origin_transform);
    switch (source.type) {
      case urdf::Joint::REVOLUTE:
        joint.type = JointType::kRevolute;
        break;
      case urdf::Joint::CONTINUOUS:
        joint.type = JointType::kContinuous;
        break;
      case urdf::Joint::PRISMATIC:
        joint.type = JointType::kPrismatic;
        break;
      case urdf::Joint::FIXED:
        joint.type = JointType::kFixed;
        break;
      case urdf::Joint::FLOATING:
        throw InputError(at + ": floating joints cannot be modelled");
      case urdf::Joint::PLANAR:
        throw InputError(at + ": planar joints cannot be modelled");
      default:
        throw InputError(at + ": unknown joint type");
    }
    if (!joint.is_movable()) return joint;
    const Eigen::Vector3d axis(source.axis.x, source.axis.y, source.axis.z);
    require_input(axis.allFinite() && axis.norm() > 1e-12,
                  at + ": <axis xyz> is zero; a moving joint needs a direction");
    joint.axis_J = axis.normalized();
    if (joint.type != JointType::kContinuous) {
      require_input(source.limits != nullptr, at + ": a " + std::string(to_string(joint.type)) +
                                                  " joint needs <limit lower=... upper=...>");
      joint.lower = source.limits->lower;
      joint.upper = source.limits->upper;
      require_input(std::isfinite(joint.lower) && std::isfinite(joint.upper),
                    at + ": <limit> lower and upper must be finite");
      require_input(joint.lower <= joint.upper, at + ": <limit> lower " + std::to_string(joint.lower) +
                                                    " is greater than upper " + std::to_string(joint.upper));
    }
    if (source.mimic) {
      joint.mimic_of = source.mimic->joint_name;
      joint.mimic_multiplier = source.mimic->multiplier;
      joint.mimic_offset = source.mimic->offset;
      require_input(std::isfinite(joint.mimic_multiplier) && std::isfinite(joint.mimic_offset),
                    at + ": <mimic> multiplier and offset must be finite");
    }
    return joint;
  }

  std::filesystem::path resolve_mesh_path(const std::string& filename, const std::string& at) const {
    const std::filesystem::path urdf_dir = std::filesystem::absolute(path_).lexically_normal().parent_path();
    std::vector<std::filesystem::path> candidates;
    const std::string package_prefix = "package://", file_prefix = "file://";
    if (filename.rfind(package_prefix, 0) == 0) {
      const std::string rest = filename.substr(package_prefix.size());
      const size_t slash = rest.find('/');
      require_input(slash != std::string::npos, at + ": malformed package URI '" + filename + "'");
      const std::string package = rest.substr(0, slash), inside = rest.substr(slash + 1);
      std::vector<std::filesystem::path> roots = model_.options_.package_paths;
      if (const char* ros_path = std::getenv("ROS_PACKAGE_PATH")) {
        std::stringstream paths(ros_path);
        for (std::string entry; std::getline(paths, entry, ':');)
          if (!entry.empty()) roots.emplace_back(entry);
      }
      for (const auto& root : roots) candidates.push_back(root / package / inside);
      // A package is usually an ancestor folder of the URDF, or the URDF's folder stands in for it.
      for (std::filesystem::path dir = urdf_dir; !dir.empty(); dir = dir.parent_path()) {
        if (dir.filename() == package) candidates.push_back(dir / inside);
        candidates.push_back(dir / inside);
        if (dir == dir.parent_path()) break;
      }
    } else if (filename.rfind(file_prefix, 0) == 0) {
      candidates.emplace_back(filename.substr(file_prefix.size()));
    } else {
      const std::filesystem::path given(filename);
      candidates.push_back(given.is_absolute() ? given : urdf_dir / given);
    }
    for (const auto& candidate : candidates)
      if (std::filesystem::is_regular_file(candidate)) return candidate;
    return candidates.empty() ? std::filesystem::path(filename) : candidates.front();
  }

  // The inertia about the centre of mass, rotated into the link axes by the URDF's rpy (fixed axes X, Y,
  // Z: R = Rz Ry Rx).
  static std::optional<LinkInertial> convert_inertial(const urdf::Inertial& urdf_inertial,
                                                      const Eigen::Vector3d& rpy) {
    if (!(urdf_inertial.mass > 0.0 && std::isfinite(urdf_inertial.mass))) return std::nullopt;
    LinkInertial inertial;
    inertial.mass = urdf_inertial.mass;
    const urdf::Vector3& p = urdf_inertial.origin.position;
    inertial.p_LCm = Eigen::Vector3d(p.x, p.y, p.z);
    const Eigen::Matrix3d R_LI = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                                     .toRotationMatrix();
    Eigen::Matrix3d I_I;
    I_I << urdf_inertial.ixx, urdf_inertial.ixy, urdf_inertial.ixz,  //
        urdf_inertial.ixy, urdf_inertial.iyy, urdf_inertial.iyz,     //
        urdf_inertial.ixz, urdf_inertial.iyz, urdf_inertial.izz;
    inertial.I_L = R_LI * I_I * R_LI.transpose();
    return inertial;
  }

  void add_geometry(Link& link, const urdf::Geometry& geometry, const urdf::Pose& origin, bool is_collision) {
    const std::string kind = is_collision ? "collision" : "visual";
    const std::string at = where("link '" + link.name + "' " + kind);
    LinkGeometry piece;
    piece.X_LG = to_isometry(origin);
    switch (geometry.type) {
      case urdf::Geometry::BOX: {
        const auto& box = static_cast<const urdf::Box&>(geometry);
        require_input(box.dim.x > 0 && box.dim.y > 0 && box.dim.z > 0, at + ": <box size> must be positive");
        piece.shape = Shape::box(Eigen::Vector3d(box.dim.x, box.dim.y, box.dim.z));
        break;
      }
      case urdf::Geometry::SPHERE: {
        const auto& sphere = static_cast<const urdf::Sphere&>(geometry);
        require_input(sphere.radius > 0, at + ": <sphere radius> must be positive");
        piece.shape = Shape::sphere(sphere.radius);
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& cylinder = static_cast<const urdf::Cylinder&>(geometry);
        require_input(cylinder.radius > 0 && cylinder.length > 0,
                      at + ": <cylinder radius length> must be positive");
        piece.shape = Shape::cylinder(cylinder.radius, cylinder.length);
        break;
      }
      case urdf::Geometry::MESH: {
        const auto& mesh = static_cast<const urdf::Mesh&>(geometry);
        const std::filesystem::path file = resolve_mesh_path(mesh.filename, at).lexically_normal();
        const Eigen::Vector3d scale(mesh.scale.x, mesh.scale.y, mesh.scale.z);
        std::shared_ptr<const TriangleMesh> loaded;
        try {
          loaded = load_cached_mesh(file, scale);
        } catch (const InputError& error) {
          if (is_collision) throw InputError(at + ": " + error.what());
          // Visual meshes only feed the surface samples, and the collision geometry can stand in.
          model_.warnings_.push_back(at + ": " + error.what() + "; using the collision geometry instead");
          return;
        }
        piece.shape = Shape::from_mesh(loaded, file.string());
        break;
      }
      default:
        throw InputError(at + ": unsupported geometry type");
    }
    (is_collision ? link.collisions : link.visuals).push_back(std::move(piece));
  }

  std::shared_ptr<const TriangleMesh> load_cached_mesh(const std::filesystem::path& file,
                                                       const Eigen::Vector3d& scale) {
    const std::string key = file.string() + "|" + std::to_string(scale.x()) + "," +
                            std::to_string(scale.y()) + "," + std::to_string(scale.z());
    auto found = mesh_cache_.find(key);
    if (found != mesh_cache_.end()) return found->second;
    auto mesh = std::make_shared<const TriangleMesh>(load_mesh(file, scale));
    mesh_cache_[key] = mesh;
    return mesh;
  }

  void assign_coordinates() {
    std::map<std::string, int> link_of_joint;
    for (int i = 0; i < model_.num_links(); ++i) {
      Link& link = model_.links_[i];
      if (!link.joint.is_movable()) continue;
      link.joint.full_index = model_.num_full();
      model_.full_joint_links_.push_back(i);
      link_of_joint[link.joint.name] = i;
    }
    // Resolve each follower to its ultimate leader, compounding multipliers and offsets along the chain.
    for (int link_index : model_.full_joint_links_) {
      Joint& joint = model_.links_[link_index].joint;
      if (!joint.is_mimic()) continue;
      const std::string at = where("joint '" + joint.name + "' <mimic>");
      double multiplier = joint.mimic_multiplier, offset = joint.mimic_offset;
      std::string leader = joint.mimic_of;
      std::set<std::string> visited{joint.name};
      while (true) {
        auto found = link_of_joint.find(leader);
        require_input(found != link_of_joint.end(),
                      at + ": follows '" + leader + "', which is not a moving joint of this URDF");
        require_input(visited.insert(leader).second, at + ": mimic joints follow each other in a cycle");
        const Joint& next = model_.links_[found->second].joint;
        require_input(!next.is_virtual, at + ": cannot follow a virtual joint");
        if (!next.is_mimic()) break;
        offset = multiplier * next.mimic_offset + offset;
        multiplier *= next.mimic_multiplier;
        leader = next.mimic_of;
      }
      joint.mimic_of = leader;
      joint.mimic_multiplier = multiplier;
      joint.mimic_offset = offset;
    }
    for (int link_index : model_.full_joint_links_) {
      Joint& joint = model_.links_[link_index].joint;
      if (joint.is_mimic()) continue;
      joint.independent_index = model_.num_independent();
      model_.independent_joint_links_.push_back(link_index);
    }
    for (int link_index : model_.full_joint_links_) {
      Joint& joint = model_.links_[link_index].joint;
      if (joint.is_mimic())
        joint.independent_index = model_.links_[link_of_joint[joint.mimic_of]].joint.independent_index;
    }
  }

  /// A finger link is a link with geometry, below a moving URDF joint, none of whose descendants has
  /// geometry (sensor frames hanging off it do not count). Its tip is the point of its geometry farthest
  /// from the last moving joint above it, i.e. the far end along the finger.
  void add_finger_tips() {
    std::vector<bool> geometry_below(model_.num_links(), false);
    for (int i = model_.num_links() - 1; i > model_.base_link_; --i)
      if (geometry_below[i] || model_.links_[i].has_geometry())
        geometry_below[model_.links_[i].parent] = true;
    std::vector<int> finger_links;
    for (int i = model_.base_link_ + 1; i < model_.num_links(); ++i) {
      if (!model_.links_[i].has_geometry() || geometry_below[i]) continue;
      bool below_moving_joint = false;
      for (int up = i; up > model_.base_link_; up = model_.links_[up].parent)
        below_moving_joint |= model_.links_[up].joint.is_movable();
      if (below_moving_joint) finger_links.push_back(i);
    }
    Random random(model_.options_.seed ^ 0x7469707374697073ULL);
    for (int finger_link : finger_links) {
      // The last moving joint's origin, expressed in the finger link's frame.
      Eigen::Isometry3d X_JL = Eigen::Isometry3d::Identity();
      int up = finger_link;
      while (!model_.links_[up].joint.is_movable()) {
        X_JL = model_.links_[up].joint.X_PJ * X_JL;
        up = model_.links_[up].parent;
      }
      const Eigen::Vector3d p_LJ = X_JL.inverse().translation();
      const SurfaceSamples samples = link_surface_samples(model_.links_[finger_link], 2048, random);
      Eigen::Index farthest = 0;
      (samples.points.rowwise() - p_LJ.transpose()).rowwise().squaredNorm().maxCoeff(&farthest);
      FingerTip tip;
      tip.finger_link = finger_link;
      tip.p_LT = samples.points.row(farthest).transpose();
      Link link;
      link.name = model_.links_[finger_link].name + "_virtual_tip";
      require_input(model_.find_link(link.name) < 0,
                    where("link '" + link.name + "'") + ": name clashes with a virtual tip link of dexsynth");
      link.parent = finger_link;
      link.is_virtual = true;
      link.joint.name = link.name + "_joint";
      link.joint.X_PJ.translation() = tip.p_LT;
      tip.tip_link = model_.num_links();
      model_.links_[finger_link].children.push_back(tip.tip_link);
      model_.links_.push_back(std::move(link));
      model_.finger_tips_.push_back(tip);
    }
  }

  /// Area-weighted samples over a link's visual geometry, or its collision geometry when it has no
  /// (loadable) visuals, in the link frame.
  static SurfaceSamples link_surface_samples(const Link& link, int count, Random& random) {
    const std::vector<LinkGeometry>& pieces = link.visuals.empty() ? link.collisions : link.visuals;
    std::vector<double> areas;
    double total_area = 0.0;
    for (const LinkGeometry& piece : pieces)
      areas.push_back(piece.shape.surface_area()), total_area += areas.back();
    SurfaceSamples samples;
    samples.points.resize(count, 3);
    samples.normals.resize(count, 3);
    int filled = 0;
    for (size_t k = 0; k < pieces.size(); ++k) {
      // Largest-remainder split of the count over pieces by area, so the union stays area-weighted.
      const int share = k + 1 == pieces.size() ? count - filled
                                               : static_cast<int>(std::lround(count * areas[k] / total_area));
      const int piece_count = std::clamp(share, 0, count - filled);
      const SurfaceSamples piece_samples = sample_surface(pieces[k].shape, piece_count, random);
      for (int i = 0; i < piece_count; ++i) {
        samples.points.row(filled + i) = pieces[k].X_LG * Eigen::Vector3d(piece_samples.points.row(i));
        samples.normals.row(filled + i) =
            pieces[k].X_LG.linear() * Eigen::Vector3d(piece_samples.normals.row(i));
      }
      filled += piece_count;
    }
    samples.points.conservativeResize(filled, 3);
    samples.normals.conservativeResize(filled, 3);
    return samples;
  }

  void compute_supporting_joints() {
    model_.supporting_joint_links_.resize(model_.num_links());
    for (int i = 0; i < model_.num_links(); ++i) {
      const Link& link = model_.links_[i];
      std::vector<int> path =
          link.parent >= 0 ? model_.supporting_joint_links_[link.parent] : std::vector<int>{};
      if (link.joint.is_movable()) path.push_back(i);
      model_.supporting_joint_links_[i] = std::move(path);
    }
  }

  void sample_point_cloud() {
    Random random(model_.options_.seed);
    const int per_link = model_.options_.samples_per_link;
    HandData data(model_);
    forward_kinematics(model_, data, model_.canonical_full_configuration());
    std::vector<int> sample_link;
    Points3 p_L_all(0, 3), p_W_all(0, 3);
    for (int i = 0; i < model_.num_links(); ++i) {
      const Link& link = model_.links_[i];
      if (!link.has_geometry()) continue;
      const SurfaceSamples samples = link_surface_samples(link, per_link, random);
      const Eigen::Index offset = p_L_all.rows();
      p_L_all.conservativeResize(offset + samples.points.rows(), 3);
      p_W_all.conservativeResize(offset + samples.points.rows(), 3);
      for (Eigen::Index k = 0; k < samples.points.rows(); ++k) {
        p_L_all.row(offset + k) = samples.points.row(k);
        p_W_all.row(offset + k) = (data.X_WL[i] * Eigen::Vector3d(samples.points.row(k))).transpose();
        sample_link.push_back(i);
      }
    }
    require_input(p_L_all.rows() > 0, "URDF '" + file_ + "': no link has geometry to sample");
    std::vector<int> chosen = farthest_point_sampling(p_W_all, model_.options_.point_cloud_size, 0);
    // Grouped by link, FPS order within a link: the same index is on the same link at every q.
    std::stable_sort(chosen.begin(), chosen.end(),
                     [&](int a, int b) { return sample_link[a] < sample_link[b]; });
    HandPointCloud& cloud = model_.point_cloud_;
    cloud.p_L.resize(static_cast<Eigen::Index>(chosen.size()), 3);
    for (size_t k = 0; k < chosen.size(); ++k) {
      cloud.link.push_back(sample_link[chosen[k]]);
      cloud.p_L.row(static_cast<Eigen::Index>(k)) = p_L_all.row(chosen[k]);
    }
  }

  std::filesystem::path path_;
  std::string file_;
  HandModel model_;
  Joint yaw_joint_;
  std::set<std::string> reserved_names_;
  std::map<std::string, std::shared_ptr<const TriangleMesh>> mesh_cache_;
};

HandModel HandModel::from_urdf(const std::filesystem::path& urdf_path, const HandModelOptions& options) {
  return HandModelBuilder(urdf_path, options).build();
}

}  // namespace dexsynth
