// The physics success test against answers known in advance: mass properties of a box, the scene's
// kinematics against dexsynth's FK, a free object under the protocol's force (F = m a, Euler steps), an
// open hand far away, firm enclosing grasps of the demo hand, determinism across thread counts, and
// the deep-penetration flag.

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <iostream>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <Eigen/Geometry>

#include "dexsynth/core/error.h"
#include "dexsynth/core/random.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dexsynth/sim/closing.h"
#include "dexsynth/sim/collision.h"
#include "dexsynth/sim/fast_paths.h"
#include "dexsynth/sim/render.h"
#include "dexsynth/sim/validator.h"
#include "sim_fixtures.h"
#include "test_support.h"

namespace dexsynth {
namespace {

std::string describe(const GraspResult& r) {
  std::ostringstream out;
  out << "success " << r.success << " failure '" << r.failure << "' contacts " << r.contacts_after_closing
      << " links " << r.links_in_contact << " penetration " << r.grasp_penetration << "/"
      << r.initial_penetration << " displacement";
  for (double d : r.displacement) out << " " << d;
  out << " rotation";
  for (double d : r.rotation) out << " " << d;
  for (const auto& w : r.warnings) out << " [" << w << "]";
  return out.str();
}

TEST(MassProperties, BoxMatchesClosedForm) {
  const Eigen::Vector3d size(0.04, 0.06, 0.1);
  SimObject box = testing::box_object(size);
  for (int i = 0; i < box.convex_pieces[0].num_vertices(); ++i)
    box.convex_pieces[0].vertices.row(i) += Eigen::RowVector3d(0.3, -0.2, 0.1);
  const SimMassProperties props = compute_mass_properties(box.convex_pieces, 500.0);
  const double volume = size.prod(), mass = 500.0 * volume;
  EXPECT_NEAR(props.volume, volume, 1e-15);
  EXPECT_NEAR(props.mass, mass, 1e-12);
  EXPECT_NEAR((props.p_OCm - Eigen::Vector3d(0.3, -0.2, 0.1)).norm(), 0.0, 1e-12);
  const Eigen::Vector3d s2 = size.cwiseProduct(size);
  const Eigen::Vector3d diagonal(mass / 12 * (s2.y() + s2.z()), mass / 12 * (s2.x() + s2.z()),
                                 mass / 12 * (s2.x() + s2.y()));
  EXPECT_NEAR((props.I_Cm - Eigen::Matrix3d(diagonal.asDiagonal())).norm(), 0.0, 1e-12 * diagonal.norm());

  const SimMassProperties heavy = compute_mass_properties(box.convex_pieces, 500.0, 0.1);
  EXPECT_DOUBLE_EQ(heavy.mass, 0.1);
  EXPECT_NEAR(heavy.I_Cm(0, 0), 0.1 / 12 * (s2.y() + s2.z()), 1e-14);

  SimObject open = box;
  open.convex_pieces[0].faces.conservativeResize(open.convex_pieces[0].num_faces() - 2, 3);
  EXPECT_NO_THROW(compute_mass_properties(open.convex_pieces, 500.0));  // leaks volume but stays positive
  SimObject empty;
  EXPECT_THROW(compute_mass_properties(empty.convex_pieces, 500.0), InputError);
}

TEST(MassProperties, CylinderApproachesClosedForm) {
  const SimObject cylinder = testing::cylinder_object_along_y(0.03, 0.1);
  const SimMassProperties props = compute_mass_properties(cylinder.convex_pieces, 1000.0);
  const double volume = std::numbers::pi * 0.03 * 0.03 * 0.1;
  EXPECT_NEAR(props.volume / volume, 1.0, 0.005);  // 64-gon inscribed in the circle
  EXPECT_NEAR(props.I_Cm(1, 1) / (0.5 * props.mass * 0.03 * 0.03), 1.0, 0.01);
}

TEST(Protocol, PresetsCarryTheIssuesConstants) {
  const Protocol paper = Protocol::paper();
  EXPECT_EQ(paper.gravity, (std::array<double, 3>{0, 0, 0}));
  EXPECT_DOUBLE_EQ(paper.timestep * paper.substeps, 0.01);
  EXPECT_EQ(paper.substeps, 2);
  EXPECT_DOUBLE_EQ(paper.finger_stiffness, 1000.0);
  EXPECT_DOUBLE_EQ(paper.finger_damping, 200.0);
  EXPECT_DOUBLE_EQ(paper.base_stiffness, 1000.0);
  EXPECT_DOUBLE_EQ(paper.friction, 3.0);
  EXPECT_DOUBLE_EQ(paper.density, 500.0);
  EXPECT_DOUBLE_EQ(paper.closing_time, 1.0);
  EXPECT_DOUBLE_EQ(paper.force_acceleration, 0.5);
  EXPECT_DOUBLE_EQ(paper.force_time, 1.0);
  EXPECT_DOUBLE_EQ(paper.max_displacement, 0.02);
  EXPECT_DOUBLE_EQ(paper.max_filter_distance, 0.05);
  ASSERT_EQ(paper.directions.size(), 6u);
  EXPECT_EQ(paper.directions[0], (std::array<double, 3>{1, 0, 0}));
  EXPECT_EQ(paper.directions[3], (std::array<double, 3>{-1, 0, 0}));

  const Protocol strict = Protocol::strict();
  EXPECT_DOUBLE_EQ(strict.friction, 0.6);
  EXPECT_DOUBLE_EQ(strict.torsional_friction, 0.02);
  EXPECT_EQ(strict.cone, "elliptic");
  EXPECT_EQ(strict.condim, 4);
  EXPECT_EQ(strict.noslip_iterations, 2);
  EXPECT_DOUBLE_EQ(strict.impratio, 10.0);
  EXPECT_DOUBLE_EQ(strict.force_acceleration, 10.0);
  EXPECT_DOUBLE_EQ(strict.force_time, 2.0);
  EXPECT_DOUBLE_EQ(strict.max_displacement, 0.05);
  EXPECT_TRUE(strict.grasp_closing_poses);
  EXPECT_FALSE(Protocol::paper().grasp_closing_poses);
  EXPECT_NEAR(strict.max_rotation, 15.0 * std::numbers::pi / 180.0, 1e-15);
  EXPECT_DOUBLE_EQ(strict.max_initial_penetration, 0.01);
  EXPECT_EQ(strict.schedule, ForceSchedule::kFreshReset);

  for (const std::string& name : Protocol::preset_names()) {
    const std::string json = Protocol::preset(name).to_json();
    for (const char* key :
         {"timestep", "friction", "finger_stiffness", "directions", "max_displacement", "density"})
      EXPECT_NE(json.find(std::string("\"") + key + "\""), std::string::npos) << name << " lacks " << key;
  }
  EXPECT_THROW(Protocol::preset("lenient"), InputError);
}

class DemoHandSim : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { hand_ = new HandModel(HandModel::from_urdf(testing::demo_hand_urdf())); }
  static void TearDownTestSuite() { delete hand_; }
  static HandModel* hand_;
};
HandModel* DemoHandSim::hand_ = nullptr;

TEST(Protocol, ValidateNamesTheFieldAndTheValue) {
  const auto message = [](const std::function<void(Protocol&)>& change) {
    Protocol protocol = Protocol::paper();
    change(protocol);
    try {
      protocol.validate();
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  const std::string timestep = message([](Protocol& p) { p.timestep = -0.01; });
  EXPECT_NE(timestep.find("timestep"), std::string::npos) << timestep;
  EXPECT_NE(timestep.find("-0.01"), std::string::npos) << timestep;
  const std::string cone = message([](Protocol& p) { p.cone = "round"; });
  EXPECT_NE(cone.find("'round'"), std::string::npos) << cone;
  const std::string inner = message([](Protocol& p) { p.inner_fraction = 1.5; });
  EXPECT_NE(inner.find("inner_fraction"), std::string::npos) << inner;
  EXPECT_NE(inner.find("1.5"), std::string::npos) << inner;
  const std::string damping = message([](Protocol& p) { p.finger_damping = -2; });
  EXPECT_NE(damping.find("finger_damping must not be negative, got -2"), std::string::npos) << damping;
  EXPECT_EQ(message([](Protocol&) {}), "no error");
}

TEST_F(DemoHandSim, SceneKinematicsMatchDexsynthFk) {
  const SimScene scene = SimScene::build(*hand_, testing::box_object({0.04, 0.04, 0.04}), Protocol::paper());
  const mjModel* m = scene.model();
  EXPECT_EQ(m->nu, hand_->num_full());  // every joint, virtual ones included, has an actuator
  mjData* d = mj_makeData(m);
  HandData data(*hand_);
  Random random(7);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q(hand_->num_independent());
    for (int k = 0; k < q.size(); ++k) {
      const double lo = std::max(-3.0, hand_->independent_lower()[k]),
                   hi = std::min(3.0, hand_->independent_upper()[k]);
      q[k] = random.uniform(lo, hi);
    }
    for (int k = 0; k < 3; ++k) q[k] = random.uniform(-0.3, 0.3);
    const Eigen::VectorXd q_full = hand_->full_from_independent(q);
    forward_kinematics(*hand_, data, q_full);
    mj_resetData(m, d);
    for (int i = 0; i < q_full.size(); ++i) d->qpos[scene.qpos_address(i)] = q_full[i];
    mj_kinematics(m, d);
    for (int link = 0; link < hand_->num_links(); ++link) {
      const int body = scene.body_of_link(link);
      if (body < 0) continue;
      const Eigen::Vector3d p(d->xpos[3 * body], d->xpos[3 * body + 1], d->xpos[3 * body + 2]);
      const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R(d->xmat + 9 * body);
      EXPECT_LT((p - data.X_WL[link].translation()).norm(), 1e-12) << hand_->link(link).name;
      EXPECT_LT((R - data.X_WL[link].linear()).norm(), 1e-12) << hand_->link(link).name;
    }
  }
  mj_deleteData(d);
}

TEST_F(DemoHandSim, ObjectMassAndForceFollowNewton) {
  const Eigen::Vector3d size(0.04, 0.05, 0.06);
  const SimScene scene = SimScene::build(*hand_, testing::box_object(size), Protocol::paper());
  const double mass = 500.0 * size.prod();
  EXPECT_NEAR(scene.model()->body_mass[scene.object_body()], mass, 1e-12);
  EXPECT_NEAR(scene.object_mass().mass, mass, 1e-12);

  // The hand 1 m away: the object flies free. Semi-implicit Euler from rest under a: after n steps of h,
  // x = a h^2 n (n + 1) / 2, v = a h n.
  Eigen::VectorXd q = Eigen::VectorXd::Zero(hand_->num_full());
  q[0] = 1.0;
  SimData data(scene);
  const GraspResult r = validate_grasp(scene, data, q);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failure, "moved");
  EXPECT_EQ(r.contacts_after_closing, 0);
  const double a = 0.5, h = 0.005;
  const int n = 200;
  const double x1 = a * h * h * n * (n + 1) / 2;  // +x phase
  EXPECT_NEAR(r.displacement[0], x1, 1e-9) << describe(r);
  // After +x then +y: x = x1 + v1 T, y = x1.
  const double v1 = a * h * n, T = 1.0;
  EXPECT_NEAR(r.displacement[1], std::hypot(x1 + v1 * T, x1), 1e-9);
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_FALSE(r.diverged);

  // A 1 N push for 0.1 s straight through MuJoCo: a = F / m.
  mjData* d = data.get();
  mj_resetData(scene.model(), d);
  for (int i = 0; i < hand_->num_full(); ++i) d->qpos[scene.qpos_address(i)] = q[i];
  d->ctrl[scene.actuator(0)] = 1.0;
  d->xfrc_applied[6 * scene.object_body() + 2] = 1.0;
  for (int i = 0; i < 20; ++i) mj_step(scene.model(), d);
  EXPECT_NEAR(d->qvel[scene.object_dof() + 2], 1.0 / mass * 20 * h, 1e-9);
}

TEST_F(DemoHandSim, OpenHandFarFromTheObjectFails) {
  const SimScene scene = SimScene::build(*hand_, testing::box_object({0.04, 0.04, 0.04}), Protocol::paper());
  const Eigen::VectorXd q = testing::demo_open_configuration(*hand_, Eigen::Vector3d(0.25, 0.0, 0.0));
  SimData data(scene);
  const GraspResult r = validate_grasp(scene, data, q);
  EXPECT_FALSE(r.success) << describe(r);
  EXPECT_FALSE(r.filter_success);
  EXPECT_EQ(r.contacts_after_closing, 0);
  EXPECT_GT(r.displacement.back(), 0.5);
  const SimScene strict =
      SimScene::build(*hand_, testing::box_object({0.04, 0.04, 0.04}), Protocol::strict());
  SimData strict_data(strict);
  const GraspResult s = validate_grasp(strict, strict_data, q);
  EXPECT_FALSE(s.success) << describe(s);
}

struct EnclosedObject {
  const char* label;
  SimObject object;
  Eigen::Vector3d p_HC;
};

std::vector<EnclosedObject> enclosed_objects() {
  return {
      {"box", testing::box_object({0.04, 0.07, 0.04}), testing::demo_object_centre(0.02, 0.02)},
      {"cylinder", testing::cylinder_object_along_y(0.022, 0.07), testing::demo_object_centre(0.022, 0.022)}};
}

TEST_F(DemoHandSim, FirmEnclosingGraspsSucceedUnderPaper) {
  for (const EnclosedObject& item : enclosed_objects()) {
    const SimScene scene = SimScene::build(*hand_, item.object, Protocol::paper());
    const Eigen::VectorXd q = testing::demo_enclosing_grasp(scene, item.p_HC);
    SimData data(scene);
    const GraspResult r = validate_grasp(scene, data, q);
    std::cout << item.label << " grasp q: " << q.transpose() << "\n  " << describe(r) << "\n";
    EXPECT_TRUE(r.success) << item.label << ": " << describe(r);
    EXPECT_TRUE(r.filter_success) << item.label;
    EXPECT_LT(r.grasp_penetration, 0.002) << item.label;
    EXPECT_GE(r.links_in_contact, 3) << item.label;
    EXPECT_LT(r.displacement.back(), 0.005) << item.label;
    // The final q, re-expressed in the object's frame, still holds the object where it was.
    EXPECT_LT((r.q_final.head<3>() - q.head<3>()).norm(), 0.01) << item.label;
  }
}

// The demo hand's enclosing grasp of `item` in `scene`, and closing poses that keep its fingers open
// (pre-grasp = squeeze = the open hand at the grasp's base pose), which never close on the object.
struct OpenPosedGrasp {
  Eigen::VectorXd q, q_open;
  ControllerTargets open_poses;
};
OpenPosedGrasp open_posed_grasp(const SimScene& scene, const EnclosedObject& item) {
  OpenPosedGrasp grasp;
  grasp.q = testing::demo_enclosing_grasp(scene, item.p_HC);
  grasp.q_open = testing::demo_open_configuration(scene.hand(), item.p_HC);
  grasp.q_open.head<6>() = grasp.q.head<6>();
  grasp.open_poses = {grasp.q_open, grasp.q_open};
  return grasp;
}

// A grasp's own closing poses drive the strict controller and are ignored by the paper's. Poses that keep
// the fingers open (pre-grasp = squeeze = the open hand) never close on the object: it falls out under
// strict; the controller's own q_outer / q_inner would have closed the hand.
TEST_F(DemoHandSim, GraspClosingPosesDriveStrictOnly) {
  const EnclosedObject item = enclosed_objects()[0];
  const SimScene paper = SimScene::build(*hand_, item.object, Protocol::paper());
  const auto [q, q_open, open_poses] = open_posed_grasp(paper, item);
  SimData paper_data(paper);
  const GraspResult paper_plain = validate_grasp(paper, paper_data, q);
  const GraspResult paper_posed = validate_grasp(paper, paper_data, q, {}, &open_poses);
  EXPECT_EQ(paper_posed.q_outer, paper_plain.q_outer);
  EXPECT_EQ(paper_posed.displacement, paper_plain.displacement);  // bitwise: the poses are not read

  const SimScene strict = SimScene::build(*hand_, item.object, Protocol::strict());
  SimData strict_data(strict);
  const GraspResult strict_plain = validate_grasp(strict, strict_data, q);
  const GraspResult strict_posed = validate_grasp(strict, strict_data, q, {}, &open_poses);
  EXPECT_EQ(strict_posed.q_outer, q_open);
  EXPECT_EQ(strict_posed.q_inner, q_open);
  EXPECT_NE(strict_plain.q_inner, q_open);
  EXPECT_FALSE(strict_posed.success) << describe(strict_posed);
  EXPECT_EQ(strict_posed.failure, "moved") << describe(strict_posed);
  EXPECT_GT(strict_plain.links_in_contact, strict_posed.links_in_contact) << describe(strict_plain);

  // A pose with another base pose than the grasp's is refused, naming it.
  Eigen::VectorXd moved = q_open;
  moved[0] += 0.01;
  const ControllerTargets bad{moved, q_open};
  EXPECT_THROW(validate_grasp(strict, strict_data, q, {}, &bad), InputError);
}

// The closing alone (ValidateOptions::closing_only, what synthesis's retries run) ends where the whole test's
// closing ends: the same closing columns bit for bit, under both protocols, and no verdict; a hand 25 cm
// away leaves the object exactly where it started.
TEST_F(DemoHandSim, TheClosingAloneEndsWhereTheWholeTestsClosingEnds) {
  ValidateOptions closing_only;
  closing_only.closing_only = true;
  for (const Protocol& protocol : {Protocol::paper(), Protocol::strict()})
    for (const EnclosedObject& item : enclosed_objects()) {
      const SimScene scene = SimScene::build(*hand_, item.object, protocol);
      SimData data(scene);
      const Eigen::VectorXd q = testing::demo_enclosing_grasp(scene, item.p_HC);
      const GraspResult whole = validate_grasp(scene, data, q);
      const GraspResult closed = validate_grasp(scene, data, q, closing_only);
      const std::string label = protocol.name + " " + item.label;
      EXPECT_TRUE(whole.success) << label << ": " << describe(whole);
      EXPECT_EQ(closed.closing_displacement, whole.closing_displacement) << label;
      EXPECT_EQ(closed.closing_rotation, whole.closing_rotation) << label;
      EXPECT_EQ(closed.contacts_after_closing, whole.contacts_after_closing) << label;
      EXPECT_GT(closed.contacts_after_closing, 0) << label;
      EXPECT_FALSE(closed.success) << label;
      EXPECT_FALSE(closed.filter_success) << label;
      EXPECT_EQ(closed.failure, "") << label;
      for (double d : closed.displacement) EXPECT_TRUE(std::isnan(d)) << label << ": a force was applied";
      const GraspResult far = validate_grasp(
          scene, data, testing::demo_open_configuration(*hand_, Eigen::Vector3d(0.25, 0.0, 0.0)),
          closing_only);
      EXPECT_EQ(far.closing_displacement, 0.0) << label;
      EXPECT_EQ(far.closing_rotation, 0.0) << label;
    }
}

// The picture after the test shows the test `validate` runs: with the grasp's own closing poses, the
// result render_grasp returns is validate_grasp's with the same poses, bit for bit, and without them the
// controller's (the open poses above let the object fall out; without them the hand closes on it).
TEST_F(DemoHandSim, RenderingAfterTheTestRunsTheGraspsOwnClosingPoses) {
  if (!rendering_available()) GTEST_SKIP() << "built without rendering";
  const EnclosedObject item = enclosed_objects()[0];
  const SimScene strict = SimScene::build(*hand_, item.object, Protocol::strict());
  const auto [q, q_open, open_poses] = open_posed_grasp(strict, item);
  SimData data(strict);
  const GraspResult validated_posed = validate_grasp(strict, data, q, {}, &open_poses);
  const GraspResult validated_plain = validate_grasp(strict, data, q);
  RenderOptions options;
  options.view_width = options.view_height = 16;
  options.views = {{150.0, -25.0}};
  options.after = true;
  GraspResult rendered_posed, rendered_plain;
  render_grasp(*hand_, item.object, Protocol::strict(), q, options, &rendered_posed, &open_poses);
  render_grasp(*hand_, item.object, Protocol::strict(), q, options, &rendered_plain);
  // Bitwise, NaN (a direction strict did not reach) equal to NaN.
  const auto same = [](const std::vector<double>& a, const std::vector<double>& b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](double x, double y) {
             return x == y || (std::isnan(x) && std::isnan(y));
           });
  };
  EXPECT_EQ(rendered_posed.success, validated_posed.success);
  EXPECT_TRUE(same(rendered_posed.displacement, validated_posed.displacement));
  EXPECT_EQ(rendered_posed.q_inner, q_open);
  EXPECT_TRUE(same(rendered_plain.displacement, validated_plain.displacement));
  EXPECT_NE(rendered_plain.success, rendered_posed.success) << describe(rendered_plain);
}

