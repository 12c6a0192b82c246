// dexsynth's forward kinematics and Jacobians against an independent implementation: MuJoCo 2.2.2 loading
// the same URDF (tests/support/mujoco_urdf.h). Every URDF link's world pose and the Jacobian columns of
// every URDF joint must agree to 1e-9 at seeded random configurations, on every shared hand and the demo
// hand. MuJoCo has neither dexsynth's virtual root joints nor <mimic>: its world is dexsynth's base frame
// B, so dexsynth's X_WL is compared with X_WB * X_BL(MuJoCo), and followers get the values dexsynth's
// full_from_independent gives them.

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "dexsynth/core/random.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dexsynth/kinematics/hand_model.h"
#include "support/mujoco_urdf.h"
#include "test_support.h"

namespace dexsynth {
namespace {

constexpr double kPositionTolerance = 1e-9;  // metres
constexpr double kRotationTolerance = 1e-9;  // radians
constexpr double kJacobianTolerance = 1e-9;  // metres per radian (or per metre), radians per radian
constexpr int kConfigurations = 100;

/// A random configuration inside the limits (continuous joints in [-pi, pi]), the base within 30 cm of
/// the origin at any orientation; followers from their leaders.
Eigen::VectorXd random_full_configuration(const HandModel& model, Random& random) {
  Eigen::VectorXd q(model.num_independent());
  const Eigen::VectorXd lower = model.independent_lower(), upper = model.independent_upper();
  for (int i = 0; i < q.size(); ++i) {
    const double lo = std::isfinite(lower[i]) ? lower[i] : -M_PI;
    const double hi = std::isfinite(upper[i]) ? upper[i] : M_PI;
    q[i] = random.uniform(lo, hi);
  }
  for (int i = 0; i < 3; ++i) q[i] = random.uniform(-0.3, 0.3);
  return model.full_from_independent(q);
}

/// Angle of the rotation between two rotation matrices (accurate for small angles too).
double rotation_angle(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  return Eigen::AngleAxisd(R_a.transpose() * R_b).angle();
}

/// The largest difference of one kind, and where it was seen.
struct Worst {
  double value = 0.0;
  std::string where;
  void update(double candidate, const std::string& place) {
    if (candidate > value || where.empty()) value = candidate, where = place;
  }
};

struct HandComparison {
  Worst position, rotation, translational_jacobian, rotational_jacobian;
  int bodies = 0, joints = 0, configurations = 0;
};

HandComparison compare_with_mujoco(const std::filesystem::path& urdf) {
  const HandModel model = HandModel::from_urdf(urdf);
  const testing::MjModelPtr mj_model = testing::load_mujoco_urdf(urdf);
  const testing::MjDataPtr mj_data = testing::make_mujoco_data(mj_model.get());
  const testing::MujocoCorrespondence map = testing::correspond(model, mj_model.get());
  HandData data(model);
  HandComparison result;
  result.bodies = mj_model->nbody - (map.base_body == 0 ? 0 : 1);
  result.joints = mj_model->njnt;

  Random random(20240611);
  std::vector<Eigen::VectorXd> configurations = {Eigen::VectorXd::Zero(model.num_full()),
                                                 model.canonical_full_configuration()};
  for (int c = 0; c < kConfigurations; ++c)
    configurations.push_back(random_full_configuration(model, random));
  // One point per link in its frame, up to 5 cm from the origin, kept for every configuration.
  std::vector<Eigen::Vector3d> p_LP(model.num_links());
  for (Eigen::Vector3d& p : p_LP)
    p = Eigen::Vector3d(random.uniform(-0.05, 0.05), random.uniform(-0.05, 0.05),
                        random.uniform(-0.05, 0.05));

  Eigen::Matrix3Xd J_WP, Jw_WL;
  Eigen::Matrix<mjtNum, 3, Eigen::Dynamic, Eigen::RowMajor> jacp(3, mj_model->nv), jacr(3, mj_model->nv);
  for (size_t c = 0; c < configurations.size(); ++c) {
    const Eigen::VectorXd& q_full = configurations[c];
    forward_kinematics(model, data, q_full);
    testing::set_qpos(map, q_full, mj_data.get());
    mj_kinematics(mj_model.get(), mj_data.get());
    mj_comPos(mj_model.get(), mj_data.get());  // cdof and subtree_com, which mj_jac reads
    ++result.configurations;

    // MuJoCo's world is the base frame B (the URDF root is welded to it at the identity, checked here too).
    const Eigen::Isometry3d X_WB = data.X_WL[model.base_link()];
    const Eigen::Isometry3d X_BW_mujoco = testing::body_pose(mj_data.get(), map.base_body).inverse();
    for (int link = 0; link < model.num_links(); ++link) {
      const int body = map.body_of_link[link];
      if (body < 0) continue;
      const std::string place = "link '" + model.link(link).name + "' at configuration " + std::to_string(c);
      const Eigen::Isometry3d X_BL_mujoco = X_BW_mujoco * testing::body_pose(mj_data.get(), body);
      const Eigen::Isometry3d X_WL_mujoco = X_WB * X_BL_mujoco;
      result.position.update((data.X_WL[link].translation() - X_WL_mujoco.translation()).norm(), place);
      result.rotation.update(rotation_angle(data.X_WL[link].linear(), X_WL_mujoco.linear()), place);

      // Jacobians of a point P fixed on the link; MuJoCo's columns are in B, dexsynth's in W.
      point_jacobian(model, data, link, p_LP[link], J_WP, Coordinates::kFull);
      rotational_jacobian(model, data, link, Jw_WL, Coordinates::kFull);
      const Eigen::Vector3d p_WP_mujoco = testing::body_pose(mj_data.get(), body) * p_LP[link];
      mj_jac(mj_model.get(), mj_data.get(), jacp.data(), jacr.data(), p_WP_mujoco.data(), body);
      for (int k = 0; k < model.num_full(); ++k) {
        const int dof = map.dof_of_full[k];
        if (dof < 0) continue;
        const std::string column =
            place + ", column of joint '" + model.link(model.full_joint_link(k)).joint.name + "'";
        const Eigen::Vector3d mujoco_translational = X_WB.linear() * jacp.col(dof);
        const Eigen::Vector3d mujoco_rotational = X_WB.linear() * jacr.col(dof);
        result.translational_jacobian.update((J_WP.col(k) - mujoco_translational).norm(), column);
        result.rotational_jacobian.update((Jw_WL.col(k) - mujoco_rotational).norm(), column);
      }
    }
  }
  return result;
}

std::string scientific(double value) {
  std::ostringstream text;
  text << std::scientific << std::setprecision(2) << value;
  return text.str();
}

TEST(MujocoFk, PosesAndJacobiansMatchMujocoOnEveryHand) {
  std::vector<std::pair<std::string, std::filesystem::path>> hands = testing::shared_hand_urdfs();
  hands.emplace_back("demo", testing::demo_hand_urdf());
  std::cout << std::left << std::setw(14) << "hand" << std::setw(8) << "bodies" << std::setw(8) << "joints"
            << std::setw(12) << "position" << std::setw(12) << "rotation" << std::setw(12) << "J_trans"
            << std::setw(12) << "J_rot"
            << "  (worst over " << kConfigurations + 2 << " configurations)\n";
  for (const auto& [label, urdf] : hands) {
    SCOPED_TRACE(label + " (" + urdf.string() + ")");
    HandComparison result;
    try {
      result = compare_with_mujoco(urdf);
    } catch (const std::exception& error) {
      ADD_FAILURE() << error.what();
      continue;
    }
    std::cout << std::left << std::setw(14) << label << std::setw(8) << result.bodies << std::setw(8)
              << result.joints << std::setw(12) << scientific(result.position.value) << std::setw(12)
              << scientific(result.rotation.value) << std::setw(12)
              << scientific(result.translational_jacobian.value) << std::setw(12)
              << scientific(result.rotational_jacobian.value) << "\n";
    RecordProperty(label + "_max_position_error_m", scientific(result.position.value));
    RecordProperty(label + "_max_rotation_error_rad", scientific(result.rotation.value));
    RecordProperty(label + "_max_translational_jacobian_error",
                   scientific(result.translational_jacobian.value));
    RecordProperty(label + "_max_rotational_jacobian_error", scientific(result.rotational_jacobian.value));
    EXPECT_GT(result.bodies, 1);
    EXPECT_GT(result.joints, 0);
    EXPECT_LE(result.position.value, kPositionTolerance) << result.position.where;
    EXPECT_LE(result.rotation.value, kRotationTolerance) << result.rotation.where;
    EXPECT_LE(result.translational_jacobian.value, kJacobianTolerance) << result.translational_jacobian.where;
    EXPECT_LE(result.rotational_jacobian.value, kJacobianTolerance) << result.rotational_jacobian.where;
  }
}

TEST(MujocoFk, LoaderKeepsEveryLinkAndJoint) {
  // fusestatic="false": links behind fixed joints (Allegro's fingertips, Shadow's sensor frames) stay bodies.
  const auto hands = testing::shared_hand_urdfs();
  const std::filesystem::path allegro = hands.front().second;
  const HandModel model = HandModel::from_urdf(allegro);
  const testing::MjModelPtr mj_model = testing::load_mujoco_urdf(allegro);
  const testing::MujocoCorrespondence map = testing::correspond(model, mj_model.get());
  int urdf_links = 0;
  for (int i = 0; i < model.num_links(); ++i) urdf_links += model.link(i).is_virtual ? 0 : 1;
  EXPECT_EQ(mj_model->nbody - 1, urdf_links);  // Allegro's root is not named "world"
  EXPECT_GT(map.base_body, 0);
  EXPECT_EQ(mj_model->njnt, model.num_full() - HandModel::kNumVirtual);
  EXPECT_EQ(std::count(map.body_of_link.begin(), map.body_of_link.end(), -1), model.num_links() - urdf_links);
}

TEST(MujocoFk, LoaderRefusesAMissingFile) {
  EXPECT_THROW(testing::load_mujoco_urdf(std::filesystem::temp_directory_path() / "no_such_hand.urdf"),
               std::runtime_error);
}

}  // namespace
}  // namespace dexsynth
