// The grasp controller: q_outer / q_inner against the seed's formulas, and the derived closing rule
// cross-checked against the paper's hand-written rules (Allegro, ShadowHand, Barrett, LEAP) on shared
// grasps made by place_and_close around a ContactDB sphere at seeded orientations.

#include <iomanip>
#include <iostream>
#include <map>

#include <gtest/gtest.h>

#include "dexsynth/core/random.h"
#include "dexsynth/sim/closing.h"
#include "dexsynth/sim/grasp_controller.h"
#include "sim_fixtures.h"
#include "test_support.h"

namespace dexsynth {
namespace {

TEST(GraspController, TargetsFollowTheSeedFormulas) {
  const HandModel hand = HandModel::from_urdf(testing::demo_hand_urdf());
  Eigen::VectorXd q = hand.canonical_full_configuration();
  q.head<3>() << 0.1, -0.2, 0.3;
  ClosingDirections direction = ClosingDirections::Zero(hand.num_independent());
  const int index_mcp = 6, index_pip = 7, thumb_rotation = 10;
  direction[index_mcp] = 1;
  direction[index_pip] = -1;
  const ControllerTargets t = controller_targets(hand, q, direction, 0.25, 0.15);
  const Eigen::VectorXd lo = hand.independent_lower(), hi = hand.independent_upper();
  const Eigen::VectorXd qi = hand.independent_from_full(q);
  const Eigen::VectorXd outer = hand.independent_from_full(t.q_outer),
                        inner = hand.independent_from_full(t.q_inner);
  EXPECT_NEAR(outer[index_mcp], qi[index_mcp] + 0.25 * (lo[index_mcp] - qi[index_mcp]), 1e-15);
  EXPECT_NEAR(inner[index_mcp], qi[index_mcp] + 0.15 * (hi[index_mcp] - qi[index_mcp]), 1e-15);
  EXPECT_NEAR(outer[index_pip], qi[index_pip] + 0.25 * (hi[index_pip] - qi[index_pip]), 1e-15);
  EXPECT_NEAR(inner[index_pip], qi[index_pip] + 0.15 * (lo[index_pip] - qi[index_pip]), 1e-15);
  EXPECT_EQ(outer[thumb_rotation], qi[thumb_rotation]);
  EXPECT_TRUE(t.q_outer.head<6>() == q.head<6>());  // virtual joints stay
  // The mimic follower (index_dip = 0.8 index_pip) follows its leader's target.
  EXPECT_NEAR(t.q_inner[8], 0.8 * inner[index_pip], 1e-15);
}

TEST(GraspController, DemoHandFingersCloseTowardsAnObjectInFront) {
  const HandModel hand = HandModel::from_urdf(testing::demo_hand_urdf());
  const Eigen::VectorXd q = testing::demo_open_configuration(hand, testing::demo_object_centre(0.02, 0.02));
  const ClosingAnalysis a = derive_closing_directions(hand, q, Eigen::Vector3d::Zero());
  for (const char* name : {"index_mcp", "index_pip", "middle_mcp", "middle_pip", "thumb_mcp", "thumb_ip"}) {
    int k = -1;
    for (int i = 0; i < hand.num_independent(); ++i)
      if (hand.independent_joint_names()[i] == name) k = i;
    ASSERT_GE(k, 0);
    EXPECT_EQ(a.direction[k], 1) << name << " score " << a.score[k];
  }
  EXPECT_EQ(a.direction[10], 0) << "thumb_rotation moves sideways, score " << a.score[10];
  ControllerOptions options;
  options.overrides["thumb_rotation"] = -1;
  EXPECT_EQ(derive_closing_directions(hand, q, Eigen::Vector3d::Zero(), options).direction[10], -1);
}

struct Agreement {
  int both_move = 0, same_sign = 0;  // joints the paper moves and the derived rule moves
  int paper_moves_auto_holds = 0;    // joints the paper moves, the derived rule holds
  int paper_excludes = 0,
      auto_holds_too = 0;  // joints the paper excludes; of those, held by the derived rule
  double sign_agreement() const { return both_move ? static_cast<double>(same_sign) / both_move : 0.0; }
};

TEST(GraspController, DerivedRuleAgreesWithThePapersRules) {
  const auto hands = testing::shared_hand_urdfs();
  const std::vector<std::pair<std::string, std::string>> kinds = {{"allegro_left", "allegro"},
                                                                  {"allegro_right", "allegro"},
                                                                  {"shadow_right", "shadow"},
                                                                  {"barrett", "barrett"},
                                                                  {"leap_right", "leap"}};
  const SimObject sphere = load_sim_object(testing::shared_assets() / "objects/contactdb/spheremedium");
  std::cout << "hand            grasps  joint-evals  sign agreement   paper moves/derived holds   paper "
               "excludes/derived holds too\n";
  for (const auto& [label, kind] : kinds) {
    std::filesystem::path urdf;
    for (const auto& [name, path] : hands)
      if (name == label) urdf = path;
    const HandModel hand = HandModel::from_urdf(urdf);
    const auto rule = paper_rule(kind, hand);
    ASSERT_TRUE(rule.has_value()) << label;
    const SimScene scene = SimScene::build(hand, sphere, Protocol::paper());
    Random random(2024);
    Agreement a;
    std::map<std::string, int> disagreements;
    const int grasps = 8;
    for (int g = 0; g < grasps; ++g) {
      const Eigen::Vector3d angles(random.uniform(-3.1, 3.1), random.uniform(-1.5, 1.5),
                                   random.uniform(-3.1, 3.1));
      const Eigen::VectorXd q = place_and_close(scene, hand.canonical_full_configuration(), angles);
      const Eigen::Vector3d centre = scene.object_mass().p_OCm;
      const ClosingDirections derived = derive_closing_directions(hand, q, centre).direction;
      const ClosingDirections paper = paper_closing_directions(hand, *rule, q, centre);
      for (int k = HandModel::kNumVirtual; k < hand.num_independent(); ++k) {
        const std::string& name = hand.link(hand.independent_joint_link(k)).joint.name;
        const bool excluded = !rule->link_direction.count(name);
        if (excluded) {
          ++a.paper_excludes;
          a.auto_holds_too += derived[k] == 0;
        } else if (derived[k] == 0) {
          ++a.paper_moves_auto_holds;
        } else {
          ++a.both_move;
          a.same_sign += derived[k] == paper[k];
          if (derived[k] != paper[k]) ++disagreements[name];
        }
      }
    }
    std::cout << std::left << std::setw(16) << label << std::setw(8) << grasps << std::setw(13)
              << grasps * (hand.num_independent() - HandModel::kNumVirtual) << a.same_sign << "/"
              << a.both_move << " = " << std::fixed << std::setprecision(3) << a.sign_agreement() << "      "
              << a.paper_moves_auto_holds << "                           " << a.auto_holds_too << "/"
              << a.paper_excludes << "\n";
    for (const auto& [name, count] : disagreements)
      std::cout << "    disagree on " << name << " x" << count << "\n";
    EXPECT_GE(a.sign_agreement(), 0.85) << label;
  }
}

}  // namespace
}  // namespace dexsynth
