// The learned D(R,O) network's costs (docs/LEARNING.md, docs/BENCHMARKS.md): one training step of the
// small configuration (batch 8, every loss; and with the L1 loss alone, to price the recovery losses),
// the batch's data alone, a prior-latent forward pass of one grasp, and predict_matrices of 8 grasps. The
// LEAP right hand (256-point cloud) on the ContactDB apple's surface samples, grasps at random base
// poses. Arguments: libtorch threads, OpenBLAS threads (2 is OpenBLAS's default here, one per core: the
// baseline).

#include <benchmark/benchmark.h>

#include "bench_support.h"
#include "dexsynth/dataset/synthesis_table.h"
#include "dexsynth/geometry/object_model.h"
#include "dexsynth/learning/inference.h"
#include "dexsynth/learning/training.h"

namespace dexsynth::bench {
namespace {

using namespace dexsynth::learning;

struct NetScene {
  HandModel hand;
  SurfaceSamples surface;
  std::unique_ptr<DroTrainingSet> data;
};

const NetScene& net_scene() {
  static const std::unique_ptr<NetScene> scene = [] {
    HandModelOptions options;
    options.point_cloud_size = static_cast<int>(DroNetConfig::small().points);
    HandModel hand =
        HandModel::from_urdf(shared_assets() / "hands" / "leap_hand" / "leap_hand_right.urdf", options);
    ObjectOptions object_options;
    object_options.build_grid = false;
    const ObjectModel apple = load_object_model(
        (shared_assets() / "objects" / "contactdb" / "apple" / "apple.stl").string(), object_options);
    Random random(1);
    TrainingDataOptions data;
    SurfaceSamples surface = apple.sample_surface(data.object_samples, random);
    std::vector<TrainingExample> examples;
    for (int i = 0; i < 64; ++i) {
      Eigen::VectorXd q = hand.canonical_full_configuration();
      q.head<3>() = 0.12 * random.unit_vector();
      for (int k = 3; k < 6; ++k) q[k] = random.uniform(-3.0, 3.0);
      examples.push_back({i % 2, q});
    }
    // Two copies of the apple, so that the split leaves one to train on.
    std::vector<TrainingObject> objects = {{"contactdb+apple", false, surface},
                                           {"contactdb+apple2", false, surface}};
    data.validate_fraction = 0.0;
    auto made = std::make_unique<NetScene>(NetScene{hand, surface, nullptr});
    made->data = std::make_unique<DroTrainingSet>(made->hand, objects, examples, data);
    return made;
  }();
  return *scene;
}

// libtorch / OpenBLAS threads: 1 or 2 each; wall times (the threads are the question).
void every_thread_split(benchmark::internal::Benchmark* benchmark) {
  for (const int blas : {1, 2})
    for (const int torch_threads : {1, 2}) benchmark->Args({torch_threads, blas});
  benchmark->Unit(benchmark::kMillisecond)->UseRealTime();
}

void train_step(benchmark::State& state, const LossWeights& weights) {
  set_compute_threads(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  TrainOptions options;
  options.weights = weights;
  DroTrainer trainer(*net_scene().data, DroNetConfig::small(), options);
  trainer.step();  // warm-up: the first step allocates
  for (auto _ : state) benchmark::DoNotOptimize(trainer.step());
  state.counters["grasps/s"] = benchmark::Counter(
      static_cast<double>(state.iterations() * options.batch_size), benchmark::Counter::kIsRate);
}

void BM_TrainStep(benchmark::State& state) { train_step(state, LossWeights{}); }
BENCHMARK(BM_TrainStep)->Apply(every_thread_split);

void BM_TrainStepL1Only(benchmark::State& state) { train_step(state, LossWeights{1.0, 0.0, 0.0, 0.0}); }
BENCHMARK(BM_TrainStepL1Only)->Args({2, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BatchData(benchmark::State& state) {
  const DroTrainingSet& data = *net_scene().data;
  uint64_t seed = 0;
  for (auto _ : state) benchmark::DoNotOptimize(data.batch({0, 2, 4, 6, 8, 10, 12, 14}, ++seed));
}
BENCHMARK(BM_BatchData)->Unit(benchmark::kMillisecond);

void BM_PriorForward(benchmark::State& state) {
  set_compute_threads(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  torch::manual_seed(0);
  DroNet model(DroNetConfig::small());
  model->eval();
  const TrainingBatch batch = net_scene().data->batch({0}, 1);
  torch::NoGradGuard no_grad;
  uint64_t seed = 0;
  for (auto _ : state) benchmark::DoNotOptimize(model->forward(batch.robot, batch.object, {}, ++seed));
}
BENCHMARK(BM_PriorForward)->Apply(every_thread_split);

void BM_PredictMatrices8(benchmark::State& state) {
  set_compute_threads(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  LoadedModel model;
  model.info.config = DroNetConfig::small();
  torch::manual_seed(0);
  model.model = DroNet(model.info.config);
  uint64_t seed = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(predict_matrices(model, net_scene().hand, net_scene().surface, 8, ++seed));
  state.counters["grasps/s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * 8), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PredictMatrices8)->Args({1, 1})->Args({1, 2})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace dexsynth::bench

BENCHMARK_MAIN();
