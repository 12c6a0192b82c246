// HDF5 grasp and result files: round trip, clear errors for missing data and foreign joint orders, and the
// same bytes for the same results whatever the thread count.

#include <cmath>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

#include "dexsynth/core/error.h"
#include "dexsynth/io/grasp_file.h"
#include "dexsynth/sim/results_file.h"
#include "sim_fixtures.h"
#include "test_support.h"

namespace dexsynth {
namespace {

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("dexsynth_test_sim_" + name);
}

std::string bytes(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>()};
}

TEST(GraspFile, RoundTripAndJointNameCheck) {
  const HandModel hand = HandModel::from_urdf(testing::demo_hand_urdf());
  GraspSet grasps;
  grasps.joint_names = hand.full_joint_names();
  grasps.hand = hand.name();
  grasps.object = "box";
  grasps.q = Eigen::MatrixXd::Random(5, hand.num_full());
  const auto path = temp_path("grasps.h5");
  write_grasp_file(path, grasps);
  const GraspSet back = read_grasp_file(path);
  EXPECT_EQ(back.q, grasps.q);
  EXPECT_EQ(back.joint_names, grasps.joint_names);
  EXPECT_EQ(back.hand, grasps.hand);
  EXPECT_EQ(back.object, "box");
  EXPECT_NO_THROW(check_joint_names(back, hand, "test"));

  GraspSet renamed = grasps;
  std::swap(renamed.joint_names[6], renamed.joint_names[7]);
  try {
    check_joint_names(renamed, hand, "test");
    FAIL() << "no error for swapped joint names";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("joint 6 is 'index_pip'"), std::string::npos) << error.what();
  }
  GraspSet shorter = grasps;
  shorter.joint_names.pop_back();
  shorter.q.conservativeResize(Eigen::NoChange, shorter.q.cols() - 1);
  EXPECT_THROW(check_joint_names(shorter, hand, "test"), InputError);

  // A file without q, and a missing file.
  {
    Hdf5Writer writer(temp_path("empty.h5"));
    writer.attribute("joint_names", grasps.joint_names);
  }
  EXPECT_THROW(read_grasp_file(temp_path("empty.h5")), InputError);
  EXPECT_THROW(read_grasp_file(temp_path("missing.h5")), InputError);
  std::filesystem::remove(path);
  std::filesystem::remove(temp_path("empty.h5"));
}

TEST(GraspFile, ClosingPosesRoundTripAndRefusals) {
  const HandModel hand = HandModel::from_urdf(testing::demo_hand_urdf());
  GraspSet grasps;
  grasps.joint_names = hand.full_joint_names();
  grasps.q = Eigen::MatrixXd::Random(3, hand.num_full());
  grasps.q_pregrasp = Eigen::MatrixXd::Random(3, hand.num_full());
  grasps.q_pregrasp.leftCols(6) = grasps.q.leftCols(6);
  grasps.q_squeeze = 2 * grasps.q - grasps.q_pregrasp;
  grasps.q_pregrasp.row(1).setConstant(std::nan(""));  // a grasp without poses
  grasps.q_squeeze.row(1).setConstant(std::nan(""));
  const auto path = temp_path("poses.h5");
  write_grasp_file(path, grasps);
  const GraspSet back = read_grasp_file(path);
  EXPECT_EQ(back.q, grasps.q);
  EXPECT_TRUE(back.q_pregrasp.row(1).array().isNaN().all());
  EXPECT_EQ(back.q_pregrasp.row(2), grasps.q_pregrasp.row(2));
  EXPECT_EQ(back.q_squeeze.row(0), grasps.q_squeeze.row(0));

  auto refusal = [&](const GraspSet& bad) {
    write_grasp_file(path, bad);
    try {
      read_grasp_file(path);
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  GraspSet moved = grasps;
  moved.q_squeeze(2, 0) += 0.01;
  EXPECT_NE(refusal(moved).find("'q_squeeze' row 2"), std::string::npos) << refusal(moved);
  GraspSet short_rows = grasps;
  short_rows.q_pregrasp.conservativeResize(2, Eigen::NoChange);
  short_rows.q_squeeze.conservativeResize(2, Eigen::NoChange);
  EXPECT_NE(refusal(short_rows).find("'q_pregrasp' is 2 x"), std::string::npos) << refusal(short_rows);
  {
    Hdf5Writer writer(path);
    writer.write("q", grasps.q);
    writer.attribute("joint_names", grasps.joint_names);
    writer.write("q_pregrasp", grasps.q);
  }
  try {
    read_grasp_file(path);
    FAIL() << "no error for a pre-grasp without its squeeze";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("without 'q_squeeze'"), std::string::npos) << error.what();
  }
  std::filesystem::remove(path);
}

TEST(ResultsFile, SameBytesWhateverTheThreadCount) {
  const HandModel hand = HandModel::from_urdf(testing::demo_hand_urdf());
  const SimObject cylinder = testing::cylinder_object_along_y(0.022, 0.07);
  const SimScene scene = SimScene::build(hand, cylinder, Protocol::paper());
  const Eigen::VectorXd q = testing::demo_enclosing_grasp(scene, testing::demo_object_centre(0.022, 0.022));
  GraspSet grasps;
  grasps.joint_names = hand.full_joint_names();
  grasps.q = q.transpose().replicate(4, 1);
  grasps.q(1, 0) += 0.3;  // one far off: fails
  const auto one = temp_path("results1.h5"), two = temp_path("results2.h5");
  write_validation_results(one, grasps, validate_batch(scene, grasps.q, {}, 1), scene);
  write_validation_results(two, grasps, validate_batch(scene, grasps.q, {}, 2), scene);
  EXPECT_EQ(bytes(one), bytes(two));
  const Eigen::MatrixXd success = read_matrix(one, "success");
  ASSERT_EQ(success.rows(), 4);
  EXPECT_EQ(success(0, 0), 1.0);
  EXPECT_EQ(success(1, 0), 0.0);
  EXPECT_EQ(read_matrix(one, "displacement").cols(), 6);
  EXPECT_NE(read_string_attribute(one, "protocol").find("\"friction\":3.0"), std::string::npos);
  std::filesystem::remove(one);
  std::filesystem::remove(two);
}

}  // namespace
}  // namespace dexsynth
