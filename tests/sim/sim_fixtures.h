#pragma once
// Objects and grasps with answers known in advance, for the simulation tests.

#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

#include "dexsynth/geometry/shape.h"
#include "dexsynth/kinematics/hand_model.h"
#include "dexsynth/sim/closing.h"
#include "dexsynth/sim/grasp_controller.h"
#include "dexsynth/sim/scene.h"
#include "dexsynth/sim/sim_object.h"

namespace dexsynth::testing {

/// A box object centred at the origin.
inline SimObject box_object(const Eigen::Vector3d& size) {
  SimObject object;
  object.name = "box";
  object.convex_pieces.push_back(Shape::box(size).tessellate());
  return object;
}

/// A cylinder of `radius` and `length` centred at the origin with its axis along world y.
inline SimObject cylinder_object_along_y(double radius, double length) {
  SimObject object;
  object.name = "cylinder";
  TriangleMesh mesh = Shape::cylinder(radius, length).tessellate(64);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  for (int i = 0; i < mesh.num_vertices(); ++i)
    mesh.vertices.row(i) = (R * mesh.vertices.row(i).transpose()).transpose();
  object.convex_pieces.push_back(mesh);
  return object;
}

/// The demo hand, open: fingers straight back at their lower limits, thumb opened, base placed so that
/// the point p_HC of the hand frame is at the world origin (the object centre).
inline Eigen::VectorXd demo_open_configuration(const HandModel& hand, const Eigen::Vector3d& p_HC) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(hand.num_independent());
  q.head<3>() = -p_HC;
  auto set = [&](const char* name, double value) {
    for (int k = HandModel::kNumVirtual; k < hand.num_independent(); ++k)
      if (hand.link(hand.independent_joint_link(k)).joint.name == name) q[k] = value;
  };
  set("index_mcp", -0.2);
  set("middle_mcp", -0.2);
  set("thumb_mcp", -0.3);
  return hand.full_from_independent(q);
}

/// Where the demo hand's enclosing grasps put the object: against the palm's front face (x = 0.015 in
/// the hand frame) with a 1.5 mm gap, its bottom 1.5 mm above the straight thumb's top (z = -0.025).
/// `half_x` and `half_z` are the object's half extents along the hand's x and z.
inline Eigen::Vector3d demo_object_centre(double half_x, double half_z) {
  return Eigen::Vector3d(0.015 + 0.0015 + half_x, 0.0, -0.025 + 0.0015 + half_z);
}

/// A firm enclosing grasp of `object` by the demo hand: the object placed analytically against the palm
/// and above the thumb (demo_object_centre), then every closing joint turned until its link touches.
inline Eigen::VectorXd demo_enclosing_grasp(const SimScene& scene, const Eigen::Vector3d& p_HC) {
  const HandModel& hand = scene.hand();
  const Eigen::VectorXd q_open = demo_open_configuration(hand, p_HC);
  const ClosingAnalysis closing = derive_closing_directions(hand, q_open, Eigen::Vector3d::Zero());
  ClosingOptions options;
  options.step = 0.005;
  return close_until_contact(scene, q_open, closing.direction, options);
}

}  // namespace dexsynth::testing