TEST_F(DemoHandSim, BatchesAreDeterministicWhateverTheThreadCount) {
  const EnclosedObject item = enclosed_objects()[1];
  const SimScene scene = SimScene::build(*hand_, item.object, Protocol::paper());
  const Eigen::VectorXd q = testing::demo_enclosing_grasp(scene, item.p_HC);
  Random random(11);
  Eigen::MatrixXd Q(6, q.size());
  for (int i = 0; i < Q.rows(); ++i) {
    Q.row(i) = q.transpose();
    for (int k = 0; k < 3; ++k) Q(i, k) += random.uniform(-0.01, 0.01);
  }
  const std::vector<GraspResult> one = validate_batch(scene, Q, {}, 1);
  const std::vector<GraspResult> two = validate_batch(scene, Q, {}, 2);
  const std::vector<GraspResult> again = validate_batch(scene, Q, {}, 2);
  for (int i = 0; i < Q.rows(); ++i) {
    for (const auto* other : {&two[i], &again[i]}) {
      EXPECT_EQ(one[i].success, other->success);
      EXPECT_EQ(one[i].displacement, other->displacement);  // bitwise
      EXPECT_EQ(one[i].rotation, other->rotation);
      EXPECT_TRUE((one[i].q_final.array() == other->q_final.array()).all());
      EXPECT_EQ(one[i].contacts_after_closing, other->contacts_after_closing);
    }
  }
}

