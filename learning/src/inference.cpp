#include "dexsynth/learning/inference.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <tbb/task_arena.h>
#include <Eigen/Geometry>

#include "dexsynth/core/error.h"
#include "dexsynth/core/hash.h"
#include "dexsynth/core/parallel.h"
#include "dexsynth/dro/refine.h"

namespace dexsynth::learning {

PredictedMatrices predict_matrices(const LoadedModel& model, const HandModel& hand,
                                   const SurfaceSamples& surface, int count, std::uint64_t seed,
                                   std::uint64_t first_index, int threads) {
  require_input(count > 0, "predict: the number of grasps must be > 0");
  TrainingDataOptions data = model.info.data;
  data.object_noise = 0.0;
  data.validate_fraction = 0.0;
  TrainingObject object{"predicted", false, surface};
  std::vector<TrainingExample> examples;
  for (int i = 0; i < count; ++i) {
    const std::uint64_t grasp = first_index + static_cast<std::uint64_t>(i);
    Random random(split_seed(split_seed(seed, 0x9e0000ULL), grasp));
    Eigen::VectorXd q = hand.independent_from_full(hand.canonical_full_configuration());
    const Eigen::Quaterniond orientation(
        Eigen::AngleAxisd(2 * std::numbers::pi * random.uniform(), random.unit_vector()));
    // Only the orientation reaches the network (the robot cloud is centred); the position sets the
    // approach the initial turn is orthogonal to.
    q.head<3>() = 0.2 * (orientation * Eigen::Vector3d::UnitZ());
    q.segment<3>(3) = orientation.toRotationMatrix().eulerAngles(0, 1, 2);
    examples.push_back({0, hand.full_from_independent(q)});
  }
  const DroTrainingSet set(hand, {object}, examples, data);
  DroNet network = model.model;
  network->eval();
  PredictedMatrices predicted;
  predicted.distances.resize(count);
  predicted.object_W.resize(count);
  // Grasp by grasp: each draws from its own seeds and its own generator, so any thread count gives the same
  // matrices; eval() has frozen BatchNorm, so the forward passes share nothing they write.
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  arena.execute([&] {
    parallel_for_each_index(0, count, [&](int i) {
      torch::NoGradGuard no_grad;  // per thread
      const TrainingBatch batch = set.batch({i}, seed, first_index);
      const DroNetOutput output = network->forward(
          batch.robot, batch.object, {}, split_seed(seed, first_index + static_cast<std::uint64_t>(i)));
      const torch::Tensor cloud = batch.object[0].to(torch::kFloat64).contiguous();
      Points3 object_W(cloud.size(0), 3);
      std::copy(cloud.data_ptr<double>(), cloud.data_ptr<double>() + cloud.numel(), object_W.data());
      predicted.distances[i] = to_eigen_matrix(output.matrix[0]);
      predicted.object_W[i] = std::move(object_W);
    });
  });
  return predicted;
}

SurfaceSamples network_surface_samples(const LoadedModel& model, const ObjectModel& object,
                                       std::uint64_t seed) {
  Random random(split_seed(seed, fnv1a(object.name())));
  return object.sample_surface(model.info.data.object_samples, random);
}

HandModel hand_at_cloud_size(const std::filesystem::path& urdf, int points) {
  HandModelOptions options;
  options.point_cloud_size = points;
  return HandModel::from_urdf(urdf, options);
}

HandModel hand_for_model(const LoadedModel& model, const std::filesystem::path& model_file,
                         const std::filesystem::path& urdf) {
  HandModel hand = hand_at_cloud_size(urdf, static_cast<int>(model.info.config.points));
  require_input(hand.name() == model.info.hand_name,
                "model '" + model_file.string() + "' was trained on hand '" + model.info.hand_name +
                    "', not on '" + hand.name() + "' (" + urdf.string() + ")");
  return hand;
}

NetworkStarts::NetworkStarts(const std::filesystem::path& model_file, const std::filesystem::path& hand_urdf,
                             int threads)
    : threads_(threads),
      model_(load_model(model_file)),
      hand_(hand_for_model(model_, model_file, hand_urdf)) {}

std::vector<Eigen::VectorXd> NetworkStarts::operator()(const ObjectModel& object, std::uint64_t seed,
                                                       std::uint64_t first_index, int count) const {
  const PredictedMatrices predicted = predict_matrices(
      model_, hand_, network_surface_samples(model_, object, seed), count, seed, first_index, threads_);
  const dro::RefineOptions defaults;  // the multilateration and recovery that `refine` uses
  std::vector<Eigen::VectorXd> starts(count);
  tbb::task_arena arena(threads_ > 0 ? threads_ : tbb::task_arena::automatic);
  arena.execute([&] {
    parallel_for_each_index(0, count, [&](int i) {
      const Points3 points_W =
          dro::multilaterate(predicted.distances[i], predicted.object_W[i], defaults.multilateration);
      starts[i] = dro::recover_pose(hand_, points_W, {}, defaults.recovery, defaults.synthesis).q_full;
    });
  });
  return starts;
}

}  // namespace dexsynth::learning
