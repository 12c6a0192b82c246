// Training the D(R,O) network (learning/training.h, training_data.h): data against dro's double-precision
// geometry and the hand's own kinematics, the differentiable recovery against exact matrices, and a run
// that resumes from a checkpoint against one that never stopped.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "dexsynth/core/error.h"
#include "dexsynth/dro/refine.h"
#include "dexsynth/geometry/shape.h"
#include "dexsynth/io/hdf5_table.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dexsynth/learning/inference.h"
#include "dexsynth/learning/training.h"
#include "test_support.h"

namespace dexsynth::learning {
namespace {

constexpr int kPoints = 64;

HandModel demo_hand(int points = kPoints) {
  HandModelOptions options;
  options.point_cloud_size = points;
  return HandModel::from_urdf(testing::demo_hand_urdf(), options);
}

DroNetConfig tiny_config() {
  DroNetConfig config = DroNetConfig::small();
  config.points = kPoints;
  return config;
}

// A grasp-like configuration: the base `distance` from the object's origin along a random direction, palm
// turned at random, joints at random within their limits.
Eigen::VectorXd random_grasp(const HandModel& hand, Random& random, double distance = 0.12) {
  Eigen::VectorXd q = hand.independent_from_full(hand.canonical_full_configuration());
  q.head<3>() = distance * random.unit_vector();
  for (int i = 3; i < 6; ++i) q[i] = random.uniform(-3.0, 3.0);
  const Eigen::VectorXd lower = hand.independent_lower(), upper = hand.independent_upper();
  for (int i = HandModel::kNumVirtual; i < q.size(); ++i) q[i] = random.uniform(lower[i], upper[i]);
  return hand.full_from_independent(q);
}

// Spheres of 3 to 6 cm: 8 objects, so the default split holds one out.
DroTrainingSet sphere_set(const HandModel& hand, int grasps_per_object, const TrainingDataOptions& options,
                          double distance = 0.12) {
  std::vector<TrainingObject> objects;
  std::vector<TrainingExample> examples;
  Random random(7);
  for (int o = 0; o < 8; ++o) {
    TrainingObject object;
    object.name = "builtin+sphere_" + std::to_string(o);
    object.surface = sample_surface(Shape::sphere(0.03 + 0.004 * o), options.object_samples, random);
    objects.push_back(object);
    for (int g = 0; g < grasps_per_object; ++g) examples.push_back({o, random_grasp(hand, random, distance)});
  }
  return DroTrainingSet(hand, objects, examples, options);
}

TrainingDataOptions small_data(int points = kPoints) {
  TrainingDataOptions options;
  options.points = points;
  options.object_samples = 4096;
  return options;
}

Points3 to_points(const torch::Tensor& cloud) {
  const torch::Tensor c = cloud.to(torch::kFloat64).contiguous();
  Points3 points(c.size(0), 3);
  for (int64_t i = 0; i < c.size(0); ++i)
    for (int k = 0; k < 3; ++k) points(i, k) = c[i][k].item<double>();
  return points;
}

TEST(TrainingData, BatchHoldsTheGraspCloudItsMatrixAndALooseInitialPose) {
  const HandModel hand = demo_hand();
  const TrainingDataOptions options = small_data();
  const DroTrainingSet set = sphere_set(hand, 3, options);
  ASSERT_EQ(set.split().validate.size(), 1u);
  EXPECT_EQ(set.train_examples().size() + set.validate_examples().size(), set.examples().size());
  EXPECT_EQ(set.validate_examples().size(), 3u);
  const TrainingBatch batch = set.batch({0, 4, 9}, 11);
  ASSERT_EQ(batch.robot.sizes(), (std::vector<int64_t>{3, kPoints, 3}));
  ASSERT_EQ(batch.target_matrix.sizes(), (std::vector<int64_t>{3, kPoints, kPoints}));
  for (int b = 0; b < 3; ++b) {
    const TrainingExample& example = set.examples()[batch.examples[b]];
    // The target: dro's double-precision robot cloud and distance matrix of the same grasp.
    const Points3 target = dro::robot_points(hand, example.q_full);
    const Points3 object = to_points(batch.object[b]);
    EXPECT_LT((to_points(batch.target_robot[b]) - target).cwiseAbs().maxCoeff(), 1e-6);
    const Eigen::MatrixXd exact = dro::distance_matrix(target, object);
    for (int i = 0; i < kPoints; i += 7)
      for (int j = 0; j < kPoints; j += 5)
        EXPECT_NEAR(batch.target_matrix[b][i][j].item<double>(), exact(i, j), 2e-6);
    // The object cloud: on its sphere up to the noise (sigma 2 mm per coordinate, so |noise| < 1.5 cm).
    const double radius = 0.03 + 0.004 * example.object;
    for (int j = 0; j < kPoints; ++j) EXPECT_NEAR(object.row(j).norm(), radius, 0.015);
    const double mean_offset = (object.rowwise().norm().array() - radius).mean();
    EXPECT_LT(std::abs(mean_offset), 0.002);
  }
}

TEST(TrainingData, InitialPoseTurnsTheBaseAtMostThirtyDegreesOffTheApproachAndOpensTheJoints) {
  const HandModel hand = demo_hand();
  const DroTrainingSet set = sphere_set(hand, 1, small_data());
  const Eigen::VectorXd lower = hand.independent_lower(), upper = hand.independent_upper();
  HandData grasp_data(hand), initial_data(hand);
  Random random(3);
  double largest = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd q_grasp = random_grasp(hand, random);
    const Eigen::VectorXd q_initial = set.initial_configuration(q_grasp, random);
    forward_kinematics(hand, grasp_data, q_grasp);
    forward_kinematics(hand, initial_data, q_initial);
    const Eigen::Isometry3d& X_WB = grasp_data.X_WL[hand.base_link()];
    const Eigen::Isometry3d& X_WB0 = initial_data.X_WL[hand.base_link()];
    EXPECT_LT((X_WB0.translation() - X_WB.translation()).norm(), 1e-12);
    // The turn from the grasp's base to the initial one, about an axis orthogonal to the approach.
    const Eigen::AngleAxisd turn(X_WB0.linear() * X_WB.linear().transpose());
    largest = std::max(largest, turn.angle());
    EXPECT_LE(turn.angle(), set.options().max_initial_rotation + 1e-9);
    if (turn.angle() > 1e-3) EXPECT_LT(std::abs(turn.axis().dot(X_WB.translation().normalized())), 1e-6);
    const Eigen::VectorXd q = hand.independent_from_full(q_initial);
    for (int i = HandModel::kNumVirtual; i < q.size(); ++i) {
      EXPECT_GE(q[i], lower[i] - 1e-12);
      EXPECT_LE(q[i], lower[i] + 0.25 * (upper[i] - lower[i]) + 1e-12);
    }
  }
  EXPECT_GT(largest, 0.4);  // the angles spread up to the limit (0.52)
}

TEST(TrainingData, ABatchDependsOnlyOnItsExamplesAndSeed) {
  const HandModel hand = demo_hand();
  TrainingDataOptions options = small_data();
  options.object_cloud = ObjectCloud::kPartial;
  const DroTrainingSet set = sphere_set(hand, 2, options);
  const TrainingBatch pair = set.batch({3, 8}, 5), one = set.batch({8}, 5), other_seed = set.batch({8}, 6);
  EXPECT_TRUE(torch::equal(pair.object[1], one.object[0]));
  EXPECT_TRUE(torch::equal(pair.robot[1], one.robot[0]));
  EXPECT_FALSE(torch::equal(other_seed.object[0], one.object[0]));
  // A partial view keeps the half of the cloud facing one side: its centroid leaves the sphere's centre.
  EXPECT_GT(one.object[0].mean(0).norm().item<double>(), 0.01);
}

TEST(TrainingData, LoadsADatasetFileAndNamesWhatIsWrong) {
  const HandModel hand = demo_hand();
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("dexsynth_training_" + std::to_string(::getpid()) + ".h5");
  Random random(2);
  Eigen::MatrixXd q(6, hand.num_full());
  for (int r = 0; r < q.rows(); ++r) q.row(r) = random_grasp(hand, random).transpose();
  Table table;
  table.arrays["q"] = Array::from(q);
  table.arrays["object_index"] = Array::from(std::vector<std::int32_t>{0, 0, 1, 1, 2, 2});
  table.arrays["objects/name"] = Array::from(std::vector<std::string>{"builtin+a", "builtin+b", "builtin+c"});
  table.arrays["objects/source"] =
      Array::from(std::vector<std::string>{"sphere:0.04", "box:0.05,0.05,0.1", "sphere:0.03"});
  table.arrays["objects/status"] = Array::from(std::vector<std::string>{"ok", "failed: test", "ok"});
  table.string_attributes["joint_names"] = {hand.full_joint_names(), false};
  write_table(file, table);
  const DroTrainingSet set = DroTrainingSet::load(file, hand, small_data());
  ASSERT_EQ(set.objects().size(), 2u);  // the failed object and its grasps are left out
  ASSERT_EQ(set.examples().size(), 4u);
  EXPECT_EQ(set.examples()[2].object, 1);
  EXPECT_LT((set.examples()[2].q_full - q.row(4).transpose()).norm(), 1e-15);
  for (const TrainingObject& object : set.objects())
    EXPECT_EQ(object.surface.points.rows(), small_data().object_samples);

  table.string_attributes["joint_names"].values[7] = "not_a_joint";
  write_table(file, table);
  try {
    DroTrainingSet::load(file, hand, small_data());
    ADD_FAILURE() << "wrong joint names were accepted";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("not_a_joint"), std::string::npos) << error.what();
  }
  TrainingDataOptions wrong = small_data();
  wrong.q_dataset = "paper/q_final";
  EXPECT_THROW(DroTrainingSet::load(file, hand, wrong), InputError);
  std::filesystem::remove(file);
  // A hand whose cloud is not the network's size.
  EXPECT_THROW(sphere_set(HandModel::from_urdf(testing::demo_hand_urdf()), 1, small_data()), InputError);
}