// The paper's protocol has no penetration gate (its test would pass a palm sunk into the object): the
// grasp is flagged. The strict protocol fails it at once.
TEST_F(DemoHandSim, DeepInitialPenetrationIsFlaggedAndFailsStrict) {
  const EnclosedObject item = enclosed_objects()[0];
  for (const Protocol& protocol : {Protocol::paper(), Protocol::strict()}) {
    const SimScene scene = SimScene::build(*hand_, item.object, protocol);
    Eigen::VectorXd q = testing::demo_enclosing_grasp(scene, item.p_HC);
    q[0] += 0.025;  // the palm 2.5 cm into the box
    SimData data(scene);
    const GraspResult r = validate_grasp(scene, data, q);
    EXPECT_TRUE(r.penetration_flagged) << protocol.name << ": " << describe(r);
    EXPECT_GT(r.grasp_penetration, 0.015) << protocol.name;
    if (protocol.name == "strict") {
      EXPECT_FALSE(r.success) << describe(r);
      EXPECT_EQ(r.failure, "penetration");
    }
  }
}

// The depth the strict test reads before closing, in closed form: the open demo hand's palm (its front face
// at x = 0.015 in the hand frame, 9 x 10 cm) pushed d into the face of a 4 x 6 x 4 cm box, whose face it
// covers, with the fingers above and the thumb below the box: the depth is d, and a gap reads 0.
TEST_F(DemoHandSim, PenetrationDepthOfThePalmInABoxIsHowFarItWasPushedIn) {
  const Eigen::Vector3d half(0.02, 0.03, 0.02);
  const SimScene scene = SimScene::build(*hand_, testing::box_object(2 * half), Protocol::strict());
  SimData data(scene);
  for (double d : {-0.002, 0.001, 0.003, 0.008}) {
    const Eigen::VectorXd q =
        testing::demo_open_configuration(*hand_, Eigen::Vector3d(0.015 + half.x() - d, 0, 0));
    const PenetrationDepths depths = penetration_depths(scene, data, q);
    EXPECT_NEAR(depths.object, std::max(d, 0.0), 1e-6) << "pushed in " << d;
    EXPECT_EQ(depths.self, 0.0) << "pushed in " << d;
    SimData other(scene);
    EXPECT_EQ(validate_grasp(scene, other, q).grasp_penetration, depths.object) << "pushed in " << d;
  }
}

