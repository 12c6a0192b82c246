// dexsynth's forward kinematics and Jacobians against an independent implementation: MuJoCo 2.2.2 loading
// the same URDF (tests/support/mujoco_urdf.h). Every URDF link's world pose and the Jacobian columns of
// every URDF joint must agree to 1e-9 at seeded random configurations, on every shared hand and the demo
// hand. MuJoCo ignores <mimic>: followers get the values dexsynth's full_from_independent gives them.
// MuJoCo's model of the plain URDF has no virtual root joints: its world is dexsynth's base frame B, so
// dexsynth's X_WL is compared with X_WB * X_BL(MuJoCo). A second pass loads the URDF with the six virtual
// joints inserted into MuJoCo's copy too, which checks the base pose and the virtual Jacobian columns.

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
#include <Eigen/Eigenvalues>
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

/// With virtual_joints, MuJoCo's model gets dexsynth's virtual joints too (see mujoco_urdf.h).
HandComparison compare_with_mujoco(const std::filesystem::path& urdf, bool virtual_joints) {
  const HandModel model = HandModel::from_urdf(urdf);
  const testing::MjModelPtr mj_model =
      virtual_joints ? testing::load_mujoco_urdf_with_virtual_joints(model) : testing::load_mujoco_urdf(urdf);
  const testing::MjDataPtr mj_data = testing::make_mujoco_data(mj_model.get());
  const testing::MujocoCorrespondence map = testing::correspond(model, mj_model.get());
  HandData data(model);
  HandComparison result;
  result.bodies = static_cast<int>(
      std::count_if(map.body_of_link.begin(), map.body_of_link.end(), [](int body) { return body >= 0; }));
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

    // X_WM maps MuJoCo's world M to dexsynth's: the identity with virtual joints, else X_WB X_BM, since
    // MuJoCo's world is then the base frame B (the URDF root welded to it, at the identity: checked too).
    const Eigen::Isometry3d X_WM =
        map.has_virtual_joints
            ? Eigen::Isometry3d::Identity()
            : data.X_WL[model.base_link()] * testing::body_pose(mj_data.get(), map.base_body).inverse();
    for (int link = 0; link < model.num_links(); ++link) {
      const int body = map.body_of_link[link];
      if (body < 0) continue;
      const std::string place = "link '" + model.link(link).name + "' at configuration " + std::to_string(c);
      const Eigen::Isometry3d X_ML_mujoco = testing::body_pose(mj_data.get(), body);
      const Eigen::Isometry3d X_WL_mujoco = X_WM * X_ML_mujoco;
      result.position.update((data.X_WL[link].translation() - X_WL_mujoco.translation()).norm(), place);
      result.rotation.update(rotation_angle(data.X_WL[link].linear(), X_WL_mujoco.linear()), place);

      // Jacobians of a point P fixed on the link; MuJoCo's columns are in M, dexsynth's in W.
      point_jacobian(model, data, link, p_LP[link], J_WP, Coordinates::kFull);
      rotational_jacobian(model, data, link, Jw_WL, Coordinates::kFull);
      const Eigen::Vector3d p_MP_mujoco = X_ML_mujoco * p_LP[link];
      mj_jac(mj_model.get(), mj_data.get(), jacp.data(), jacr.data(), p_MP_mujoco.data(), body);
      for (int k = 0; k < model.num_full(); ++k) {
        const int dof = map.dof_of_full[k];
        if (dof < 0) continue;
        const std::string column =
            place + ", column of joint '" + model.link(model.full_joint_link(k)).joint.name + "'";
        const Eigen::Vector3d mujoco_translational = X_WM.linear() * jacp.col(dof);
        const Eigen::Vector3d mujoco_rotational = X_WM.linear() * jacr.col(dof);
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

/// Compares every hand and prints (and records) the worst differences per hand.
void check_every_hand(bool virtual_joints) {
  std::vector<std::pair<std::string, std::filesystem::path>> hands = testing::shared_hand_urdfs();
  hands.emplace_back("demo", testing::demo_hand_urdf());
  std::cout << std::left << std::setw(14) << "hand" << std::setw(8) << "bodies" << std::setw(8) << "joints"
            << std::setw(12) << "position" << std::setw(12) << "rotation" << std::setw(12) << "J_trans"
            << std::setw(12) << "J_rot"
            << "  (worst over " << kConfigurations + 2 << " configurations; "
            << (virtual_joints ? "virtual joints in MuJoCo too" : "MuJoCo without virtual joints") << ")\n";
  for (const auto& [label, urdf] : hands) {
    SCOPED_TRACE(label + " (" + urdf.string() + ")");
    HandComparison result;
    try {
      result = compare_with_mujoco(urdf, virtual_joints);
    } catch (const std::exception& error) {
      ADD_FAILURE() << error.what();
      continue;
    }
    std::cout << std::left << std::setw(14) << label << std::setw(8) << result.bodies << std::setw(8)
              << result.joints << std::setw(12) << scientific(result.position.value) << std::setw(12)
              << scientific(result.rotation.value) << std::setw(12)
              << scientific(result.translational_jacobian.value) << std::setw(12)
              << scientific(result.rotational_jacobian.value) << "\n";
    const std::string key = label + (virtual_joints ? "_virtual" : "");
    ::testing::Test::RecordProperty(key + "_max_position_error_m", scientific(result.position.value));
    ::testing::Test::RecordProperty(key + "_max_rotation_error_rad", scientific(result.rotation.value));
    ::testing::Test::RecordProperty(key + "_max_translational_jacobian_error",
                                    scientific(result.translational_jacobian.value));
    ::testing::Test::RecordProperty(key + "_max_rotational_jacobian_error",
                                    scientific(result.rotational_jacobian.value));
    EXPECT_GT(result.bodies, 1);
    EXPECT_GT(result.joints, virtual_joints ? HandModel::kNumVirtual : 0);
    EXPECT_LE(result.position.value, kPositionTolerance) << result.position.where;
    EXPECT_LE(result.rotation.value, kRotationTolerance) << result.rotation.where;
    EXPECT_LE(result.translational_jacobian.value, kJacobianTolerance) << result.translational_jacobian.where;
    EXPECT_LE(result.rotational_jacobian.value, kJacobianTolerance) << result.rotational_jacobian.where;
  }
}

TEST(MujocoFk, PosesAndJacobiansMatchMujocoOnEveryHand) { check_every_hand(/*virtual_joints=*/false); }

TEST(MujocoFk, WithVirtualJointsInMujocoTooEveryColumnMatches) { check_every_hand(/*virtual_joints=*/true); }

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
  EXPECT_FALSE(map.has_virtual_joints);
}

TEST(MujocoFk, VirtualJointsLoadAboveARootNamedWorld) {
  // Shadow's URDF root is called "world", which MuJoCo would take for its own immovable world body.
  const HandModel model = HandModel::from_urdf(testing::shared_hand_urdfs()[3].second);
  ASSERT_EQ(model.link(model.base_link()).name, "world");
  const testing::MjModelPtr mj_model = testing::load_mujoco_urdf_with_virtual_joints(model);
  const testing::MujocoCorrespondence map = testing::correspond(model, mj_model.get());
  EXPECT_TRUE(map.has_virtual_joints);
  EXPECT_EQ(mj_model->njnt, model.num_full());
  EXPECT_GT(map.base_body, 0);
  for (int k = 0; k < model.num_full(); ++k) EXPECT_GE(map.dof_of_full[k], 0) << k;
}

TEST(MujocoFk, LinkInertialsMatchMujocosReadingOfTheUrdf) {
  // MuJoCo reads <inertial> itself: the mass and centre of mass as given, the inertia diagonalised (its
  // principal moments, which balanceinertia and boundinertia change only where the URDF's are not valid).
  auto hands = testing::shared_hand_urdfs();
  hands.emplace_back("demo", testing::demo_hand_urdf());
  for (const auto& [label, urdf] : hands) {
    SCOPED_TRACE(label);
    const HandModel model = HandModel::from_urdf(urdf);
    const testing::MjModelPtr mj_model = testing::load_mujoco_urdf(urdf);
    const testing::MujocoCorrespondence map = testing::correspond(model, mj_model.get());
    int compared = 0;
    for (int i = 0; i < model.num_links(); ++i) {
      const Link& link = model.link(i);
      const int body = map.body_of_link[i];
      if (!link.inertial || body <= 0) continue;
      SCOPED_TRACE(link.name);
      EXPECT_NEAR(link.inertial->mass, mj_model->body_mass[body], 1e-12);
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(link.inertial->p_LCm[k], mj_model->body_ipos[3 * body + k], 1e-9);
      Eigen::Vector3d moments =
          Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(link.inertial->I_L).eigenvalues();
      const bool valid = moments.minCoeff() > 1e-12 && moments[0] + moments[1] >= moments[2];
      if (valid) {
        Eigen::Vector3d mujoco(mj_model->body_inertia + 3 * body);
        std::sort(mujoco.data(), mujoco.data() + 3);
        EXPECT_LE((moments - mujoco).norm(), 1e-9 * std::max(1.0, mujoco.norm()));
      }
      ++compared;
    }
    EXPECT_GT(compared, 0);
  }
}

TEST(MujocoFk, LoaderRefusesAMissingFile) {
  EXPECT_THROW(testing::load_mujoco_urdf(std::filesystem::temp_directory_path() / "no_such_hand.urdf"),
               std::runtime_error);
}

}  // namespace
}  // namespace dexsynth
