// Pre-grasp and squeeze poses: checked through forward kinematics and the exact field of a sphere, not
// through the least-squares fit that makes them.

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "dexsynth/core/error.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dexsynth/solver/synthesis.h"
#include "test_support.h"

namespace dexsynth {
namespace {

// Every shared hand with a mimic joint (Inspire) or without, on a 4 cm sphere: at the pre-grasp each
// contact stands about pregrasp_distance further out than at the grasp, at the squeeze about as far in;
// the base pose never moves and the joints stay within their limits.
TEST(ClosingPoses, ContactsStandOffAtThePregraspAndPressInAtTheSqueeze) {
  const double radius = 0.04, offset = 0.005;
  const SphereField field(Eigen::Vector3d::Zero(), radius);
  Random random(7);
  const SynthesisObject object{field, sample_surface(Shape::sphere(radius), 2048, random)};
  for (const auto& [name, urdf] : testing::shared_hand_urdfs()) {
    if (name.find("left") != std::string::npos) continue;  // mirror images of the right hands
    SCOPED_TRACE(name);
    const HandModel hand = HandModel::from_urdf(urdf);
    SynthesisOptions options;
    options.num_grasps = 4;
    options.seed = 11;
    options.closing_poses.pregrasp_distance = offset;
    options.closing_poses.squeeze_distance = offset;
    options.closing_poses.squeeze_force = 0.0;  // the squeeze by distance
    const SynthesisResult result = synthesize(hand, object, options);
    const ContactCandidates candidates = synthesis_contact_candidates(hand, options);
    const Eigen::VectorXd lower = hand.independent_lower(), upper = hand.independent_upper();
    HandData data(hand);
    auto distances = [&](const Eigen::VectorXd& q_full, const std::vector<LinkPoint>& contacts) {
      forward_kinematics(hand, data, q_full);
      std::vector<double> phi;
      for (const LinkPoint& c : contacts) phi.push_back((data.X_WL[c.link] * c.p_L).norm() - radius);
      return phi;
    };
    std::vector<double> out_errors, in_errors;
    int wrong_side = 0, poses = 0;
    for (const SynthesizedGrasp& grasp : result.grasps) {
      ASSERT_EQ(grasp.q_pregrasp.size(), hand.num_full());
      ASSERT_EQ(grasp.q_squeeze.size(), hand.num_full());
      EXPECT_EQ(grasp.q_pregrasp.head<6>(), grasp.q_full.head<6>());
      EXPECT_EQ(grasp.q_squeeze.head<6>(), grasp.q_full.head<6>());
      for (const Eigen::VectorXd* pose : {&grasp.q_pregrasp, &grasp.q_squeeze}) {
        const Eigen::VectorXd q = hand.independent_from_full(*pose);
        EXPECT_TRUE((q.array() >= lower.array() - 1e-12).all() && (q.array() <= upper.array() + 1e-12).all());
        // Mimic followers follow their leaders.
        EXPECT_LT((hand.full_from_independent(q) - *pose).cwiseAbs().maxCoeff(), 1e-12);
      }
      const std::vector<LinkPoint> contacts = candidates.select(grasp.contacts);
      const std::vector<double> at_grasp = distances(grasp.q_full, contacts);
      const std::vector<double> at_pregrasp = distances(grasp.q_pregrasp, contacts);
      const std::vector<double> at_squeeze = distances(grasp.q_squeeze, contacts);
      for (size_t c = 0; c < contacts.size(); ++c) {
        out_errors.push_back(std::abs(at_pregrasp[c] - at_grasp[c] - offset));
        in_errors.push_back(std::abs(at_grasp[c] - at_squeeze[c] - offset));
        // Every contact leaves the surface at the pre-grasp and presses in at the squeeze, but for a few:
        // where a joint is at its limit the fit can slide a contact along the surface and off a curved one
        // (Inspire: a squeeze contact up to 4 mm outside). A stricter fit that holds such joints
        // and weighs the motion along the surface removes them but held fewer grasps under strict
        // (docs/SYNTHESIS.md), so they are counted, not forbidden.
        EXPECT_GT(at_pregrasp[c] - at_grasp[c], -0.005) << "contact " << c;
        EXPECT_GT(at_grasp[c] - at_squeeze[c], -0.005) << "contact " << c;
        wrong_side += (at_pregrasp[c] <= at_grasp[c]) + (at_grasp[c] <= at_squeeze[c]);
        poses += 2;
      }
    }
    // Most contacts reach the distance; the median error is a small part of it.
    std::sort(out_errors.begin(), out_errors.end());
    std::sort(in_errors.begin(), in_errors.end());
    EXPECT_LT(out_errors[out_errors.size() / 2], 0.2 * offset);
    EXPECT_LT(in_errors[in_errors.size() / 2], 0.2 * offset);
    EXPECT_LE(wrong_side, poses / 10) << "contacts on the wrong side of the grasp";
    std::cout << name << ": median / 90th percentile offset error, pre-grasp "
              << out_errors[out_errors.size() / 2] * 1e3 << " / "
              << out_errors[out_errors.size() * 9 / 10] * 1e3 << " mm, squeeze "
              << in_errors[in_errors.size() / 2] * 1e3 << " / " << in_errors[in_errors.size() * 9 / 10] * 1e3
              << " mm\n";
  }
}

// The forces of one contact: normal part along the inward normal at least the base force, the rest inside
// the cone of the solver's edges (tangential at most friction times the normal part).
void expect_inside_cones(const std::vector<Eigen::Vector3d>& forces,
                         const std::vector<Eigen::Vector3d>& inward, double normal_force, double friction) {
  for (size_t i = 0; i < forces.size(); ++i) {
    const double normal = forces[i].dot(inward[i]);
    const double tangential = (forces[i] - normal * inward[i]).norm();
    EXPECT_GE(normal, normal_force - 1e-9) << "contact " << i;
    EXPECT_LE(tangential, friction * normal * std::sqrt(2.0) + 1e-9) << "contact " << i;
  }
}

Eigen::Matrix<double, 6, 1> net_wrench(const std::vector<Eigen::Vector3d>& p,
                                       const std::vector<Eigen::Vector3d>& f, const Eigen::Vector3d& centre) {
  Eigen::Matrix<double, 6, 1> w = Eigen::Matrix<double, 6, 1>::Zero();
  for (size_t i = 0; i < p.size(); ++i) {
    w.head<3>() += f[i];
    w.tail<3>() += (p[i] - centre).cross(f[i]);
  }
  return w;
}

// Closed forms on a sphere of radius r about the origin. Two antipodal contacts balance with their base
// forces alone. A thumb against two fingers 30 degrees off its line leaves 2 cos 30 - 1 = 0.73 F unbalanced
// with equal normal forces; balanced, the net force and torque vanish, within the cones. Three contacts
// on one hemisphere's pole cannot balance: the forces stay finite and press at least F.
TEST(ClosingPoses, SqueezeForcesBalanceWhereTheConesAllow) {
  const double r = 0.04, F = 2.0, mu = 0.5;
  const Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  {
    const std::vector<Eigen::Vector3d> p = {{r, 0, 0}, {-r, 0, 0}}, c = {{-1, 0, 0}, {1, 0, 0}};
    const auto f = balanced_squeeze_forces(p, c, centre, r, F, mu);
    EXPECT_LT((f[0] - F * c[0]).norm(), 1e-9);
    EXPECT_LT((f[1] - F * c[1]).norm(), 1e-9);
  }
  {
    const double angle = 30.0 * M_PI / 180.0;
    std::vector<Eigen::Vector3d> p = {{r, 0, 0}}, c = {{-1, 0, 0}};
    for (double side : {1.0, -1.0}) {
      const Eigen::Vector3d u(-std::cos(angle), side * std::sin(angle), 0.0);
      p.push_back(r * u);
      c.push_back(-u);
    }
    std::vector<Eigen::Vector3d> equal;
    for (const Eigen::Vector3d& inward : c) equal.push_back(F * inward);
    EXPECT_NEAR(net_wrench(p, equal, centre).head<3>().norm(), (2 * std::cos(angle) - 1) * F, 1e-12);
    const auto f = balanced_squeeze_forces(p, c, centre, r, F, mu);
    const Eigen::Matrix<double, 6, 1> w = net_wrench(p, f, centre);
    EXPECT_LT(w.head<3>().norm(), 0.01 * F);
    EXPECT_LT(w.tail<3>().norm() / r, 0.01 * F);
    expect_inside_cones(f, c, F, mu);
    // The thumb takes the difference: it presses harder than the base force.
    EXPECT_GT(f[0].dot(c[0]), 1.3 * F);
  }
  {
    std::vector<Eigen::Vector3d> p, c;
    for (double y : {-0.2, 0.0, 0.2}) {
      const Eigen::Vector3d u = Eigen::Vector3d(1, y, 0).normalized();
      p.push_back(r * u);
      c.push_back(-u);
    }
    const auto f = balanced_squeeze_forces(p, c, centre, r, F, mu);
    for (const Eigen::Vector3d& force : f) EXPECT_TRUE(force.allFinite());
    expect_inside_cones(f, c, F, mu);
    EXPECT_GT(net_wrench(p, f, centre).head<3>().norm(), F);  // nothing on the other side to balance them
  }
}

// The squeeze by force, on every shared right hand and a 4 cm sphere: at the touch pose the contacts lie
// on the exact surface, and the squeeze adds J^T f / stiffness to it, with J from central differences of
// the forward kinematics (not the analytic Jacobian the code uses), on every joint no limit clips; the
// reported forces balance on most grasps.
TEST(ClosingPoses, SqueezeByForceAddsTheTorquesOfBalancedForces) {
  const double radius = 0.04, stiffness = 5.0, force = 2.0;
  const SphereField field(Eigen::Vector3d::Zero(), radius);
  Random random(7);
  const SynthesisObject object{field, sample_surface(Shape::sphere(radius), 2048, random)};
  for (const auto& [name, urdf] : testing::shared_hand_urdfs()) {
    if (name.find("left") != std::string::npos) continue;
    SCOPED_TRACE(name);
    const HandModel hand = HandModel::from_urdf(urdf);
    SynthesisOptions options;
    options.num_grasps = 4;
    options.seed = 11;
    const SynthesisResult result = synthesize(hand, object, options);
    const ContactCandidates candidates = synthesis_contact_candidates(hand, options);
    ClosingPoseOptions by_force;
    by_force.squeeze_force = force;
    by_force.squeeze_stiffness = stiffness;
    const int fingers = hand.num_independent() - HandModel::kNumVirtual;
    const Eigen::VectorXd lower = hand.independent_lower(), upper = hand.independent_upper();
    HandData data(hand);
    int balanced = 0, checked_joints = 0;
    for (const SynthesizedGrasp& grasp : result.grasps) {
      const std::vector<LinkPoint> contacts = candidates.select(grasp.contacts);
      const ClosingPoses poses = closing_poses(hand, field, grasp.q_full, contacts, by_force);
      ASSERT_EQ(poses.squeeze_forces_W.size(), contacts.size());
      EXPECT_EQ(poses.q_squeeze.head<6>(), grasp.q_full.head<6>());
      const Eigen::VectorXd q_touch = hand.independent_from_full(poses.q_touch);
      const Eigen::VectorXd q_squeeze = hand.independent_from_full(poses.q_squeeze);
      // At the touch pose the contacts lie on the exact sphere, but for a contact whose joints are at a
      // limit.
      forward_kinematics(hand, data, poses.q_touch);
      std::vector<Eigen::Vector3d> p_W;
      for (const LinkPoint& contact : contacts) p_W.push_back(data.X_WL[contact.link] * contact.p_L);
      int on_surface = 0;
      for (const Eigen::Vector3d& p : p_W) on_surface += std::abs(p.norm() - radius) < 1e-3;
      EXPECT_GE(on_surface, static_cast<int>(contacts.size()) - 1);
      // stiffness (q_squeeze - q_touch) = J^T f on every joint the limits do not clip.
      for (int j = 0; j < fingers; ++j) {
        const int i = HandModel::kNumVirtual + j;
        if (q_squeeze[i] <= lower[i] + 1e-12 || q_squeeze[i] >= upper[i] - 1e-12) continue;
        double torque = 0.0;
        const double h = 1e-6;
        Eigen::VectorXd plus = q_touch, minus = q_touch;
        plus[i] += h;
        minus[i] -= h;
        for (size_t c = 0; c < contacts.size(); ++c) {
          forward_kinematics(hand, data, hand.full_from_independent(plus));
          const Eigen::Vector3d p_plus = data.X_WL[contacts[c].link] * contacts[c].p_L;
          forward_kinematics(hand, data, hand.full_from_independent(minus));
          const Eigen::Vector3d p_minus = data.X_WL[contacts[c].link] * contacts[c].p_L;
          torque += ((p_plus - p_minus) / (2 * h)).dot(poses.squeeze_forces_W[c]);
        }
        EXPECT_NEAR(stiffness * (q_squeeze[i] - q_touch[i]), torque, 1e-6 + 1e-4 * std::abs(torque))
            << "joint " << j;
        ++checked_joints;
      }
      const Eigen::Matrix<double, 6, 1> w = net_wrench(p_W, poses.squeeze_forces_W, Eigen::Vector3d::Zero());
      EXPECT_LT((w - poses.squeeze_net_wrench).norm(), 0.05 * force);
      balanced += w.head<3>().norm() < 0.05 * force;
    }
    EXPECT_GE(balanced, 2) << "of 4 grasps";
    EXPECT_GE(checked_joints, fingers);
  }
}

TEST(ClosingPoses, NoneAtZeroDistanceAndBadDistancesRefused) {
  const HandModel hand = HandModel::from_urdf(testing::demo_hand_urdf());
  const SphereField field(Eigen::Vector3d::Zero(), 0.03);
  Random random(1);
  const SynthesisObject object{field, sample_surface(Shape::sphere(0.03), 1024, random)};
  SynthesisOptions options;
  options.num_grasps = 2;
  options.closing_poses.pregrasp_distance = 0.0;
  for (const SynthesizedGrasp& grasp : synthesize(hand, object, options).grasps) {
    EXPECT_EQ(grasp.q_pregrasp.size(), 0);
    EXPECT_EQ(grasp.q_squeeze.size(), 0);
  }
  for (double bad : {-0.001, 0.2, std::nan("")}) {
    SynthesisOptions pregrasp = options, squeeze = options;
    pregrasp.closing_poses.pregrasp_distance = bad;
    squeeze.closing_poses.squeeze_distance = bad;
    EXPECT_THROW(check_synthesis_options(pregrasp), InputError) << bad;
    EXPECT_THROW(check_synthesis_options(squeeze), InputError) << bad;
  }
  EXPECT_THROW(closing_poses(hand, field, Eigen::VectorXd::Zero(3), {}), InputError);
}

}  // namespace
}  // namespace dexsynth
