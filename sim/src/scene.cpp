#include "dexsynth/sim/scene.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <map>
#include <mutex>
#include <numeric>
#include <set>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include <mujoco/mujoco.h>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "dexsynth/core/error.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dexsynth/sim/collision.h"
#include "dexsynth/sim/fast_paths.h"
#include "dexsynth/sim/validator.h"

namespace dexsynth {
namespace {

constexpr const char* kObjectBody = "dexsynth_object";
constexpr const char* kHandTarget = "dexsynth_hand_target";
constexpr const char* kPalmTarget = "dexsynth_palm_target";

// MuJoCo errors end the process by default; as exceptions they become one failed grasp or a clear
// message. Warnings are counted in mjData::warning, which is what the validator reads.
void throw_mujoco_error(const char* message) { throw std::runtime_error(std::string("MuJoCo: ") + message); }
void ignore_mujoco_warning(const char*) {}

std::string num(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", value == 0.0 ? 0.0 : value);
  return buffer;
}
std::string num9(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.9g", value == 0.0 ? 0.0 : value);
  return buffer;
}
std::string vec(const Eigen::Vector3d& v) { return num(v.x()) + " " + num(v.y()) + " " + num(v.z()); }
std::string quat(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  return num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " + num(q.z());
}
template <size_t N>
std::string list(const std::array<double, N>& values) {
  std::string out;
  for (size_t i = 0; i < N; ++i) out += (i ? " " : "") + num(values[i]);
  return out;
}

std::string xml_escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string vertex_list(const Points3& vertices, const Eigen::Isometry3d& X = Eigen::Isometry3d::Identity()) {
  std::string out;
  out.reserve(vertices.rows() * 36);
  for (Eigen::Index i = 0; i < vertices.rows(); ++i) {
    const Eigen::Vector3d p = X * Eigen::Vector3d(vertices.row(i).transpose());
    out += num9(p.x()) + " " + num9(p.y()) + " " + num9(p.z()) + " ";
  }
  return out;
}

// MuJoCo's names for hand bodies: the link name, except where it clashes with MuJoCo's own world body
// or dexsynth's bodies (ShadowHand's URDF root is called "world").
std::string body_name(const std::string& link) {
  if (link == "world" || link == kObjectBody || link == kHandTarget || link == kPalmTarget)
    return "dexsynth_hand_" + link;
  return link;
}

// Each link's URDF inertial, as MuJoCo accepts it: some URDFs give zero or negative principal moments
// (ShadowHand's tip links), which MuJoCo refuses. Links without one get their inertia from their collision
// geometry (MuJoCo's inertiafromgeom).
std::map<std::string, LinkInertial> simulated_inertials(const HandModel& hand) {
  std::map<std::string, LinkInertial> inertials;
  for (const Link& link : hand.links()) {
    if (!link.inertial) continue;
    LinkInertial inertial = *link.inertial;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(inertial.I_L);
    const Eigen::Vector3d moments = eigen.eigenvalues().cwiseMax(1e-10);
    inertial.I_L = eigen.eigenvectors() * moments.asDiagonal() * eigen.eigenvectors().transpose();
    inertials[link.name] = inertial;
  }
  return inertials;
}

struct XmlInput {
  const HandModel* hand;
  const SimObject* object;
  const Protocol* protocol;
  const SceneOptions* options;
  SimMassProperties mass;
  std::map<std::string, LinkInertial> inertials;
  std::vector<std::pair<std::string, std::string>> excluded;
  int palm_link = -1;  // welded too (rigid wrist), -1 when only the root is
};

// The deepest link whose subtree holds every finger tip (ShadowHand's palm), when movable joints lie
// between it and the URDF root (ShadowHand's WRJ2, WRJ1): -1 otherwise, and for hands with fewer than two
// tips. The grasp controller holds these joints (they carry every finger).
int wrist_carried_palm(const HandModel& hand) {
  if (hand.finger_tips().size() < 2) return -1;
  auto chain = [&](int link) {
    std::vector<int> up;
    for (int l = link; l >= 0; l = hand.link(l).parent) up.insert(up.begin(), l);
    return up;  // root first
  };
  std::vector<int> common = chain(hand.finger_tips()[0].finger_link);
  for (const FingerTip& tip : hand.finger_tips()) {
    const std::vector<int> other = chain(tip.finger_link);
    size_t n = 0;
    while (n < common.size() && n < other.size() && common[n] == other[n]) ++n;
    common.resize(n);
  }
  // The root chain ends at the base link; look for movable joints between it and the common ancestor.
  bool below_base = false, movable = false;
  int palm = -1;
  for (int l : common) {
    if (below_base && hand.link(l).joint.is_movable()) movable = true;
    if (l == hand.base_link()) below_base = true;
    if (below_base && !hand.link(l).is_virtual) palm = l;
  }
  return movable ? palm : -1;
}

void write_geom(std::ostringstream& xml, const LinkGeometry& geometry, const std::string& mesh_name,
                const std::string& attributes) {
  const Shape& shape = geometry.shape;
  const std::string pose =
      " pos=\"" + vec(geometry.X_LG.translation()) + "\" quat=\"" + quat(geometry.X_LG.linear()) + "\"";
  switch (shape.type) {
    case ShapeType::kBox:
      xml << "<geom type=\"box\" size=\"" << vec(0.5 * shape.box_size) << "\"" << pose << attributes
          << "/>\n";
      break;
    case ShapeType::kSphere:
      xml << "<geom type=\"sphere\" size=\"" << num(shape.radius) << "\"" << pose << attributes << "/>\n";
      break;
    case ShapeType::kCylinder:
      xml << "<geom type=\"cylinder\" size=\"" << num(shape.radius) << " " << num(0.5 * shape.length) << "\""
          << pose << attributes << "/>\n";
      break;
    case ShapeType::kMesh:
      xml << "<geom type=\"mesh\" mesh=\"" << mesh_name << "\"" << pose << attributes << "/>\n";
      break;
  }
}

// The scene's MJCF text, one section per method, in MJCF order (generate_mjcf).
class MjcfWriter {
 public:
  explicit MjcfWriter(const XmlInput& in)
      : in_(in),
        hand_(*in.hand),
        p_(*in.protocol),
        weld_(p_.base_hold == BaseHold::kWeld),
        weld_palm_(weld_ && in.palm_link >= 0),
        // Predefined pairs carry their own contact parameters (MuJoCo 2.2.2's compiler gives unset ones its
        // defaults, not the geoms' mix): equal for hand and object, they are what mixing the geoms' gives.
        predefined_pairs_(in.options->predefined_contact_pairs && !p_.hand_self_collision &&
                          p_.hand_solref == p_.object_solref && p_.hand_solimp == p_.object_solimp) {}

