// The strict protocol fails a hand that penetrates itself more than 1 cm at the pre-grasp or the grasp, as
// DexGraspBench does. Overlap is found independently of MuJoCo: points of one link's surface deep inside
// another link's convex hull (energies' HandCollisionModel) mean the two links must move at least that far
// apart, so MuJoCo's penetration depth for the pair is at least that deep.

#include <set>
#include <string>

#include <gtest/gtest.h>

#include "dexsynth/core/error.h"
#include "dexsynth/core/random.h"
#include "dexsynth/energies/hand_collision.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dexsynth/sim/scene.h"
#include "dexsynth/sim/validator.h"
#include "sim_fixtures.h"
#include "test_support.h"

namespace dexsynth {
namespace {

// The deepest point of the hand's point cloud inside the hull of another link that the scene lets collide
// with it (not the same or a parent/child body, and not a pair the scene excluded for touching at rest).
double deepest_cloud_point_in_other_links(const HandModel& hand, const HandCollisionModel& collision,
                                          const std::set<std::pair<std::string, std::string>>& excluded,
                                          const Eigen::VectorXd& q) {
  HandData data(hand);
  forward_kinematics(hand, data, q);
  const std::vector<Eigen::Vector4d> spheres_W = collision.world_spheres(data);
  const HandPointCloud& cloud = hand.point_cloud();
  double deepest = 0.0;
  for (int i = 0; i < cloud.size(); ++i) {
    const int probe = cloud.link[i];
    std::vector<int> links;
    for (int other : collision.links_with_hulls()) {
      const std::string& a = hand.link(probe).name;
      const std::string& b = hand.link(other).name;
      if (collision.checks(probe, other) && !excluded.count({a, b}) && !excluded.count({b, a}))
        links.push_back(other);
    }
    const Eigen::Vector3d p_W = data.X_WL[probe] * cloud.p_L.row(i).transpose();
    int link = -1;
    Eigen::Vector3d normal_W;
    deepest = std::max(deepest, collision.deepest(data, spheres_W, p_W, links, link, normal_W));
  }
  return deepest;
}

// Allegro right in the strict scene with a box 5 m away, so that only the hand's own overlap can count, and
// a seeded random pose of its fingers whose links overlap by more than 1.3 cm by the independent measure (a
// point can lie no deeper in a hull than its inradius: about 1 cm for a finger link, more for the palm).
struct CrossedAllegro {
  HandModel hand = HandModel::from_urdf(testing::shared_hand_urdfs()[1].second);
  HandCollisionModel collision{hand};
  SimScene scene = SimScene::build(hand, far_box(), Protocol::strict());
  std::set<std::pair<std::string, std::string>> excluded{scene.excluded_pairs().begin(),
                                                         scene.excluded_pairs().end()};
  Eigen::VectorXd crossed;
  double overlap = 0.0;

  CrossedAllegro() {
    Random random(7);
    const Eigen::VectorXd lower = hand.independent_lower(), upper = hand.independent_upper();
    for (int attempt = 0; attempt < 2000 && crossed.size() == 0; ++attempt) {
      Eigen::VectorXd q = Eigen::VectorXd::Zero(hand.num_independent());
      for (int k = HandModel::kNumVirtual; k < q.size(); ++k) q[k] = random.uniform(lower[k], upper[k]);
      const Eigen::VectorXd q_full = hand.full_from_independent(q);
      overlap = deepest_cloud_point_in_other_links(hand, collision, excluded, q_full);
      if (overlap > 0.013) crossed = q_full;
    }
  }
  static SimObject far_box() {
    SimObject far = testing::box_object({0.02, 0.02, 0.02});
    far.convex_pieces[0].vertices.col(0).array() += 5.0;
    return far;
  }
};

TEST(StrictSelfPenetration, CrossedFingersFailAtOnceAndAnOpenHandDoesNot) {
  const CrossedAllegro allegro;
  const HandModel& hand = allegro.hand;
  const HandCollisionModel& collision = allegro.collision;
  const SimScene& scene = allegro.scene;
  const auto& excluded = allegro.excluded;
  const Eigen::VectorXd& crossed = allegro.crossed;
  const double overlap = allegro.overlap;
  const SimObject far = CrossedAllegro::far_box();
  ASSERT_GT(crossed.size(), 0) << "no overlapping pose found";
  SimData data(scene);
  const GraspResult r = validate_grasp(scene, data, crossed);
  EXPECT_EQ(r.failure, "self_penetration") << "independent overlap " << overlap << " m";
  EXPECT_GT(std::max(r.grasp_self_penetration, r.initial_self_penetration), 0.01);

  // The canonical pose: fingers apart, no overlap by the independent measure either.
  const Eigen::VectorXd open = hand.canonical_full_configuration();
  ASSERT_EQ(deepest_cloud_point_in_other_links(hand, collision, excluded, open), 0.0);
  const GraspResult apart = validate_grasp(scene, data, open);
  EXPECT_NE(apart.failure, "self_penetration");
  EXPECT_LT(apart.grasp_self_penetration, 0.001);

  // Without hand self-collision (paper) there is nothing to measure.
  const SimScene paper = SimScene::build(hand, far, Protocol::paper());
  SimData paper_data(paper);
  const GraspResult unmeasured = validate_grasp(paper, paper_data, crossed);
  EXPECT_NE(unmeasured.failure, "self_penetration");
  EXPECT_TRUE(std::isnan(unmeasured.grasp_self_penetration));
}

// The depths synthesis's retries read (penetration_depths) are the ones the test fails by: at the crossed
// pose at least the independent overlap and beyond the 1 cm limit, with nothing in the object 5 m away; at
// the canonical pose neither.
TEST(StrictSelfPenetration, PenetrationDepthsAreTheOnesTheTestFailsBy) {
  const CrossedAllegro allegro;
  ASSERT_GT(allegro.crossed.size(), 0) << "no overlapping pose found";
  SimData data(allegro.scene);
  const PenetrationDepths crossed = penetration_depths(allegro.scene, data, allegro.crossed);
  EXPECT_GE(crossed.self, allegro.overlap);
  EXPECT_EQ(crossed.object, 0.0);
  const GraspResult r = validate_grasp(allegro.scene, data, allegro.crossed);
  EXPECT_EQ(crossed.self, r.grasp_self_penetration);
  const PenetrationDepths open =
      penetration_depths(allegro.scene, data, allegro.hand.canonical_full_configuration());
  EXPECT_LT(open.self, 0.001);
  EXPECT_EQ(open.object, 0.0);
  EXPECT_THROW(penetration_depths(allegro.scene, data, Eigen::VectorXd::Zero(3)), InputError);
}

}  // namespace
}  // namespace dexsynth