// Under strict the hand root is welded to its target: pushed with 2 N and 0.2 N m on the root and on the
// palm (four times the protocol's largest load on the object, in all) in six directions, with no object to
// lean on, the root and the palm stay at their poses at the grasp, which dexsynth's FK gives independently of
// MuJoCo. ShadowHand's root link is called "world" (the weld once held MJCF's world body and the hand
// floated) and its wrist joints WRJ2 / WRJ1 lie between the root and the palm (held rigid by the second
// weld).
TEST(StrictHold, EveryHandsRootAndPalmStayAtTheirTargetsUnderLoad) {
  SimObject far = testing::box_object({0.02, 0.02, 0.02});
  far.convex_pieces[0].vertices.col(0).array() += 5.0;
  for (const auto& [label, urdf] : testing::shared_hand_urdfs()) {
    const HandModel hand = HandModel::from_urdf(urdf);
    const SimScene scene = SimScene::build(hand, far, Protocol::strict());
    if (label.rfind("shadow", 0) == 0) {
      ASSERT_GE(scene.palm_link(), 0) << label;
      EXPECT_EQ(hand.link(scene.palm_link()).name, "palm") << label;
    } else {
      EXPECT_EQ(scene.palm_link(), -1) << label;  // no joint carries every finger
    }
    const mjModel* m = scene.model();
    SimData data(scene);
    mjData* d = data.get();
    Eigen::VectorXd q = hand.canonical_full_configuration();
    q.head<6>() << 0.1, -0.2, 0.05, 0.4, -0.7, 1.2;
    HandData fk(hand);
    forward_kinematics(hand, fk, q);
    const int palm = scene.palm_link() >= 0 ? scene.palm_link() : hand.base_link();
    for (int direction = 0; direction < 6; ++direction) {
      mj_resetData(m, d);
      for (int i = 0; i < q.size(); ++i) d->qpos[scene.qpos_address(i)] = q[i];
      for (int i = 0; i < q.size(); ++i)
        if (scene.actuator(i) >= 0) d->ctrl[scene.actuator(i)] = q[i];
      scene.set_hold_targets(d, q);
      for (int link : {hand.base_link(), palm}) {
        mjtNum* wrench = d->xfrc_applied + 6 * scene.body_of_link(link);
        wrench[direction % 3] += direction < 3 ? 2.0 : -2.0;
        wrench[3 + (direction + 1) % 3] += direction < 3 ? 0.2 : -0.2;
      }
      double moved = 0.0, turned = 0.0;
      for (int step = 0; step < 250; ++step) {  // 1 s
        mj_step(m, d);
        for (int link : {hand.base_link(), palm}) {
          const int body = scene.body_of_link(link);
          const Eigen::Vector3d p(d->xpos[3 * body], d->xpos[3 * body + 1], d->xpos[3 * body + 2]);
          const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R(d->xmat + 9 * body);
          moved = std::max(moved, (p - fk.X_WL[link].translation()).norm());
          turned = std::max(turned, Eigen::AngleAxisd(fk.X_WL[link].linear().transpose() * R).angle());
        }
      }
      EXPECT_LT(moved, 1e-3) << label << " direction " << direction;
      if (direction == 0)
        std::cout << label << ": root and palm within " << moved * 1e3 << " mm, "
                  << turned * 180 / std::numbers::pi << " deg\n";
      EXPECT_LT(turned, 0.5 * std::numbers::pi / 180) << label << " direction " << direction;
    }
  }
}