TEST(Recovery, MultilaterationAndKabschRecoverTheGraspFromItsExactMatrix) {
  const HandModel hand = demo_hand(256);  // enough points for most links to be fitted
  const DroTrainingSet set = sphere_set(hand, 2, small_data(256));
  const TrainingBatch batch = set.batch({0, 1, 2, 3}, 1);
  const torch::Tensor points =
      multilaterate(batch.target_matrix.to(torch::kFloat64), batch.object.to(torch::kFloat64));
  EXPECT_LT((points - batch.target_robot.to(torch::kFloat64)).abs().max().item<double>(), 1e-5);
  // The fitted link poses are the kinematics' own (fit on the exact cloud).
  const LinkPoses poses = fit_link_poses(set.link_groups(), batch.target_robot.to(torch::kFloat64));
  ASSERT_GE(set.link_groups().links.size(), 6u);
  EXPECT_LT((poses.rotations - batch.link_rotations.to(torch::kFloat64)).abs().max().item<double>(), 1e-5);
  EXPECT_LT((poses.translations - batch.link_translations.to(torch::kFloat64)).abs().max().item<double>(),
            1e-6);
  // A mirrored cloud is fitted with a rotation, never a reflection.
  const torch::Tensor mirrored = batch.target_robot * torch::tensor({1.0f, 1.0f, -1.0f});
  const LinkPoses fixed = fit_link_poses(set.link_groups(), mirrored);
  EXPECT_LT((torch::det(fixed.rotations) - 1).abs().max().item<double>(), 1e-4);
}

