// The strict protocol fails a hand that penetrates itself more than 1 cm at the pre-grasp or the grasp, as
// DexGraspBench does. Overlap is found independently of MuJoCo: points of one link's surface deep inside
// another link's convex hull (energies' HandCollisionModel) mean the two links must move at least that far
// apart, so MuJoCo's penetration depth for the pair is at least that deep.

#include <set>
#include <string>

#include <gtest/gtest.h>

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

TEST(StrictSelfPenetration, CrossedFingersFailAtOnceAndAnOpenHandDoesNot) {
  const HandModel hand = HandModel::from_urdf(testing::shared_hand_urdfs()[1].second);  // Allegro right
  const HandCollisionModel collision(hand);
  // The object far away: nothing of the hand touches it, so only the hand's own overlap can fail at once.
  SimObject far = testing::box_object({0.02, 0.02, 0.02});
  far.convex_pieces[0].vertices.col(0).array() += 5.0;
  const SimScene scene = SimScene::build(hand, far, Protocol::strict());
  std::set<std::pair<std::string, std::string>> excluded(scene.excluded_pairs().begin(),
                                                         scene.excluded_pairs().end());
  // A seeded random pose of the fingers whose links overlap by more than 1.3 cm (a point can lie no deeper
  // in a hull than its inradius: about 1 cm for a finger link, more for the palm).
  Random random(7);
  const Eigen::VectorXd lower = hand.independent_lower(), upper = hand.independent_upper();
  Eigen::VectorXd crossed;
  double overlap = 0.0;
  for (int attempt = 0; attempt < 2000 && crossed.size() == 0; ++attempt) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(hand.num_independent());
    for (int k = HandModel::kNumVirtual; k < q.size(); ++k) q[k] = random.uniform(lower[k], upper[k]);
    const Eigen::VectorXd q_full = hand.full_from_independent(q);
    overlap = deepest_cloud_point_in_other_links(hand, collision, excluded, q_full);
    if (overlap > 0.013) crossed = q_full;
  }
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

}  // namespace
}  // namespace dexsynth