  std::string text() {
    xml_ << "<mujoco model=\"dexsynth_" << xml_escape(hand_.name()) << "\">\n";
    write_options();
    write_assets();
    xml_ << "<worldbody>\n";
    if (in_.options->for_rendering)
      xml_ << "<light directional=\"true\" pos=\"0 0 1\" dir=\"-0.3 -0.3 -1\" diffuse=\"0.6 0.6 0.6\" "
              "castshadow=\"false\"/>\n";
    if (weld_) xml_ << "<body name=\"" << kHandTarget << "\" mocap=\"true\"/>\n";
    if (weld_palm_) xml_ << "<body name=\"" << kPalmTarget << "\" mocap=\"true\"/>\n";
    write_body(hand_.base_link());
    write_object();
    xml_ << "</worldbody>\n";
    write_contacts();
    write_welds();
    write_actuators();
    xml_ << "</mujoco>\n";
    return xml_.str();
  }

 private:
  // Compiler, options, sizes, the contact attributes of hand and object geoms, and the rendering settings.
  void write_options() {
    // Radians (MJCF defaults to degrees); inertia from geometry only for links the URDF gives none;
    // balanceinertia for URDF inertias that break the triangle inequality (Allegro).
    xml_ << "<compiler angle=\"radian\" inertiafromgeom=\"auto\" balanceinertia=\"true\" boundmass=\"1e-5\" "
            "boundinertia=\"1e-11\"/>\n";
    xml_ << "<option timestep=\"" << num(p_.timestep) << "\" gravity=\"" << list(p_.gravity)
         << "\" integrator=\"" << p_.integrator << "\" cone=\"" << p_.cone << "\" impratio=\""
         << num(p_.impratio) << "\" noslip_iterations=\"" << p_.noslip_iterations << "\" iterations=\""
         << p_.solver_iterations << "\" tolerance=\"" << num(p_.tolerance) << "\""
         << (predefined_pairs_ ? " collision=\"predefined\"" : "") << "/>\n";
    // Buffers: njmax sets the (dense) solver stack; overflowing either is recorded as a failed grasp.
    xml_ << "<size nconmax=\"200\" njmax=\"600\"/>\n";
    const std::string friction =
        num(p_.friction) + " " + num(p_.torsional_friction) + " " + num(p_.rolling_friction);
    const std::string contact_bits =
        p_.hand_self_collision ? " contype=\"1\" conaffinity=\"1\"" : " contype=\"1\" conaffinity=\"2\"";
    hand_geom_ = contact_bits + " condim=\"" + std::to_string(p_.condim) + "\" friction=\"" + friction +
                 "\" solref=\"" + list(p_.hand_solref) + "\" solimp=\"" + list(p_.hand_solimp) + "\"";
    object_geom_ = std::string(p_.hand_self_collision ? " contype=\"1\" conaffinity=\"1\""
                                                      : " contype=\"2\" conaffinity=\"1\"") +
                   " condim=\"" + std::to_string(p_.condim) + "\" friction=\"" + friction + "\" solref=\"" +
                   list(p_.object_solref) + "\" solimp=\"" + list(p_.object_solimp) + "\"";
    if (in_.options->for_rendering) {
      hand_geom_ += " rgba=\"0.72 0.74 0.8 1\"";
      object_geom_ += " rgba=\"0.95 0.55 0.2 1\"";
      xml_ << "<visual><global offwidth=\"" << in_.options->offscreen_width << "\" offheight=\""
           << in_.options->offscreen_height << "\"/><quality shadowsize=\"2048\" offsamples=\"4\"/>"
           << "<headlight ambient=\"0.35 0.35 0.35\" diffuse=\"0.5 0.5 0.5\"/></visual>\n";
    }
  }