TEST(Losses, VanishAtTheTargetAndGrowAwayFromIt) {
  const HandModel hand = demo_hand();
  const DroTrainingSet set = sphere_set(hand, 2, small_data(), /*distance=*/0.05);
  const TrainingBatch batch = set.batch({0, 5}, 2);
  DroNetOutput exact;
  exact.matrix = batch.target_matrix.clone();
  const DroLosses at_target = dro_losses(exact, batch, set.link_groups(), LossWeights{});
  EXPECT_LT(at_target.l1.item<double>(), 1e-9);
  EXPECT_LT(at_target.se3.item<double>(), 1e-6);
  EXPECT_EQ(at_target.kl.item<double>(), 0.0);
  // Every robot point 1 cm closer to every object point: the recovered hand moves and sinks in.
  DroNetOutput closer;
  closer.matrix = (batch.target_matrix - 0.01).clamp_min(0);
  closer.mu = torch::zeros({2, 4});
  closer.logvar = torch::zeros({2, 4});
  const DroLosses off = dro_losses(closer, batch, set.link_groups(), LossWeights{});
  EXPECT_NEAR(off.l1.item<double>(), 0.01, 2e-4);
  EXPECT_GT(off.se3.item<double>(), 1e-5);
  EXPECT_EQ(off.kl.item<double>(), 0.0);  // the prior itself
  // Depth, by brute force in double: the target points' depth below their nearest object point's normal
  // (the bases 5 cm from the centres sink some points into the spheres).
  double expected = 0;
  for (int b = 0; b < 2; ++b) {
    const Points3 robot = to_points(batch.target_robot[b]), object = to_points(batch.object[b]),
                  normals = to_points(batch.object_normals[b]);
    for (int i = 0; i < robot.rows(); ++i) {
      Eigen::Index nearest;
      (object.rowwise() - robot.row(i)).rowwise().squaredNorm().minCoeff(&nearest);
      expected += std::max(0.0, (object.row(nearest) - robot.row(i)).dot(normals.row(nearest)));
    }
  }
  expected /= 2.0 * kPoints;
  EXPECT_GT(expected, 1e-4);
  EXPECT_NEAR(at_target.depth.item<double>(), expected, 1e-5);
}