// Every result of two validations of the same grasp, bit for bit (NaN where a direction did not run).
void expect_same_bits(const GraspResult& a, const GraspResult& b) {
  auto same_bits = [](const std::vector<double>& x, const std::vector<double>& y) {
    return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0;
  };
  EXPECT_EQ(a.success, b.success);
  EXPECT_EQ(a.failure, b.failure);
  EXPECT_TRUE(same_bits(a.displacement, b.displacement));
  EXPECT_TRUE(same_bits(a.rotation, b.rotation));
  EXPECT_EQ(a.final_distance, b.final_distance);
  EXPECT_EQ(a.grasp_penetration, b.grasp_penetration);
  EXPECT_EQ(a.initial_penetration, b.initial_penetration);
  EXPECT_TRUE((a.q_final.array() == b.q_final.array()).all());
  EXPECT_EQ(a.contacts_after_closing, b.contacts_after_closing);
  EXPECT_EQ(a.links_in_contact, b.links_in_contact);
  EXPECT_EQ(a.warnings, b.warnings);
}

// Grasps of `hand` around `object` from place_and_close at seeded orientations.
Eigen::MatrixXd placed_grasps(const SimScene& scene, int count, std::uint64_t seed) {
  const HandModel& hand = scene.hand();
  Random random(seed);
  Eigen::MatrixXd Q(count, hand.num_full());
  for (int g = 0; g < Q.rows(); ++g) {
    const Eigen::Vector3d angles(random.uniform(-3.1, 3.1), random.uniform(-1.5, 1.5),
                                 random.uniform(-3.1, 3.1));
    Q.row(g) = place_and_close(scene, hand.canonical_full_configuration(), angles).transpose();
  }
  return Q;
}

// The strict protocol closes once and restores that state for each direction: the same bits as closing
// again from a fresh reset per direction, on held and dropped grasps of a real hand.
TEST(StrictClosingReuse, GivesTheSameBitsAsClosingAgainPerDirection) {
  const HandModel hand =
      HandModel::from_urdf(testing::shared_assets() / "hands/allegro_hand/allegro_hand_left.urdf");
  const SimObject object =
      load_sim_object((testing::shared_assets() / "objects/contactdb/spheremedium").string());
  // These placed grasps curl fingers into each other: without the self-penetration check every direction
  // runs, which is what is compared here.
  Protocol protocol = Protocol::strict();
  protocol.max_self_penetration = -1.0;
  const SimScene scene = SimScene::build(hand, object, protocol);
  const Eigen::MatrixXd Q = placed_grasps(scene, 4, 2024);
  ValidateOptions again, reuse;
  again.reuse_closing = false;
  again.run_all_directions = reuse.run_all_directions = true;
  const std::vector<GraspResult> a = validate_batch(scene, Q, again, 1),
                                 b = validate_batch(scene, Q, reuse, 1);
  int held = 0;
  for (int g = 0; g < Q.rows(); ++g) {
    held += a[g].success;
    expect_same_bits(a[g], b[g]);
    for (double d : a[g].displacement) EXPECT_FALSE(std::isnan(d));  // all six directions ran
  }
  std::cout << held << " of " << Q.rows() << " held\n";
}