  // Meshes: vertices only, so that MuJoCo builds (and collides with) their convex hull.
  void write_assets() {
    xml_ << "<asset>\n";
    if (in_.options->for_rendering)
      xml_ << "<texture name=\"sky\" type=\"skybox\" builtin=\"gradient\" rgb1=\"1 1 1\" rgb2=\"0.75 0.82 "
              "0.9\" "
              "width=\"64\" height=\"64\"/>\n";
    for (int l = 0; l < hand_.num_links(); ++l)
      for (size_t g = 0; g < hand_.link(l).collisions.size(); ++g) {
        const Shape& shape = hand_.link(l).collisions[g].shape;
        if (shape.type != ShapeType::kMesh) continue;
        require_input(shape.mesh && shape.mesh->num_vertices() >= 4,
                      "hand '" + hand_.name() + "', link '" + hand_.link(l).name + "': collision mesh '" +
                          shape.mesh_path + "' has fewer than 4 vertices");
        const std::string name = "hand_mesh_" + std::to_string(l) + "_" + std::to_string(g);
        mesh_names_[{l, static_cast<int>(g)}] = name;
        xml_ << "<mesh name=\"" << name << "\" vertex=\"" << vertex_list(shape.mesh->vertices) << "\"/>\n";
      }
    for (size_t i = 0; i < in_.object->convex_pieces.size(); ++i) {
      const TriangleMesh& piece = in_.object->convex_pieces[i];
      require_input(piece.num_vertices() >= 4, "object '" + in_.object->name + "': convex piece " +
                                                   std::to_string(i) + " has fewer than 4 vertices");
      xml_ << "<mesh name=\"object_piece_" << i << "\" vertex=\"" << vertex_list(piece.vertices) << "\"/>\n";
    }
    xml_ << "</asset>\n";
  }

  std::string joint_attributes(bool is_virtual) const {
    const double damping = is_virtual ? p_.base_damping : p_.finger_damping;
    return " damping=\"" + num(damping) + "\" armature=\"" + num(p_.armature) + "\"";
  }