TEST(Training, StepsLowerTheLossOnAFixedBatchWithEveryTerm) {
  const HandModel hand = demo_hand();
  const DroTrainingSet set = sphere_set(hand, 1, small_data());
  torch::manual_seed(0);
  DroNet model(tiny_config());
  torch::optim::Adam adam(model->parameters(), torch::optim::AdamOptions(1e-3));
  const TrainingBatch batch = set.batch({0, 1, 2, 3}, 0);
  double first = 0, last = 0;
  for (int step = 0; step < 8; ++step) {
    torch::manual_seed(100 + step);
    const DroNetOutput output = model->forward(batch.robot, batch.object, batch.target_robot);
    const DroLosses losses = dro_losses(output, batch, set.link_groups(), LossWeights{});
    adam.zero_grad();
    losses.total.backward();
    for (const torch::Tensor& p : model->parameters())
      ASSERT_TRUE(torch::isfinite(p.grad()).all().item<bool>());
    (step == 0 ? first : last) = losses.total.item<double>();
    adam.step();
  }
  EXPECT_LT(last, 0.7 * first) << "first " << first << " last " << last;
}

TEST(Training, AResumedRunEqualsOneThatNeverStopped) {
  const HandModel hand = demo_hand();
  const DroTrainingSet set = sphere_set(hand, 2, small_data());
  TrainOptions options;
  options.batch_size = 3;
  options.seed = 4;
  options.validation_grasps = 2;
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("dexsynth_resume_" + std::to_string(::getpid()) + ".pt");

  DroTrainer straight(set, tiny_config(), options);
  std::vector<StepRecord> records;
  for (int s = 0; s < 7; ++s) records.push_back(straight.step());  // 21 examples: crosses an epoch (14)
  EXPECT_EQ(records.back().epoch, 1);

  {
    DroTrainer first(set, tiny_config(), options);
    for (int s = 0; s < 4; ++s) first.step();
    first.save(file);
  }
  DroTrainer resumed(set, tiny_config(), options);
  resumed.resume(file);
  EXPECT_EQ(resumed.steps_done(), 4);
  for (int s = 4; s < 7; ++s) {
    const StepRecord record = resumed.step();
    EXPECT_EQ(record.step, records[s].step);
    EXPECT_EQ(record.total, records[s].total) << "step " << s + 1;
  }
  const auto a = straight.model()->named_parameters(), b = resumed.model()->named_parameters();
  for (const auto& item : a) EXPECT_TRUE(torch::equal(item.value(), b[item.key()])) << item.key();
  const auto buffers_a = straight.model()->named_buffers(), buffers_b = resumed.model()->named_buffers();
  for (const auto& item : buffers_a)
    EXPECT_TRUE(torch::equal(item.value(), buffers_b[item.key()])) << item.key();
  const Evaluation evaluation = resumed.evaluate();
  EXPECT_EQ(evaluation.grasps, 2);
  EXPECT_TRUE(std::isfinite(evaluation.prior_l1));

  // The model file loads for inference with its configuration and history; without the optimiser's
  // state it cannot be resumed from.
  resumed.save(file, /*with_optimizer=*/false);
  EXPECT_THROW(DroTrainer(set, tiny_config(), options).resume(file), InputError);
  const LoadedModel loaded = load_model(file);
  EXPECT_EQ(loaded.info.step, 7);
  EXPECT_EQ(loaded.info.config.points, kPoints);
  EXPECT_EQ(loaded.info.hand_name, hand.name());
  EXPECT_EQ(loaded.info.validate_objects, set.split().validate);
  for (const auto& item : b)
    EXPECT_TRUE(torch::equal(item.value(), loaded.model->named_parameters()[item.key()]));

  // Another run's options are refused, by name.
  TrainOptions other = options;
  other.learning_rate = 2e-4;
  DroTrainer mismatched(set, tiny_config(), other);
  try {
    mismatched.resume(file);
    ADD_FAILURE() << "a run with another learning rate resumed";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("train.learning_rate"), std::string::npos) << error.what();
  }
  std::filesystem::remove(file);
  // Not a model file.
  std::ofstream(file) << "not a torch archive";
  EXPECT_THROW(load_model(file), InputError);
  std::filesystem::remove(file);
  EXPECT_THROW(load_model(file), InputError);
}

