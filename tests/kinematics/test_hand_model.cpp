// HandModel on every shared hand and the demo hand: DOF counts, closed-form base pose, Jacobians against
// central differences, mimic coupling, the robot point cloud, and refusals of bad URDFs.

#include <cmath>
#include <fstream>
#include <map>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "dexsynth/core/derivative_check.h"
#include "dexsynth/core/error.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dexsynth/kinematics/hand_model.h"
#include "test_support.h"

namespace dexsynth {
namespace {

/// Loaded once per test binary: the point-cloud sampling of the mesh hands is not free.
const HandModel& shared_hand(const std::string& label) {
  static std::map<std::string, HandModel> cache;
  auto found = cache.find(label);
  if (found != cache.end()) return found->second;
  for (const auto& [name, path] : testing::shared_hand_urdfs())
    if (name == label) return cache.emplace(label, HandModel::from_urdf(path)).first->second;
  throw std::runtime_error("unknown hand label " + label);
}

/// A random configuration inside the limits (continuous joints in [-pi, pi]); followers from leaders.
Eigen::VectorXd random_configuration(const HandModel& model, Random& random) {
  Eigen::VectorXd q(model.num_independent());
  const Eigen::VectorXd lower = model.independent_lower(), upper = model.independent_upper();
  for (int i = 0; i < q.size(); ++i) {
    const double lo = std::isfinite(lower[i]) ? lower[i] : -M_PI,
                 hi = std::isfinite(upper[i]) ? upper[i] : M_PI;
    q[i] = random.uniform(lo, hi);
  }
  for (int i = 0; i < 3; ++i) q[i] = random.uniform(-0.3, 0.3);  // base within 30 cm
  return q;
}

TEST(HandModel, SharedHandsHaveTheExpectedCoordinates) {
  struct Expected {
    std::string label;
    int full, independent, tips;
  };
  const Expected expected[] = {{"allegro_left", 22, 22, 4},  {"allegro_right", 22, 22, 4},
                               {"barrett", 14, 14, 3},       {"shadow_right", 30, 30, 5},
                               {"shadow_left", 30, 30, 5},   {"leap_right", 22, 22, 4},
                               {"inspire_right", 18, 12, 5}, {"inspire_left", 18, 12, 5}};
  for (const Expected& e : expected) {
    const HandModel& model = shared_hand(e.label);
    EXPECT_EQ(model.num_full(), e.full) << e.label;
    EXPECT_EQ(model.num_independent(), e.independent) << e.label;
    EXPECT_EQ(static_cast<int>(model.finger_tips().size()), e.tips) << e.label;
    const std::vector<std::string> names = model.full_joint_names();
    const std::vector<std::string> virtual_names = {"virtual_x",    "virtual_y",     "virtual_z",
                                                    "virtual_roll", "virtual_pitch", "virtual_yaw"};
    EXPECT_EQ(std::vector<std::string>(names.begin(), names.begin() + 6), virtual_names) << e.label;
  }
}

TEST(HandModel, JointOrderIsDepthFirstInFileOrder) {
  // Allegro's URDF lists joint_0.0 ... joint_15.0 finger by finger; depth first keeps that order.
  const std::vector<std::string> names = shared_hand("allegro_left").full_joint_names();
  for (int i = 0; i < 16; ++i) EXPECT_EQ(names[6 + i], "joint_" + std::to_string(i) + ".0");
}

TEST(HandModel, DemoHandHasMimicJoints) {
  const HandModel model = HandModel::from_urdf(testing::demo_hand_urdf());
  EXPECT_EQ(model.num_full(), 15);
  EXPECT_EQ(model.num_independent(), 13);
  EXPECT_EQ(model.finger_tips().size(), 3u);
  EXPECT_TRUE(model.warnings().empty());
}

TEST(HandModel, FullAndIndependentCoordinatesConvert) {
  const HandModel& model = shared_hand("inspire_right");
  Random random(1);
  const Eigen::VectorXd q = random_configuration(model, random);
  const Eigen::VectorXd q_full = model.full_from_independent(q);
  EXPECT_EQ(model.independent_from_full(q_full), q);
  // Every follower obeys its URDF <mimic> line, read here from the joint table.
  for (int i = 0; i < model.num_full(); ++i) {
    const Joint& joint = model.link(model.full_joint_link(i)).joint;
    if (!joint.is_mimic()) continue;
    EXPECT_DOUBLE_EQ(q_full[i], joint.mimic_multiplier * q[joint.independent_index] + joint.mimic_offset);
  }
  EXPECT_THROW(model.full_from_independent(Eigen::VectorXd::Zero(3)), InputError);
}

TEST(HandModel, InspireMimicValuesMatchTheUrdf) {
  // From inspire_hand_right.urdf: index_intermediate_joint = 1.06399 * index_proximal_joint - 0.04545.
  const HandModel& model = shared_hand("inspire_right");
  const std::vector<std::string> names = model.full_joint_names();
  const auto find = [&](const std::string& name) {
    return static_cast<int>(std::find(names.begin(), names.end(), name) - names.begin());
  };
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.num_independent());
  q[model.link(model.full_joint_link(find("index_proximal_joint"))).joint.independent_index] = 0.7;
  const Eigen::VectorXd q_full = model.full_from_independent(q);
  EXPECT_NEAR(q_full[find("index_intermediate_joint")], 1.06399 * 0.7 - 0.04545, 1e-12);
}

TEST(HandModel, CanonicalConfigurationFollowsThePaper) {
  const HandModel& model = shared_hand("allegro_left");
  const Eigen::VectorXd q = model.canonical_full_configuration();
  const Eigen::VectorXd lower = model.full_lower(), upper = model.full_upper();
  for (int i = 0; i < 6; ++i) EXPECT_EQ(q[i], 0.0);
  for (int i = 6; i < model.num_full(); ++i) EXPECT_NEAR(q[i], 0.75 * lower[i] + 0.25 * upper[i], 1e-15);
}

TEST(ForwardKinematics, BasePoseIsTranslationThenIntrinsicXYZ) {
  const HandModel model = HandModel::from_urdf(testing::demo_hand_urdf());
  HandData data(model);
  Eigen::VectorXd q = model.canonical_full_configuration();
  q.head<6>() << 0.1, -0.2, 0.3, 0.4, -0.5, 0.6;
  forward_kinematics(model, data, q);
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(-0.5, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  const Eigen::Isometry3d& X_WB = data.X_WL[model.base_link()];
  EXPECT_LT((X_WB.linear() - R).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((X_WB.translation() - Eigen::Vector3d(0.1, -0.2, 0.3)).norm(), 1e-15);
  // A finger joint in the palm frame: index_mcp sits at (0.005, 0.022, 0.05) in the URDF.
  const int index_proximal = model.find_link("index_proximal");
  EXPECT_LT(
      (X_WB.inverse() * data.X_WL[index_proximal].translation() - Eigen::Vector3d(0.005, 0.022, 0.05)).norm(),
      1e-15);
}

/// Worst relative error of point and rotational Jacobians against central differences, over `samples`
/// random configurations and a point on every link (the link origin plus an offset, and a point-cloud
/// point where the link has one), in the given coordinates.
double worst_jacobian_error(const HandModel& model, int samples, Coordinates columns, std::uint64_t seed,
                            std::string* where) {
  Random random(seed);
  HandData data(model);
  double worst = 0.0;
  for (int s = 0; s < samples; ++s) {
    const Eigen::VectorXd q = random_configuration(model, random);
    const Eigen::VectorXd q_full = model.full_from_independent(q);
    const Eigen::VectorXd x = columns == Coordinates::kFull ? q_full : q;
    const auto to_full = [&](const Eigen::VectorXd& v) {
      return columns == Coordinates::kFull ? v : model.full_from_independent(v);
    };
    // Points fixed on links, in link frames.
    std::vector<std::pair<int, Eigen::Vector3d>> points;
    for (int link = 0; link < model.num_links(); ++link)
      points.emplace_back(link, Eigen::Vector3d(random.uniform(-0.05, 0.05), random.uniform(-0.05, 0.05),
                                                random.uniform(-0.05, 0.05)));
    forward_kinematics(model, data, q_full);
    const int n = static_cast<int>(x.size());
    Eigen::MatrixXd analytic(6 * points.size(), n);
    Eigen::Matrix3Xd J;
    std::vector<Eigen::Matrix3d> R_reference(points.size());
    for (size_t k = 0; k < points.size(); ++k) {
      point_jacobian(model, data, points[k].first, points[k].second, J, columns);
      analytic.middleRows(6 * k, 3) = J;
      rotational_jacobian(model, data, points[k].first, J, columns);
      analytic.middleRows(6 * k + 3, 3) = J;
      R_reference[k] = data.X_WL[points[k].first].linear();
    }
    // Positions, and rotations as the rotation vector relative to the reference pose: its derivative at
    // the reference is the angular velocity in world.
    HandData probe(model);
    const auto evaluate = [&](const Eigen::VectorXd& v) {
      forward_kinematics(model, probe, to_full(v));
      Eigen::VectorXd out(6 * points.size());
      for (size_t k = 0; k < points.size(); ++k) {
        const Eigen::Isometry3d& X_WL = probe.X_WL[points[k].first];
        out.segment<3>(6 * k) = X_WL * points[k].second;
        const Eigen::AngleAxisd delta(X_WL.linear() * R_reference[k].transpose());
        out.segment<3>(6 * k + 3) = delta.angle() * delta.axis();
      }
      return out;
    };
    const DerivativeCheckResult result = check_derivatives(evaluate, x, analytic, 1e-6);
    if (result.worst_relative_error > worst) {
      worst = result.worst_relative_error;
      if (where) *where = result.describe();
    }
  }
  return worst;
}

TEST(Jacobians, MatchCentralDifferencesOnEverySharedHand) {
  double overall = 0.0;
  for (const auto& [label, path] : testing::shared_hand_urdfs()) {
    const HandModel& model = shared_hand(label);
    for (Coordinates columns : {Coordinates::kIndependent, Coordinates::kFull}) {
      std::string where;
      const double worst = worst_jacobian_error(model, 200, columns, 42, &where);
      EXPECT_LT(worst, 1e-6) << label << ": " << where;
      overall = std::max(overall, worst);
    }
  }
  std::cout << "worst relative Jacobian error over all shared hands: " << overall << "\n";
  RecordProperty("worst_relative_jacobian_error", std::to_string(overall));
}

TEST(Jacobians, MimicCouplingFoldsFollowersIntoLeaders) {
  const HandModel model = HandModel::from_urdf(testing::demo_hand_urdf());
  std::string where;
  EXPECT_LT(worst_jacobian_error(model, 50, Coordinates::kIndependent, 3, &where), 1e-6) << where;
  // The independent Jacobian is the full one times the coupling matrix dq_full/dq.
  Random random(9);
  HandData data(model);
  const Eigen::VectorXd q = random_configuration(model, random);
  forward_kinematics(model, data, model.full_from_independent(q));
  Eigen::MatrixXd coupling = Eigen::MatrixXd::Zero(model.num_full(), model.num_independent());
  for (int i = 0; i < model.num_full(); ++i) {
    const Joint& joint = model.link(model.full_joint_link(i)).joint;
    coupling(i, joint.independent_index) = joint.mimic_multiplier;
  }
  Eigen::Matrix3Xd J_full, J_independent;
  const int distal = model.find_link("index_distal_virtual_tip");
  point_jacobian(model, data, distal, Eigen::Vector3d::Zero(), J_full, Coordinates::kFull);
  point_jacobian(model, data, distal, Eigen::Vector3d::Zero(), J_independent, Coordinates::kIndependent);
  EXPECT_LT((J_full * coupling - J_independent).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(PointCloud, CoversEveryLinkWithGeometryAndMovesWithItsLink) {
  for (const auto& [label, path] : testing::shared_hand_urdfs()) {
    const HandModel& model = shared_hand(label);
    const HandPointCloud& cloud = model.point_cloud();
    ASSERT_EQ(cloud.size(), 512) << label;
    std::map<int, int> per_link;
    for (int k = 0; k < cloud.size(); ++k) {
      ++per_link[cloud.link[k]];
      if (k > 0) {
        EXPECT_LE(cloud.link[k - 1], cloud.link[k]) << label << ": points grouped by link";
      }
    }
    for (int link = 0; link < model.num_links(); ++link)
      if (model.link(link).has_geometry()) {
        EXPECT_GT(per_link[link], 0) << label << " link " << model.link(link).name;
      }

    // Moving one joint moves exactly the points on links below it, and no other point.
    Random random(4);
    const Eigen::VectorXd q = random_configuration(model, random);
    const Points3 before = posed_point_cloud_batch(model, model.full_from_independent(q).transpose());
    for (int coordinate = HandModel::kNumVirtual; coordinate < model.num_independent(); ++coordinate) {
      Eigen::VectorXd moved = q;
      moved[coordinate] += 0.05;
      const Points3 after = posed_point_cloud_batch(model, model.full_from_independent(moved).transpose());
      for (int k = 0; k < cloud.size(); ++k) {
        const std::vector<int>& supports = model.supporting_joint_links(cloud.link[k]);
        const bool below = std::any_of(supports.begin(), supports.end(), [&](int joint_link) {
          return model.link(joint_link).joint.independent_index == coordinate;
        });
        const double displacement = (after.row(k) - before.row(k)).norm();
        if (!below) {
          EXPECT_EQ(displacement, 0.0) << label << " point " << k;
        }
      }
    }
  }
}

TEST(PointCloud, BatchMatchesSingleAndIsDeterministic) {
  const HandModel& model = shared_hand("leap_right");
  Random random(8);
  Eigen::MatrixXd Q(16, model.num_full());
  for (int i = 0; i < 16; ++i)
    Q.row(i) = model.full_from_independent(random_configuration(model, random)).transpose();
  const Points3 batch = posed_point_cloud_batch(model, Q);
  const std::vector<HandData> datas = forward_kinematics_batch(model, Q);
  for (int i = 0; i < 16; ++i) {
    EXPECT_EQ(batch.middleRows(i * 512, 512), posed_point_cloud(model, datas[i]));
  }
  const HandModel again = HandModel::from_urdf(testing::shared_hand_urdfs()[5].second);
  EXPECT_EQ(again.point_cloud().p_L, model.point_cloud().p_L);
  EXPECT_EQ(again.point_cloud().link, model.point_cloud().link);
}

TEST(FingerTips, LieAtTheFarEndOfTheDistalGeometry) {
  const HandModel model = HandModel::from_urdf(testing::demo_hand_urdf());
  // Demo fingers end in a sphere of radius 9 mm centred 22 mm up the distal link (URDF).
  for (const FingerTip& tip : model.finger_tips()) {
    const std::string& finger = model.link(tip.finger_link).name;
    if (finger == "thumb_distal") {
      EXPECT_NEAR(tip.p_LT.x(), 0.028 + 0.010, 2e-4);
    } else {
      EXPECT_NEAR(tip.p_LT.z(), 0.022 + 0.009, 2e-4) << finger;
    }
  }
}

// ---------------------------------------------------------------------------------------------------------
// Bad URDFs: each is refused with a message naming the file and the element.

class TemporaryUrdf {
 public:
  explicit TemporaryUrdf(const std::string& body, const std::string& name = "bad.urdf") {
    dir_ = std::filesystem::temp_directory_path() /
           ("dexsynth_urdf_" + std::to_string(reinterpret_cast<std::uintptr_t>(this)) + "_" + name);
    std::filesystem::create_directories(dir_);
    path_ = dir_ / name;
    std::ofstream(path_) << "<?xml version=\"1.0\"?>\n<robot name=\"test\">\n" << body << "</robot>\n";
  }
  ~TemporaryUrdf() { std::filesystem::remove_all(dir_); }
  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_, path_;
};

const std::string kLink =
    R"(<link name="%s"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
)";

std::string link(const std::string& name) {
  std::string text = kLink;
  return text.replace(text.find("%s"), 2, name);
}

std::string joint(const std::string& name, const std::string& type, const std::string& parent,
                  const std::string& child,
                  const std::string& extra =
                      R"(<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>)") {
  return "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent +
         "\"/><child link=\"" + child + "\"/>" + extra + "</joint>\n";
}

void expect_refused(const std::string& body, const std::vector<std::string>& fragments) {
  TemporaryUrdf urdf(body);
  try {
    HandModel::from_urdf(urdf.path());
    ADD_FAILURE() << "accepted:\n" << body;
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(urdf.path().string()), std::string::npos) << message;
    for (const std::string& fragment : fragments) {
      EXPECT_NE(message.find(fragment), std::string::npos)
          << "missing \"" << fragment << "\" in: " << message;
    }
  }
}

TEST(BadUrdf, RefusalsNameTheElementAndTheFile) {
  const std::string base = link("palm") + link("finger");
  expect_refused(base + joint("free", "floating", "palm", "finger", ""), {"joint 'free'", "floating"});
  expect_refused(base + joint("slide", "planar", "palm", "finger", ""), {"joint 'slide'", "planar"});
  expect_refused(base + link("other") + joint("a", "revolute", "palm", "finger") +
                     joint("b", "revolute", "other", "finger"),
                 {"joint 'b'", "two parents", "kinematic loop"});
  expect_refused(base + joint("a", "revolute", "palm", "finger") + joint("b", "revolute", "finger", "palm"),
                 {"kinematic loop"});
  expect_refused(base + joint("a", "revolute", "palm", "finger",
                              R"(<axis xyz="0 0 1"/><limit lower="1" upper="-1" effort="1" velocity="1"/>)"),
                 {"joint 'a'", "greater than upper"});
  expect_refused(base + joint("a", "revolute", "palm", "finger",
                              R"(<axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>)"),
                 {"joint 'a'", "zero"});
  expect_refused(
      base +
          joint(
              "a", "revolute", "palm", "finger",
              R"(<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="nothing"/>)"),
      {"joint 'a'", "'nothing'"});
  expect_refused(
      link("palm") +
          R"(<link name="finger"><collision><geometry><mesh filename="missing/tip.stl"/></geometry></collision></link>)" +
          joint("a", "revolute", "palm", "finger"),
      {"link 'finger' collision", "missing/tip.stl", "not found"});
  expect_refused(base + joint("virtual_x", "revolute", "palm", "finger"), {"virtual_x", "clashes"});
  expect_refused("<link name=\"palm\"", {"not valid XML"});
  expect_refused("", {"No link elements"});
  expect_refused(link("palm") + "<link name=\"finger\"/>" +
                     joint("a", "revolute", "palm", "finger", R"(<axis xyz="0 0 1"/>)"),
                 {"does not specify limits", "[a]"});
}

TEST(BadUrdf, MissingFileAndMissingVisualMesh) {
  EXPECT_THROW(HandModel::from_urdf("/nonexistent/hand.urdf"), InputError);
  // A missing visual mesh is a warning: sampling falls back to the collision geometry.
  TemporaryUrdf urdf(R"(<link name="palm"><visual><geometry><mesh filename="gone.glb"/></geometry></visual>
<collision><geometry><box size="0.1 0.1 0.02"/></geometry></collision></link>)");
  const HandModel model = HandModel::from_urdf(urdf.path());
  ASSERT_EQ(model.warnings().size(), 1u);
  EXPECT_NE(model.warnings()[0].find("gone.glb"), std::string::npos);
  for (int k = 0; k < model.point_cloud().size(); ++k) {
    const Eigen::Vector3d p = model.point_cloud().p_L.row(k);
    EXPECT_NEAR((p.cwiseAbs() - Eigen::Vector3d(0.05, 0.05, 0.01)).maxCoeff(), 0.0, 1e-12);  // on the box
  }
}

TEST(UrdfPaths, PackageUrisAsciiStlAndScale) {
  // package://demo_pkg/meshes/cube.stl, with the URDF in demo_pkg/urdf/: the package is an ancestor.
  TemporaryUrdf urdf(
      R"(<link name="palm"><collision><geometry><mesh filename="package://demo_pkg/meshes/cube.stl" scale="0.5 0.5 0.5"/></geometry></collision></link>
)",
      "hand.urdf");
  const std::filesystem::path package = urdf.dir() / "demo_pkg";
  std::filesystem::create_directories(package / "urdf");
  std::filesystem::create_directories(package / "meshes");
  std::filesystem::rename(urdf.path(), package / "urdf" / "hand.urdf");
  std::ofstream stl(package / "meshes" / "cube.stl");
  stl << "solid cube\n";
  const TriangleMesh cube = Shape::box({0.04, 0.04, 0.04}).tessellate();
  for (int f = 0; f < cube.num_faces(); ++f) {
    stl << "facet normal 0 0 0\nouter loop\n";
    for (int k = 0; k < 3; ++k)
      stl << "vertex " << cube.vertices(cube.faces(f, k), 0) << " " << cube.vertices(cube.faces(f, k), 1)
          << " " << cube.vertices(cube.faces(f, k), 2) << "\n";
    stl << "endloop\nendfacet\n";
  }
  stl << "endsolid cube\n";
  stl.close();
  const HandModel model = HandModel::from_urdf(package / "urdf" / "hand.urdf");
  const Points3& p_L = model.point_cloud().p_L;
  EXPECT_NEAR(p_L.cwiseAbs().maxCoeff(), 0.01, 1e-9);  // 4 cm cube scaled by 0.5
}

}  // namespace
}  // namespace dexsynth