// Puts the fast paths back as they were (after the first SimScene::build's decision) when a test that
// switches them ends, so that DEXSYNTH_NO_FASTPATHS=1 holds for the tests after it in the process.
class FastPathsRestored {
 public:
  FastPathsRestored() {
    install_mujoco_handlers();  // what SimScene::build does first: the default decided
    before_ = mujoco_fast_paths();
  }
  ~FastPathsRestored() {
    set_simd_blas(before_.simd_blas);
    set_warm_started_convex_collision(before_.convex_collision);
  }
  FastPathsRestored(const FastPathsRestored&) = delete;
  FastPathsRestored& operator=(const FastPathsRestored&) = delete;

 private:
  MujocoFastPaths before_;
};

bool cpu_has_avx() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx") != 0;
}

// MuJoCo's functions that libdexsynth_sim.so defines again where the fast paths are compiled in.
const std::vector<const char*> kReplacedFunctions = {"mju_addToScl",   "mju_dot",       "mju_sqrMatTD",
                                                     "mj_solveM2",     "mju_mulMatVec", "mju_mulMatTVec",
                                                     "mju_cholFactor", "mju_cholSolve", "mj_deleteModel"};

// The file of the library whose definition of `name` this process uses.
std::string defining_library(const char* name) {
  void* address = dlsym(RTLD_DEFAULT, name);
  Dl_info info{};
  if (!address || !dladdr(address, &info) || !info.dli_fname) return "(not found)";
  return info.dli_fname;
}

// Compiled in (DEXSYNTH_MUJOCO_FASTPATHS), the fast paths must pass the self-check and engage on this
// machine (the AVX linear algebra where the CPU has AVX): a failure, not a skip. Not compiled in, none of
// MuJoCo's functions may be defined outside libmujoco and nothing engages.
TEST(MujocoFastPaths, EngageWhereCompiledInElseAbsent) {
  FastPathsRestored restored;
  const MujocoFastPaths on = set_mujoco_fast_paths(true);
  if (!on.compiled_in) {
    EXPECT_FALSE(on.simd_blas);
    EXPECT_FALSE(on.convex_collision);
    EXPECT_NE(on.reason.find("DEXSYNTH_MUJOCO_FASTPATHS=OFF"), std::string::npos) << on.reason;
    for (const char* name : kReplacedFunctions)
      EXPECT_NE(defining_library(name).find("libmujoco"), std::string::npos)
          << name << " comes from " << defining_library(name);
    return;
  }
  EXPECT_TRUE(on.checked);
  // The self-check's evidence that MuJoCo's own calls reach the replacements.
  for (const auto& [function, calls] : on.check_calls) std::cout << function << ": " << calls << " calls\n";
  EXPECT_EQ(on.check_calls.size(), cpu_has_avx() ? 9u : 1u);
  for (const auto& [function, calls] : on.check_calls) EXPECT_GT(calls, 0) << function;
  for (const char* name : kReplacedFunctions)
    EXPECT_NE(defining_library(name).find("libdexsynth_sim"), std::string::npos)
        << name << " comes from " << defining_library(name);
  EXPECT_TRUE(on.convex_collision) << on.reason;
  if (cpu_has_avx()) {
    EXPECT_TRUE(on.simd_blas) << on.reason;
    EXPECT_TRUE(on.engaged());
    EXPECT_EQ(on.reason, "");
  } else {
    EXPECT_FALSE(on.simd_blas);
    EXPECT_NE(on.reason.find("AVX"), std::string::npos) << on.reason;
  }
  const MujocoFastPaths off = set_mujoco_fast_paths(false);
  EXPECT_FALSE(off.simd_blas);
  EXPECT_FALSE(off.convex_collision);
  EXPECT_NE(off.reason.find("switched off"), std::string::npos) << off.reason;
  EXPECT_FALSE(simd_blas());
  EXPECT_FALSE(warm_started_convex_collision());
}

// The first SimScene::build engages the fast paths unless DEXSYNTH_NO_FASTPATHS is set (and not "0").
TEST(MujocoFastPaths, FirstSceneFollowsDexsynthNoFastpaths) {
  const HandModel hand = HandModel::from_urdf(testing::demo_hand_urdf());
  const SimScene scene = SimScene::build(hand, testing::box_object({0.04, 0.04, 0.04}), Protocol::paper());
  const MujocoFastPaths state = mujoco_fast_paths();
  const char* value = std::getenv("DEXSYNTH_NO_FASTPATHS");
  if (value && *value && std::string(value) != "0") {
    EXPECT_FALSE(state.simd_blas);
    EXPECT_FALSE(state.convex_collision);
    // Unless a test before this one in the process switched them (and back).
    if (state.compiled_in && !state.checked) {
      EXPECT_NE(state.reason.find("DEXSYNTH_NO_FASTPATHS"), std::string::npos) << state.reason;
    }
  } else if (state.compiled_in) {
    EXPECT_TRUE(state.convex_collision) << state.reason;
    EXPECT_EQ(state.simd_blas, cpu_has_avx()) << state.reason;
  } else {
    EXPECT_FALSE(state.simd_blas || state.convex_collision);
  }
}