  // Link l's body and its subtree, depth first from the URDF root; geoms named in that order (MuJoCo's
  // geom order).
  void write_body(int l) {
    const Link& link = hand_.link(l);
    if (link.is_virtual && l != hand_.base_link()) return;  // virtual tips: no geometry, nothing to simulate
    const bool base = l == hand_.base_link();
    xml_ << "<body name=\"" << xml_escape(body_name(link.name)) << "\"";
    if (!base)
      xml_ << " pos=\"" << vec(link.joint.X_PJ.translation()) << "\" quat=\""
           << quat(link.joint.X_PJ.linear()) << "\"";
    xml_ << ">\n";
    if (auto it = in_.inertials.find(link.name); it != in_.inertials.end()) {
      const LinkInertial& inertial = it->second;
      const Eigen::Matrix3d& I = inertial.I_L;
      xml_ << "<inertial pos=\"" << vec(inertial.p_LCm) << "\" mass=\"" << num(inertial.mass)
           << "\" fullinertia=\"" << num(I(0, 0)) << " " << num(I(1, 1)) << " " << num(I(2, 2)) << " "
           << num(I(0, 1)) << " " << num(I(0, 2)) << " " << num(I(1, 2)) << "\"/>\n";
    }
    if (base) {
      const char* axes[3] = {"1 0 0", "0 1 0", "0 0 1"};
      for (int i = 0; i < HandModel::kNumVirtual; ++i) {
        const Joint& joint = hand_.link(hand_.full_joint_link(i)).joint;
        xml_ << "<joint name=\"" << xml_escape(joint.name) << "\" type=\"" << (i < 3 ? "slide" : "hinge")
             << "\" axis=\"" << axes[i % 3] << "\" limited=\"false\"" << joint_attributes(true) << "/>\n";
      }
    } else if (link.joint.is_movable()) {
      const Joint& joint = link.joint;
      const bool limited = std::isfinite(joint.lower) && std::isfinite(joint.upper);
      xml_ << "<joint name=\"" << xml_escape(joint.name) << "\" type=\""
           << (joint.type == JointType::kPrismatic ? "slide" : "hinge") << "\" axis=\"" << vec(joint.axis_J)
           << "\"";
      if (limited)
        xml_ << " limited=\"true\" range=\"" << num(joint.lower) << " " << num(joint.upper) << "\"";
      else
        xml_ << " limited=\"false\"";
      xml_ << joint_attributes(false) << "/>\n";
    }
    for (size_t g = 0; g < link.collisions.size(); ++g) {
      const auto it = mesh_names_.find({l, static_cast<int>(g)});
      write_geom(xml_, link.collisions[g], it == mesh_names_.end() ? "" : it->second,
                 " name=\"hand_geom_" + std::to_string(hand_geoms_++) + "\"" + hand_geom_);
    }
    for (int child : link.children) write_body(child);
    xml_ << "</body>\n";
  }

  // The object: a free body at O = world.
  void write_object() {
    const SimMassProperties& m = in_.mass;
    const Eigen::Matrix3d& I = m.I_Cm;
    xml_ << "<body name=\"" << kObjectBody << "\">\n<freejoint name=\"" << kObjectBody << "_free\"/>\n";
    xml_ << "<inertial pos=\"" << vec(m.p_OCm) << "\" mass=\"" << num(m.mass) << "\" fullinertia=\""
         << num(I(0, 0)) << " " << num(I(1, 1)) << " " << num(I(2, 2)) << " " << num(I(0, 1)) << " "
         << num(I(0, 2)) << " " << num(I(1, 2)) << "\"/>\n";
    for (size_t i = 0; i < in_.object->convex_pieces.size(); ++i)
      xml_ << "<geom name=\"object_geom_" << i << "\" type=\"mesh\" mesh=\"object_piece_" << i << "\""
           << object_geom_ << "/>\n";
    xml_ << "</body>\n";
  }