TEST(Inference, PredictsOneMatrixPerGraspOnTheObjectsOwnSamplesIndependentlyOfTheCountChunksAndThreads) {
  const HandModel hand = demo_hand();
  LoadedModel model;
  model.info.config = tiny_config();
  model.info.data = small_data();
  torch::manual_seed(3);
  model.model = DroNet(model.info.config);
  Random random(5);
  const SurfaceSamples surface = sample_surface(Shape::sphere(0.04), model.info.data.object_samples, random);
  const PredictedMatrices three = predict_matrices(model, hand, surface, 3, 9);
  const PredictedMatrices ten = predict_matrices(model, hand, surface, 10, 9);  // two batches of inputs
  ASSERT_EQ(three.distances.size(), 3u);
  ASSERT_EQ(ten.distances.size(), 10u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(three.distances[i], ten.distances[i]) << "grasp " << i;
    EXPECT_EQ(three.object_W[i], ten.object_W[i]);
  }
  for (size_t i = 0; i < ten.distances.size(); ++i) {
    EXPECT_EQ(ten.distances[i].rows(), kPoints);
    EXPECT_EQ(ten.distances[i].cols(), kPoints);
    EXPECT_TRUE((ten.distances[i].array() > 0).all());  // softplus
    // Without noise, every object point is one of the object's own samples.
    for (Eigen::Index j = 0; j < ten.object_W[i].rows(); ++j)
      EXPECT_LT((surface.points.rowwise() - ten.object_W[i].row(j)).rowwise().norm().minCoeff(), 1e-7);
  }
  // On 2 threads: the same matrices.
  const PredictedMatrices threaded = predict_matrices(model, hand, surface, 10, 9, 0, /*threads=*/2);
  for (size_t i = 0; i < 10; ++i) EXPECT_EQ(threaded.distances[i], ten.distances[i]) << "grasp " << i;
  // Grasps 4 to 9 as a chunk of their own: what the whole run predicted for them.
  const PredictedMatrices chunk = predict_matrices(model, hand, surface, 6, 9, /*first_index=*/4);
  ASSERT_EQ(chunk.distances.size(), 6u);
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(chunk.distances[i], ten.distances[4 + i]) << "grasp " << 4 + i;
    EXPECT_EQ(chunk.object_W[i], ten.object_W[4 + i]);
  }
  // Another seed, other robot inputs and latents: other matrices.
  const PredictedMatrices other = predict_matrices(model, hand, surface, 1, 10);
  EXPECT_GT((other.distances[0] - three.distances[0]).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_THROW(predict_matrices(model, hand, surface, 0, 9), InputError);
}

}  // namespace
}  // namespace dexsynth::learning