// The MuJoCo fast paths (the warm-started convex collision, the AVX linear algebra: dexsynth/sim/
// collision.h) against MuJoCo's own: every result of grasps bit for bit, on a box-and-mesh hand
// (Allegro) and a mesh hand (Inspire), around the mug's 16 convex pieces (whose flat faces make MPR's
// support queries tie) and the apple. Without the fallback to MuJoCo's climb on ties this differs on
// most grasps. Not compiled in, there is nothing to compare (EngageWhereCompiledInElseAbsent).
TEST(WarmStartedConvexCollision, GivesMuJoCosResultsBitForBit) {
  FastPathsRestored restored;
  const MujocoFastPaths fast = set_mujoco_fast_paths(true);
  if (!fast.compiled_in) {
    EXPECT_FALSE(fast.convex_collision);
    return;
  }
  ASSERT_TRUE(fast.convex_collision) << fast.reason;
  ASSERT_EQ(fast.simd_blas, cpu_has_avx()) << fast.reason;
  const std::pair<const char*, const char*> cases[] = {
      {"hands/allegro_hand/allegro_hand_left.urdf", "mug/mug.stl"},
      {"hands/allegro_hand/allegro_hand_left.urdf", "apple/apple.stl"},
      {"hands/inspire_hand/inspire_hand_right.urdf", "apple/apple.stl"},
      {"hands/inspire_hand/inspire_hand_right.urdf", "spheremedium"}};
  for (const auto& [urdf, name] : cases) {
    const HandModel hand = HandModel::from_urdf(testing::shared_assets() / urdf);
    const SimObject object =
        load_sim_object((testing::shared_assets() / "objects/contactdb" / name).string());
    int contacts = 0;
    for (const Protocol& protocol : {Protocol::paper(), Protocol::strict()}) {
      const SimScene scene = SimScene::build(hand, object, protocol);
      const Eigen::MatrixXd Q = placed_grasps(scene, 3, 7);
      ASSERT_FALSE(set_mujoco_fast_paths(false).convex_collision);  // MuJoCo's own
      const std::vector<GraspResult> a = validate_batch(scene, Q, {}, 1);
      ASSERT_TRUE(set_mujoco_fast_paths(true).convex_collision);
      const std::vector<GraspResult> b = validate_batch(scene, Q, {}, 1);
      for (int g = 0; g < Q.rows(); ++g) {
        SCOPED_TRACE(std::string(urdf) + " " + name + " " + protocol.name + " grasp " + std::to_string(g));
        contacts += a[g].contacts_after_closing;
        expect_same_bits(a[g], b[g]);
      }
    }
    EXPECT_GT(contacts, 0) << urdf << " " << name;  // the grasps touch the object: collisions ran
  }
}

// Hand-object pairs listed for MuJoCo (SceneOptions::predefined_contact_pairs) against its broadphase:
// every result bit for bit, on every shared hand, around one convex piece and the mug's sixteen.
TEST(PredefinedContactPairs, GiveTheBroadphasesResultsBitForBit) {
  for (const char* urdf :
       {"hands/allegro_hand/allegro_hand_left.urdf", "hands/inspire_hand/inspire_hand_right.urdf",
        "hands/shadow_hand/shadow_hand_right.urdf", "hands/leap_hand/leap_hand_right.urdf",
        "hands/barrett_hand/bhand_model.urdf"}) {
    const HandModel hand = HandModel::from_urdf(testing::shared_assets() / urdf);
    int contacts = 0;
    for (const char* name : {"spheremedium", "mug/mug.stl"}) {
      const SimObject object =
          load_sim_object((testing::shared_assets() / "objects/contactdb" / name).string());
      SceneOptions broadphase;
      broadphase.predefined_contact_pairs = false;
      const SimScene listed = SimScene::build(hand, object, Protocol::paper());
      const SimScene found = SimScene::build(hand, object, Protocol::paper(), broadphase);
      ASSERT_GT(listed.model()->npair, 0);
      ASSERT_EQ(found.model()->npair, 0);
      const Eigen::MatrixXd Q = placed_grasps(found, 2, 11);
      const std::vector<GraspResult> a = validate_batch(found, Q, {}, 1),
                                     b = validate_batch(listed, Q, {}, 1);
      for (int g = 0; g < Q.rows(); ++g) {
        SCOPED_TRACE(std::string(urdf) + " " + name + " grasp " + std::to_string(g));
        contacts += a[g].contacts_after_closing + (a[g].grasp_penetration > 0.0);
        expect_same_bits(a[g], b[g]);
      }
    }
    EXPECT_GT(contacts, 0) << urdf;  // the grasps touch the object: contacts were made
  }
  // Where the hand collides with itself (strict), MuJoCo's broadphase stays.
  const HandModel hand =
      HandModel::from_urdf(testing::shared_assets() / "hands/allegro_hand/allegro_hand_left.urdf");
  EXPECT_EQ(SimScene::build(hand, testing::box_object({0.04, 0.04, 0.04}), Protocol::strict()).model()->npair,
            0);
}

// Switches the AVX linear algebra on: it must engage where compiled in and the CPU has AVX (a failure
// otherwise, not a skip); elsewhere the functions below are MuJoCo's own and the comparisons still run.
void expect_simd_blas_where_available() {
  const bool on = set_simd_blas(true);
  const MujocoFastPaths state = mujoco_fast_paths();
  EXPECT_EQ(on, state.compiled_in && cpu_has_avx()) << state.reason;
}

// The AVX mju_addToScl and mju_sqrMatTD against the library's own functions, bit for bit, on random
// matrices with zeros (which MuJoCo skips), with and without the diagonal, for the sizes MuJoCo uses.
TEST(SimdBlas, SameBitsAsTheLibrarysFunctions) {
  FastPathsRestored restored;
  expect_simd_blas_where_available();
  Random random(11);
  auto fill = [&](std::vector<double>& v) {
    for (double& x : v) x = random.uniform(0.0, 1.0) < 0.4 ? 0.0 : random.uniform(-2.0, 2.0);
  };
  for (int trial = 0; trial < 200; ++trial) {
    const int nr = 1 + trial % 41, nc = 1 + (trial * 7) % 45;
    std::vector<double> mat(nr * nc), diag(nr), ours(nc * nc, 1.0), theirs(nc * nc, 2.0);
    fill(mat);
    fill(diag);
    const bool with_diag = trial % 2 == 0;
    mju_sqrMatTD(ours.data(), mat.data(), with_diag ? diag.data() : nullptr, nr, nc);
    library_mju_sqrMatTD(theirs.data(), mat.data(), with_diag ? diag.data() : nullptr, nr, nc);
    ASSERT_EQ(0, std::memcmp(ours.data(), theirs.data(), ours.size() * sizeof(double))) << nr << " x " << nc;
    std::vector<double> res(nc), vec(nc);
    fill(res);
    fill(vec);
    std::vector<double> res2 = res;
    const double scl = random.uniform(-3.0, 3.0);
    mju_addToScl(res.data(), vec.data(), scl, nc);
    library_mju_addToScl(res2.data(), vec.data(), scl, nc);
    ASSERT_EQ(0, std::memcmp(res.data(), res2.data(), res.size() * sizeof(double))) << nc;
    for (int n = 0; n <= nc; ++n) {
      const double ours_dot = mju_dot(res.data(), vec.data(), n),
                   theirs_dot = library_mju_dot(res.data(), vec.data(), n);
      ASSERT_EQ(0, std::memcmp(&ours_dot, &theirs_dot, sizeof(double))) << n;
    }
  }
}