  void write_contacts() {
    if (in_.excluded.empty() && !predefined_pairs_) return;
    xml_ << "<contact>\n";
    for (const auto& [a, b] : in_.excluded)
      xml_ << "<exclude body1=\"" << xml_escape(a) << "\" body2=\"" << xml_escape(b) << "\"/>\n";
    // In the order MuJoCo's broadphase would test them: body pairs by id (hand bodies come first), then
    // geoms by id; the parameters as MuJoCo mixes the geoms' (friction: sliding twice, torsional,
    // rolling twice).
    if (predefined_pairs_) {
      const std::string parameters = " condim=\"" + std::to_string(p_.condim) + "\" friction=\"" +
                                     num(p_.friction) + " " + num(p_.friction) + " " +
                                     num(p_.torsional_friction) + " " + num(p_.rolling_friction) + " " +
                                     num(p_.rolling_friction) + "\" solref=\"" + list(p_.hand_solref) +
                                     "\" solimp=\"" + list(p_.hand_solimp) + "\" margin=\"0\" gap=\"0\"";
      for (int g = 0; g < hand_geoms_; ++g)
        for (size_t i = 0; i < in_.object->convex_pieces.size(); ++i)
          xml_ << "<pair geom1=\"hand_geom_" << g << "\" geom2=\"object_geom_" << i << "\"" << parameters
               << "/>\n";
    }
    xml_ << "</contact>\n";
  }

  // The weld's body2 is the root's MuJoCo body name (ShadowHand's root link is called "world", which
  // MJCF would read as the world body and weld nothing).
  void write_welds() {
    if (!weld_) return;
    xml_ << "<equality>\n<weld body1=\"" << kHandTarget << "\" body2=\""
         << xml_escape(body_name(hand_.link(hand_.base_link()).name)) << "\" relpose=\"0 0 0 1 0 0 0\"/>\n";
    if (weld_palm_)
      xml_ << "<weld body1=\"" << kPalmTarget << "\" body2=\""
           << xml_escape(body_name(hand_.link(in_.palm_link).name)) << "\" relpose=\"0 0 0 1 0 0 0\"/>\n";
    xml_ << "</equality>\n";
  }

  // Position actuators: every URDF joint; the virtual joints too unless the root is welded.
  void write_actuators() {
    xml_ << "<actuator>\n";
    for (int i = 0; i < hand_.num_full(); ++i) {
      const Joint& joint = hand_.link(hand_.full_joint_link(i)).joint;
      if (joint.is_virtual && weld_) continue;
      const double kp = joint.is_virtual ? p_.base_stiffness : p_.finger_stiffness;
      xml_ << "<position name=\"act:" << xml_escape(joint.name) << "\" joint=\"" << xml_escape(joint.name)
           << "\" kp=\"" << num(kp) << "\" ctrllimited=\"false\" forcelimited=\"false\"/>\n";
    }
    xml_ << "</actuator>\n";
  }

  const XmlInput& in_;
  const HandModel& hand_;
  const Protocol& p_;
  const bool weld_, weld_palm_, predefined_pairs_;
  std::ostringstream xml_;
  std::string hand_geom_, object_geom_;                    // contact attributes (write_options)
  std::map<std::pair<int, int>, std::string> mesh_names_;  // (link, collision) -> mesh (write_assets)
  int hand_geoms_ = 0;                                     // hand geoms written (write_body)
};

std::string generate_mjcf(const XmlInput& in) { return MjcfWriter(in).text(); }

std::mutex& mujoco_compile_mutex() {
  static std::mutex mutex;
  return mutex;
}

mjModel* compile(const std::string& text) {
  std::lock_guard<std::mutex> lock(mujoco_compile_mutex());
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "dexsynth_scene.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(text.size())) != 0)
    throw std::runtime_error("MuJoCo VFS: cannot make the scene file");
  std::memcpy(vfs->filedata[vfs->nfile - 1], text.data(), text.size());
  char error[1024] = "";
  mjModel* model = nullptr;
  try {
    model = mj_loadXML(name, vfs.get(), error, sizeof error);
  } catch (...) {
    mj_deleteVFS(vfs.get());
    throw;
  }
  mj_deleteVFS(vfs.get());
  require_input(model != nullptr, std::string("MuJoCo refused the generated scene: ") + error);
  return model;
}

// MuJoCo 2.2.2's compiler sorts predefined pairs by body pair with an unstable sort, which scrambles the
// geoms within a body pair; its broadphase path takes them in geom order. Puts them back in that order.
// Only for 2.2.2, whose compiler and collision driver this was read off: another MuJoCo keeps its
// compiler's order (said once on stderr).
void sort_pairs_by_geom(mjModel* m) {
  if (mjVERSION_HEADER != 222 || mj_version() != 222) {
    static std::once_flag once;
    std::call_once(once, [] {
      std::fprintf(stderr,
                   "dexsynth: MuJoCo %d (headers %d) is not 2.2.2: predefined contact pairs keep its "
                   "compiler's order (contacts may come in another order than its broadphase's)\n",
                   mj_version(), mjVERSION_HEADER);
    });
    return;
  }
  std::vector<int> order(m->npair);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return std::pair(m->pair_geom1[a], m->pair_geom2[a]) < std::pair(m->pair_geom1[b], m->pair_geom2[b]);
  });
  auto permute = [&](auto* values, int width) {
    using Value = std::remove_reference_t<decltype(*values)>;
    const std::vector<Value> copy(values, values + static_cast<size_t>(width) * m->npair);
    for (int i = 0; i < m->npair; ++i)
      std::copy_n(copy.data() + static_cast<size_t>(width) * order[i], width,
                  values + static_cast<size_t>(width) * i);
  };
  permute(m->pair_dim, 1);
  permute(m->pair_geom1, 1);
  permute(m->pair_geom2, 1);
  permute(m->pair_signature, 1);
  permute(m->pair_solref, mjNREF);
  permute(m->pair_solimp, mjNIMP);
  permute(m->pair_margin, 1);
  permute(m->pair_gap, 1);
  permute(m->pair_friction, 5);
}

