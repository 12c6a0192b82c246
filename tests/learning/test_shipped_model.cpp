// The model shipped in models/dro_leap_small.pt (docs/LEARNING.md, "The shipped model"), trained by
// `dro train` on a LEAP Hand dataset that the pipeline built. On objects it never saw, the hand poses that
// dro's recovery finds in its matrices must be grasps in the making, judged by the object's exact signed
// distance rather than by anything the network computes: the hand reaches the surface without sinking far
// into it.
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <numeric>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "dexsynth/dataset/object_set.h"
#include "dexsynth/dataset/synthesis_table.h"
#include "dexsynth/dro/refine.h"
#include "dexsynth/learning/inference.h"
#include "dexsynth/solver/synthesis.h"
#include "test_support.h"

namespace dexsynth::learning {
namespace {

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

// The hand's cloud against the object's exact signed distance: the smallest gap (0 when touching or
// inside) and the deepest point inside (>= 0).
struct Contact {
  double gap = 0.0, depth = 0.0;
  int fingers = 0;  ///< distal finger links with a cloud point within 1 cm of the surface
};
Contact measure(const HandModel& hand, const ObjectModel& object, const Eigen::VectorXd& q_full) {
  Eigen::VectorXd distance;
  object.signed_distances(dro::robot_points(hand, q_full), distance);
  Contact contact{std::max(0.0, distance.minCoeff()), std::max(0.0, -distance.minCoeff())};
  for (const FingerTip& tip : hand.finger_tips()) {
    double nearest = INFINITY;
    for (int i = 0; i < hand.point_cloud().size(); ++i)
      if (hand.point_cloud().link[i] == tip.finger_link) nearest = std::min(nearest, std::abs(distance[i]));
    contact.fingers += nearest < 0.01;
  }
  return contact;
}

TEST(ShippedModel, RecoversLeapPosesThatReachUnseenObjects) {
  const std::filesystem::path model_file =
      std::filesystem::path(DEXSYNTH_SOURCE_DIR) / "models" / "dro_leap_small.pt";
  const std::filesystem::path leap =
      testing::shared_assets() / "hands" / "leap_hand" / "leap_hand_right.urdf";
  const NetworkStarts starts(model_file, leap);
  const HandModel hand = HandModel::from_urdf(leap);  // the default cloud, not the network's
  const std::set<std::string> unseen(starts.info().validate_objects.begin(),
                                     starts.info().validate_objects.end());
  std::vector<ObjectSource> objects;
  for (const ObjectSource& object :
       resolve_objects(std::vector<std::string>{(testing::shared_assets() / "objects").string(), "builtin"}))
    if (unseen.count(object.name)) objects.push_back(object);
  ASSERT_GE(objects.size(), 6u) << "the model's unseen objects are the shared assets' and built-in ones";

  constexpr int kGrasps = 8;
  std::vector<double> gap, depth, badness, control, fingers, control_fingers;
  for (const ObjectSource& source : objects) {
    ObjectOptions options;
    options.build_grid = false;  // the exact distance is what judges
    const ObjectModel object = load_object_model(source.source, options);
    const std::vector<Eigen::VectorXd> q = starts(object, 1, 0, kGrasps);
    ASSERT_EQ(q.size(), static_cast<size_t>(kGrasps));
    std::vector<double> object_gap, object_depth;
    const Eigen::Vector3d p_WCm = object.mass_properties().center_of_mass;
    Random random(3);
    for (const Eigen::VectorXd& q_full : q) {
      ASSERT_TRUE(q_full.allFinite());
      const Contact contact = measure(hand, object, q_full);
      object_gap.push_back(contact.gap);
      object_depth.push_back(contact.depth);
      // The control: the same pose turned about the centre of mass at random, so that it keeps its distance
      // from the object but not its placement.
      const Eigen::VectorXd q = hand.independent_from_full(q_full);
      Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
      X_WB.translation() = q.head<3>();
      X_WB.linear() = (Eigen::AngleAxisd(q[3], Eigen::Vector3d::UnitX()) *
                       Eigen::AngleAxisd(q[4], Eigen::Vector3d::UnitY()) *
                       Eigen::AngleAxisd(q[5], Eigen::Vector3d::UnitZ()))
                          .toRotationMatrix();
      const Eigen::Matrix3d R_turn =
          Eigen::AngleAxisd(2 * M_PI * random.uniform(), random.unit_vector()).toRotationMatrix();
      X_WB.translation() = p_WCm + R_turn * (X_WB.translation() - p_WCm);
      X_WB.linear() = R_turn * X_WB.linear();
      const Contact turned = measure(hand, object, hand.full_from_independent(with_base_pose(hand, X_WB, q)));
      control.push_back(turned.gap + turned.depth);
      badness.push_back(contact.gap + contact.depth);
      fingers.push_back(contact.fingers);
      control_fingers.push_back(turned.fingers);
    }
    std::cout << source.name << ": median gap " << 1000 * median(object_gap) << " mm, depth "
              << 1000 * median(object_depth) << " mm\n";
    gap.insert(gap.end(), object_gap.begin(), object_gap.end());
    depth.insert(depth.end(), object_depth.begin(), object_depth.end());
  }
  std::cout << "all: median gap " << 1000 * median(gap) << " mm, depth " << 1000 * median(depth)
            << " mm; gap + depth " << 1000 * median(badness) << " mm, turned at random "
            << 1000 * median(control) << " mm; distal links touching: mean "
            << std::accumulate(fingers.begin(), fingers.end(), 0.0) / fingers.size() << ", turned at random "
            << std::accumulate(control_fingers.begin(), control_fingers.end(), 0.0) / fingers.size() << "\n";
  // The hand reaches the object (an untrained network's ~0.5 m distances put it tens of cm away; the model
  // of step 400 left 4 to 12 cm) and sinks in no more than 2 cm. The control is printed, not asserted:
  // this model is not yet better than chance at where on the object its fingers land (docs/LEARNING.md).
  EXPECT_LE(median(gap), 0.005);
  EXPECT_LE(median(depth), 0.02);
}

}  // namespace
}  // namespace dexsynth::learning