// The AVX mju_mulMatVec, mju_mulMatTVec, mju_cholFactor and mju_cholSolve against the library's, bit
// for bit: random matrices with zeros (mju_mulMatTVec skips zero factors), Cholesky of random positive
// definite matrices and of indefinite ones (pivots raised to mindiag, the rank returned), solves with
// those factors, in place and not.
TEST(SimdBlas, MatrixVectorAndCholeskySameBitsAsTheLibrarys) {
  FastPathsRestored restored;
  expect_simd_blas_where_available();
  Random random(13);
  auto value = [&] { return random.uniform(0.0, 1.0) < 0.3 ? 0.0 : random.uniform(-2.0, 2.0); };
  for (int trial = 0; trial < 120; ++trial) {
    const int nr = 1 + trial % 37, nc = 1 + (trial * 5) % 31;
    std::vector<double> mat(nr * nc), x(nc), y(nr);
    for (double& v : mat) v = value();
    for (double& v : x) v = value();
    for (double& v : y) v = value();
    std::vector<double> ours(nr, 1.0), theirs(nr, 2.0);
    mju_mulMatVec(ours.data(), mat.data(), x.data(), nr, nc);
    library_mju_mulMatVec(theirs.data(), mat.data(), x.data(), nr, nc);
    ASSERT_EQ(0, std::memcmp(ours.data(), theirs.data(), nr * sizeof(double))) << nr << " x " << nc;
    std::vector<double> ours_t(nc, 1.0), theirs_t(nc, 2.0);
    mju_mulMatTVec(ours_t.data(), mat.data(), y.data(), nr, nc);
    library_mju_mulMatTVec(theirs_t.data(), mat.data(), y.data(), nr, nc);
    ASSERT_EQ(0, std::memcmp(ours_t.data(), theirs_t.data(), nc * sizeof(double))) << nr << " x " << nc;

    // A A' + shift I: positive definite for shift > 0, indefinite below.
    const int n = 1 + trial % 30;
    const double shift = trial % 3 == 0 ? -0.5 : 1e-3;
    std::vector<double> spd(n * n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        double sum = i == j ? shift : 0.0;
        for (int k = 0; k < nc; ++k) sum += mat[(i % nr) * nc + k] * mat[(j % nr) * nc + k];
        spd[i * n + j] = sum;
      }
    std::vector<double> spd2 = spd;
    const double mindiag = trial % 2 ? 1e-10 : 0.5;
    const int rank = mju_cholFactor(spd.data(), n, mindiag);
    ASSERT_EQ(rank, library_mju_cholFactor(spd2.data(), n, mindiag)) << n;
    ASSERT_EQ(0, std::memcmp(spd.data(), spd2.data(), n * n * sizeof(double))) << n;
    std::vector<double> b(n), ours_x(n, 1.0), theirs_x(n, 2.0);
    for (double& v : b) v = value();
    mju_cholSolve(ours_x.data(), spd.data(), b.data(), n);
    library_mju_cholSolve(theirs_x.data(), spd.data(), b.data(), n);
    ASSERT_EQ(0, std::memcmp(ours_x.data(), theirs_x.data(), n * sizeof(double))) << n;
    std::vector<double> in_place = b, in_place2 = b;  // MuJoCo solves in place too
    mju_cholSolve(in_place.data(), spd.data(), in_place.data(), n);
    library_mju_cholSolve(in_place2.data(), spd.data(), in_place2.data(), n);
    ASSERT_EQ(0, std::memcmp(in_place.data(), in_place2.data(), n * sizeof(double))) << n;
  }
}

// The AVX mj_solveM2 against the library's, bit for bit, on a real hand's factorised mass matrix
// (ShadowHand: long chains, simple and non-simple dofs) with right-hand sides holding +0 and -0.
TEST(SimdBlas, SolveM2SameBitsAsTheLibrarys) {
  FastPathsRestored restored;
  expect_simd_blas_where_available();
  const HandModel hand =
      HandModel::from_urdf(testing::shared_assets() / "hands/shadow_hand/shadow_hand_right.urdf");
  const SimScene scene = SimScene::build(hand, testing::box_object({0.04, 0.04, 0.04}), Protocol::paper());
  SimData data(scene);
  mjData* d = data.get();
  const mjModel* m = scene.model();
  Random random(5);
  for (int i = 0; i < m->nq; ++i) d->qpos[i] = random.uniform(-0.5, 0.5);
  mj_forward(m, d);  // factorises M into qLD
  for (int n : {1, 3, 4, 5, 9, 37}) {
    std::vector<double> y(static_cast<size_t>(n) * m->nv), ours(y.size(), 1.0), theirs(y.size(), 2.0);
    for (double& v : y) {
      const double u = random.uniform(0.0, 1.0);
      v = u < 0.15 ? 0.0 : u < 0.3 ? -0.0 : random.uniform(-1.0, 1.0);  // -0: a skipped lane must keep it
    }
    mj_solveM2(m, d, ours.data(), y.data(), n);
    library_mj_solveM2(m, d, theirs.data(), y.data(), n);
    ASSERT_EQ(0, std::memcmp(ours.data(), theirs.data(), ours.size() * sizeof(double))) << n;
  }
}

TEST_F(DemoHandSim, WrongSizedQIsAnInputError) {
  const SimScene scene = SimScene::build(*hand_, testing::box_object({0.04, 0.04, 0.04}), Protocol::paper());
  SimData data(scene);
  EXPECT_THROW(validate_grasp(scene, data, Eigen::VectorXd::Zero(3)), InputError);
}

}  // namespace
}  // namespace dexsynth
