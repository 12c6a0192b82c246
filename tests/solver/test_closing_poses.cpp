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