// What the convex collision remembers of the model is forgotten first: a new model can be allocated where
// this one was.
void delete_model(mjModel* model) {
  forget_collision_memory();
  mj_deleteModel(model);
}

}  // namespace

void install_mujoco_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = throw_mujoco_error;
    mju_user_warning = ignore_mujoco_warning;
    use_default_mujoco_fast_paths();  // the self-check, then on unless DEXSYNTH_NO_FASTPATHS
  });
}

void SimScene::ModelDeleter::operator()(mjModel* model) const { delete_model(model); }

SimScene SimScene::build(const HandModel& hand, const SimObject& object, const Protocol& protocol,
                         const SceneOptions& options) {
  install_mujoco_handlers();
  protocol.validate();
  XmlInput in{&hand, &object, &protocol, &options, {}, {}, {}, -1};
  if (protocol.base_hold == BaseHold::kWeld && protocol.rigid_wrist) in.palm_link = wrist_carried_palm(hand);
  in.mass = compute_mass_properties(
      object.convex_pieces, protocol.density,
      protocol.object_mass > 0.0 ? std::optional<double>(protocol.object_mass) : object.mass_override);
  in.inertials = simulated_inertials(hand);

  SimScene scene;
  scene.hand_ = &hand;
  scene.protocol_ = protocol;
  scene.object_mass_ = in.mass;
  scene.object_name_ = object.name;
  scene.mjcf_ = generate_mjcf(in);
  scene.model_.reset(compile(scene.mjcf_));
  sort_pairs_by_geom(scene.model_.get());

  auto body_role = [&](const mjModel* m) {
    const int object_body = mj_name2id(m, mjOBJ_BODY, kObjectBody);
    std::vector<int> role(m->ngeom, 0);
    for (int g = 0; g < m->ngeom; ++g)
      role[g] = m->geom_bodyid[g] == object_body ? 2 : (m->geom_bodyid[g] > 0 ? 1 : 0);
    return role;
  };

  if (protocol.hand_self_collision) {
    // Hand link pairs that touch at rest (zero and canonical configurations) would push each other apart
    // for ever: switch their contacts off, then compile again.
    const mjModel* m = scene.model_.get();
    const std::vector<int> role = body_role(m);
    mjData* d = mj_makeData(m);
    std::set<std::pair<int, int>> pairs;
    const Eigen::VectorXd canonical = hand.canonical_full_configuration();
    for (int c = 0; c < 2; ++c) {
      mj_resetData(m, d);
      for (int i = 0; i < hand.num_full(); ++i) {
        const int joint = mj_name2id(m, mjOBJ_JOINT, hand.link(hand.full_joint_link(i)).joint.name.c_str());
        d->qpos[m->jnt_qposadr[joint]] = c == 0 ? 0.0 : canonical[i];
      }
      d->qpos[m->jnt_qposadr[mj_name2id(m, mjOBJ_JOINT, (std::string(kObjectBody) + "_free").c_str())] + 2] =
          100.0;
      mj_kinematics(m, d);
      mj_collision(m, d);
      for (int k = 0; k < d->ncon; ++k) {
        const mjContact& contact = d->contact[k];
        if (role[contact.geom1] != 1 || role[contact.geom2] != 1) continue;
        const int a = m->geom_bodyid[contact.geom1], b = m->geom_bodyid[contact.geom2];
        pairs.insert({std::min(a, b), std::max(a, b)});
      }
    }
    for (const auto& [a, b] : pairs)
      in.excluded.push_back({mj_id2name(m, mjOBJ_BODY, a), mj_id2name(m, mjOBJ_BODY, b)});
    mj_deleteData(d);
    if (!in.excluded.empty()) {
      scene.model_.reset();
      scene.mjcf_ = generate_mjcf(in);
      scene.model_.reset(compile(scene.mjcf_));
    }
    scene.excluded_pairs_ = in.excluded;
  }

  const mjModel* m = scene.model_.get();
  scene.geom_role_ = body_role(m);
  scene.object_body_ = mj_name2id(m, mjOBJ_BODY, kObjectBody);
  const int free_joint = mj_name2id(m, mjOBJ_JOINT, (std::string(kObjectBody) + "_free").c_str());
  scene.object_qpos_ = m->jnt_qposadr[free_joint];
  scene.object_dof_ = m->jnt_dofadr[free_joint];
  if (protocol.base_hold == BaseHold::kWeld)
    scene.mocap_ = m->body_mocapid[mj_name2id(m, mjOBJ_BODY, kHandTarget)];
  if (in.palm_link >= 0 && protocol.base_hold == BaseHold::kWeld) {
    scene.palm_mocap_ = m->body_mocapid[mj_name2id(m, mjOBJ_BODY, kPalmTarget)];
    scene.palm_link_ = in.palm_link;
  }
  scene.body_of_link_.assign(hand.num_links(), -1);
  scene.link_of_body_.assign(m->nbody, -1);
  for (int l = 0; l < hand.num_links(); ++l) {
    const int body = mj_name2id(m, mjOBJ_BODY, body_name(hand.link(l).name).c_str());
    scene.body_of_link_[l] = body;
    if (body >= 0) scene.link_of_body_[body] = l;
  }
  for (int i = 0; i < hand.num_full(); ++i) {
    const std::string& name = hand.link(hand.full_joint_link(i)).joint.name;
    const int joint = mj_name2id(m, mjOBJ_JOINT, name.c_str());
    if (joint < 0) throw std::logic_error("scene: joint '" + name + "' missing from the compiled model");
    scene.qpos_of_full_.push_back(m->jnt_qposadr[joint]);
    scene.dof_of_full_.push_back(m->jnt_dofadr[joint]);
    scene.actuator_of_full_.push_back(mj_name2id(m, mjOBJ_ACTUATOR, ("act:" + name).c_str()));
  }
  return scene;
}

void SimScene::set_hold_targets(mjData_* d, const Eigen::VectorXd& q_full) const {
  if (mocap_ < 0) return;
  require_input(q_full.size() == hand_->num_full(), "set_hold_targets: q has the wrong size");
  auto put = [&](int mocap, const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
    const Eigen::Quaterniond q(R);
    for (int k = 0; k < 3; ++k) d->mocap_pos[3 * mocap + k] = p[k];
    d->mocap_quat[4 * mocap + 0] = q.w();
    d->mocap_quat[4 * mocap + 1] = q.x();
    d->mocap_quat[4 * mocap + 2] = q.y();
    d->mocap_quat[4 * mocap + 3] = q.z();
  };
  put(mocap_, q_full.head<3>(), rotation_xyz(q_full.segment<3>(3)));
  if (palm_mocap_ >= 0) {
    HandData data(*hand_);
    forward_kinematics(*hand_, data, q_full);
    put(palm_mocap_, data.X_WL[palm_link_].translation(), data.X_WL[palm_link_].linear());
  }
}

}  // namespace dexsynth
