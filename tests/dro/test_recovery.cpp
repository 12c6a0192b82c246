// D(R,O) recovery against independent sources: distances computed point by point, multilateration of
// hand-made configurations, Kabsch against known rigid transforms, pose recovery against the grasp the
// exact matrix came from (its FK cloud), the target term against finite differences; and the errors
// that bad matrices raise.

#include <cmath>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "dexsynth/core/derivative_check.h"
#include "dexsynth/core/error.h"
#include "dexsynth/dro/refine.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dro_test_support.h"

namespace dexsynth::dro {
namespace {

using testing::hand_named;
using testing::object_named;
using testing::placed_configuration;

double max_row_distance(const Points3& a, const Points3& b) { return (a - b).rowwise().norm().maxCoeff(); }

TEST(DroMatrix, ExactMatrixIsThePointwiseDistanceOfTheFkCloud) {
  const HandModel& hand = hand_named("allegro_right");
  const testing::TestObject& object = object_named("apple");
  const Eigen::VectorXd q = placed_configuration(hand, object, 1);
  const Points3 o = object.cloud(2);
  const Eigen::MatrixXd D = exact_matrix(hand, q, o);
  ASSERT_EQ(D.rows(), 512);
  ASSERT_EQ(D.cols(), 512);
  // Independently: pose every cloud point from its own link's world pose.
  HandData data(hand);
  forward_kinematics(hand, data, q);
  for (int i = 0; i < 512; i += 37)
    for (int j = 0; j < 512; j += 41) {
      const Eigen::Vector3d p =
          data.X_WL[hand.point_cloud().link[i]] * hand.point_cloud().p_L.row(i).transpose();
      EXPECT_NEAR(D(i, j), (p - o.row(j).transpose()).norm(), 1e-15);
    }
}

TEST(DroMultilateration, ClosedFormRecoversAHandMadePoint) {
  // Four object points at the corners of a unit-ish tetrahedron and a point whose distances are known.
  Points3 o(4, 3);
  o << 0, 0, 0, 0.1, 0, 0, 0, 0.1, 0, 0, 0, 0.1;
  const Eigen::Vector3d p(0.03, -0.02, 0.05);
  Eigen::MatrixXd D(1, 4);
  for (int j = 0; j < 4; ++j) D(0, j) = (p - o.row(j).transpose()).norm();
  for (Multilateration method : {Multilateration::kClosedForm, Multilateration::kRobust}) {
    MultilaterationOptions options;
    options.method = method;
    const Points3 recovered = multilaterate(D, o, options);
    EXPECT_LT((recovered.row(0).transpose() - p).norm(), 1e-14) << to_string(method);
  }
  // The linearised system by hand: (o_j - o_0) . p = (|o_j|^2 - d_j^2 + d_0^2) / 2 with o_0 = 0, o_j = 0.1
  // e_j, so p_j = (0.01 - d_j^2 + d_0^2) / 0.2.
  for (int axis = 0; axis < 3; ++axis)
    EXPECT_NEAR((0.01 - D(0, axis + 1) * D(0, axis + 1) + D(0, 0) * D(0, 0)) / 0.2, p[axis], 1e-15);
}

class DroExactRecovery : public ::testing::TestWithParam<std::pair<std::string, std::string>> {};

TEST_P(DroExactRecovery, PointsTo1e9AndTheCloudOfTheRecoveredGraspWithin1mm) {
  const auto& [hand_label, object_name] = GetParam();
  const HandModel& hand = hand_named(hand_label);
  const testing::TestObject& object = object_named(object_name);
  for (std::uint64_t seed = 0; seed < 3; ++seed) {
    const Eigen::VectorXd q = placed_configuration(hand, object, 100 + seed);
    const Points3 truth = robot_points(hand, q);
    const Points3 o = object.cloud(200 + seed);
    const Eigen::MatrixXd D = exact_matrix(hand, q, o);
    for (Multilateration method : {Multilateration::kClosedForm, Multilateration::kRobust}) {
      MultilaterationOptions options;
      options.method = method;
      const Points3 points = multilaterate(D, o, options);
      EXPECT_LT(max_row_distance(points, truth), 1e-9) << hand_label << " " << to_string(method);
    }
    const Recovery recovery = recover_pose(hand, multilaterate(D, o));
    const double cloud_error = max_row_distance(robot_points(hand, recovery.q_full), truth);
    EXPECT_LT(cloud_error, 1e-3) << hand_label << " on " << object_name << ", seed " << seed << ": "
                                 << recovery.ik_status << " after " << recovery.ik_iterations;
    EXPECT_LE(recovery.ik_iterations, 64);
    EXPECT_LT(recovery.link_rms, 1e-9);
    // Every link with points is fitted by its true pose.
    HandData data(hand);
    forward_kinematics(hand, data, q);
    for (const LinkFit& fit : recovery.links)
      if (fit.determined) {
        EXPECT_LT((fit.X_WL.translation() - data.X_WL[fit.link].translation()).norm(), 1e-9);
        EXPECT_LT((fit.X_WL.linear() - data.X_WL[fit.link].linear()).norm(), 1e-8);
      }
  }
}

INSTANTIATE_TEST_SUITE_P(
    SharedHandsAndObjects, DroExactRecovery,
    ::testing::Values(std::pair<std::string, std::string>{"allegro_right", "apple"},
                      std::pair<std::string, std::string>{"shadow_right", "cylindermedium"},
                      std::pair<std::string, std::string>{"leap_right", "mug"},
                      std::pair<std::string, std::string>{"barrett", "spheremedium"},
                      std::pair<std::string, std::string>{"inspire_right", "banana"}),
    [](const auto& param_info) { return param_info.param.first + "_" + param_info.param.second; });

TEST(DroRecovery, SolverAdaptersReachTheSameCloud) {
  const HandModel& hand = hand_named("allegro_right");
  const testing::TestObject& object = object_named("apple");
  const Eigen::VectorXd q = placed_configuration(hand, object, 7);
  const Points3 truth = robot_points(hand, q);
  for (IkSolver solver : {IkSolver::kNlopt, IkSolver::kIpopt}) {
    RecoveryOptions options;
    options.solver = solver;
    options.max_iterations = 200;
    SynthesisOptions solver_options;
    solver_options.nlopt.algorithm = "LD_LBFGS";
    const Recovery recovery = recover_pose(hand, truth, {}, options, solver_options);
    EXPECT_LT(max_row_distance(robot_points(hand, recovery.q_full), truth), 1e-3) << recovery.ik_status;
  }
}

TEST(DroRecovery, PointTargetsAndASubsetOfRowsWork) {
  const HandModel& hand = hand_named("leap_right");
  const testing::TestObject& object = object_named("mug");
  const Eigen::VectorXd q = placed_configuration(hand, object, 11);
  std::vector<int> rows;
  for (int i = 0; i < hand.point_cloud().size(); i += 2) rows.push_back(i);
  RecoveryOptions options;
  options.targets = IkTargets::kPoints;
  const Recovery recovery = recover_pose(hand, robot_points(hand, q, rows), rows, options);
  EXPECT_LT(max_row_distance(robot_points(hand, recovery.q_full), robot_points(hand, q)), 1e-3);
}

TEST(DroKabsch, KnownTransformsAreRecoveredWithoutReflection) {
  const HandModel& hand = hand_named("allegro_right");
  Random random(3);
  for (int trial = 0; trial < 5; ++trial) {
    // Every link moved by the same known rigid transform: each fit must be that transform.
    const Eigen::Quaterniond rotation(Eigen::AngleAxisd(random.uniform(-3, 3), random.unit_vector()));
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = rotation.toRotationMatrix();
    X.translation() = Eigen::Vector3d(random.uniform(-0.2, 0.2), random.uniform(-0.2, 0.2), 0.1);
    const HandPointCloud& cloud = hand.point_cloud();
    Points3 moved(cloud.size(), 3);
    for (int k = 0; k < cloud.size(); ++k) moved.row(k) = (X * cloud.p_L.row(k).transpose()).transpose();
    for (bool robust : {false, true})
      for (const LinkFit& fit : fit_link_poses(hand, moved, {}, robust)) {
        if (!fit.determined) continue;
        EXPECT_LT((fit.X_WL.linear() - X.linear()).norm(), 1e-10);
        EXPECT_LT((fit.X_WL.translation() - X.translation()).norm(), 1e-10);
        EXPECT_NEAR(fit.X_WL.linear().determinant(), 1.0, 1e-12);
      }
    // Mirrored points: the best proper rotation, never a reflection.
    Points3 mirrored = moved;
    mirrored.col(0) *= -1.0;
    for (const LinkFit& fit : fit_link_poses(hand, mirrored, {}, false))
      if (fit.determined) {
        EXPECT_NEAR(fit.X_WL.linear().determinant(), 1.0, 1e-12);
      }
  }
}

TEST(DroKabsch, RobustFitIgnoresCorruptedPoints) {
  const HandModel& hand = hand_named("shadow_right");
  const testing::TestObject& object = object_named("apple");
  const Eigen::VectorXd q = placed_configuration(hand, object, 21);
  Points3 points = robot_points(hand, q);
  Random random(4);
  for (int k = 0; k < points.rows(); ++k)
    if (random.uniform() < 0.2) points.row(k) += 0.03 * random.unit_vector().transpose();
  HandData data(hand);
  forward_kinematics(hand, data, q);
  double plain = 0.0, robust = 0.0;
  for (bool use_robust : {false, true})
    for (const LinkFit& fit : fit_link_poses(hand, points, {}, use_robust))
      if (fit.determined && fit.num_points >= 10)
        (use_robust ? robust : plain) = std::max(
            use_robust ? robust : plain, (fit.X_WL.translation() - data.X_WL[fit.link].translation()).norm());
  EXPECT_LT(robust, 0.5 * plain) << "plain " << plain << " robust " << robust;
  EXPECT_LT(robust, 0.003);
}

TEST(DroRobustMultilateration, BeatsTheClosedFormUnderNoise) {
  const HandModel& hand = hand_named("allegro_right");
  const testing::TestObject& object = object_named("apple");
  const Eigen::VectorXd q = placed_configuration(hand, object, 31);
  const Points3 truth = robot_points(hand, q), o = object.cloud(32);
  Eigen::MatrixXd D = exact_matrix(hand, q, o);
  Random random(33);
  for (Eigen::Index i = 0; i < D.size(); ++i)
    D.data()[i] = std::max(0.0, D.data()[i] + 0.005 * random.normal());
  MultilaterationOptions closed;
  closed.method = Multilateration::kClosedForm;
  const double closed_error = (multilaterate(D, o, closed) - truth).rowwise().norm().mean();
  const double robust_error = (multilaterate(D, o) - truth).rowwise().norm().mean();
  std::cout << "5 mm noise: mean point error closed form " << 1000 * closed_error << " mm, robust "
            << 1000 * robust_error << " mm\n";
  EXPECT_LT(robust_error, closed_error);
}

TEST(DroTargetTerm, JacobianMatchesFiniteDifferences) {
  const HandModel& hand = hand_named("shadow_right");
  const testing::TestObject& object = object_named("apple");
  std::vector<LinkPoint> points;
  for (int k = 0; k < hand.point_cloud().size(); k += 9)
    points.push_back({hand.point_cloud().link[k], hand.point_cloud().p_L.row(k).transpose()});
  Random random(8);
  Points3 targets(points.size(), 3);
  for (Eigen::Index k = 0; k < targets.rows(); ++k) targets.row(k) = 0.1 * random.unit_vector().transpose();
  const TargetPointTerm term(points, targets);
  const Eigen::VectorXd q = hand.independent_from_full(placed_configuration(hand, object, 9));
  HandData data(hand);
  const std::vector<LinkPoint> no_contacts;
  auto residuals = [&](const Eigen::VectorXd& x) {
    forward_kinematics(hand, data, hand.full_from_independent(x));
    Eigen::VectorXd r(term.num_residuals(hand, 0));
    term.evaluate(TermInput{hand, data, x, *object.field, no_contacts}, r, nullptr);
    return r;
  };
  forward_kinematics(hand, data, hand.full_from_independent(q));
  Eigen::VectorXd r(term.num_residuals(hand, 0));
  Eigen::MatrixXd J(r.size(), hand.num_independent());
  Eigen::Ref<Eigen::MatrixXd> J_ref = J;
  term.evaluate(TermInput{hand, data, q, *object.field, no_contacts}, r, &J_ref);
  // Independent value: the mean squared distance.
  HandData fresh(hand);
  forward_kinematics(hand, fresh, hand.full_from_independent(q));
  double mean_square = 0.0;
  for (size_t k = 0; k < points.size(); ++k)
    mean_square += (fresh.X_WL[points[k].link] * points[k].p_L - targets.row(k).transpose()).squaredNorm();
  EXPECT_NEAR(r.squaredNorm(), mean_square / points.size(), 1e-14);
  EXPECT_LT(check_derivatives(residuals, q, J, 1e-7).worst_relative_error, 1e-6);
}

// --- bad input

void expect_input_error(const std::function<void()>& call, const std::vector<std::string>& words) {
  try {
    call();
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& error) {
    for (const std::string& word : words)
      EXPECT_NE(std::string(error.what()).find(word), std::string::npos)
          << error.what() << " lacks '" << word << "'";
  }
}

TEST(DroBadInput, EachBadMatrixIsAClearError) {
  const HandModel& hand = hand_named("allegro_right");
  const testing::TestObject& object = object_named("apple");
  const Eigen::VectorXd q = placed_configuration(hand, object, 41);
  const Points3 o = object.cloud(42);
  const Eigen::MatrixXd D = exact_matrix(hand, q, o);
  RefineOptions options;
  options.synthesis.solver = RefinementSolver::kExploreOnly;
  auto refine_matrix = [&](const Eigen::MatrixXd& distances, const Points3& cloud) {
    return [&, distances, cloud] {
      refine(hand, object.view(), RefineInput::matrix(distances, cloud), options);
    };
  };
  // A hand whose point count differs (rows) and a cloud whose count differs (columns).
  expect_input_error(refine_matrix(D.topRows(500), o), {"distances", "500 rows", "512"});
  expect_input_error(refine_matrix(D.leftCols(300), o), {"distances", "300 columns", "object_points", "512"});
  Eigen::MatrixXd bad = D;
  bad(3, 4) = NAN;
  expect_input_error(refine_matrix(bad, o), {"distances(3, 4)", "NaN"});
  bad(3, 4) = INFINITY;
  expect_input_error(refine_matrix(bad, o), {"distances(3, 4)", "infinite"});
  bad(3, 4) = -0.01;
  expect_input_error(refine_matrix(bad, o), {"distances(3, 4)", ">= 0"});
  // A cloud 10 cm away from the object (another object's, or another frame).
  Points3 shifted = o;
  shifted.col(0).array() += 0.1;
  expect_input_error(refine_matrix(exact_matrix(hand, q, shifted), shifted),
                     {"object_points", "do not match"});
  Points3 nan_cloud = o;
  nan_cloud(0, 0) = NAN;
  expect_input_error(refine_matrix(D, nan_cloud), {"object_points", "NaN"});
  expect_input_error([&] { refine(hand, object.view(), RefineInput::configuration(q.head(10)), options); },
                     {"q", "10 values", "22"});
  expect_input_error([&] { refine(hand, object.view(), RefineInput::points(Points3::Zero(20, 3)), options); },
                     {"points", "20 rows"});
  // A batch is checked before any work: the bad one is named.
  expect_input_error(
      [&] {
        refine_batch(hand, object.view(), {RefineInput::matrix(D, o), RefineInput::matrix(D.topRows(100), o)},
                     options);
      },
      {"refine input 1", "distances"});
}

}  // namespace
}  // namespace dexsynth::dro
