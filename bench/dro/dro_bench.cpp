// D(R,O) matrix to recovered q and to refined grasp, per grasp on one thread, on real hands and the
// ContactDB apple (cached distance grid, as `generate` uses). Inputs: exact matrices of synthesised grasps
// with 2 mm Gaussian noise on every entry (a learned model's matrix is not exact). The baseline, measured
// in the same run: `synthesize` of one grasp from scratch (initialiser, 200 annealing steps, SLSQP polish).

#include <algorithm>
#include <map>
#include <memory>

#include <benchmark/benchmark.h>

#include "apple_scene.h"
#include "dexsynth/dro/refine.h"

namespace dexsynth::bench {
namespace {

// The hand's apple scene with D(R,O) inputs: exact matrices of 16 synthesised grasps with 2 mm noise.
struct Scene {
  const AppleScene& apple;
  std::vector<dro::RefineInput> inputs;
  const HandModel& hand() const { return apple.hand; }
  SynthesisObject view() const { return apple.view(); }
};

const Scene& scene(const std::string& hand_path) {
  static std::map<std::string, std::unique_ptr<Scene>> cache;
  auto& entry = cache[hand_path];
  if (!entry) {
    const AppleScene& apple = apple_scene(hand_path);
    entry = std::unique_ptr<Scene>(new Scene{apple, {}});
    // The clouds continue the stream that drew the scene's surface samples.
    Random random(1);
    apple.object.sample_surface(4096, random);
    SynthesisOptions options;
    options.num_grasps = 16;
    options.seed = 11;
    const SynthesisResult grasps = synthesize(apple.hand, apple.view(), options);
    for (const SynthesizedGrasp& grasp : grasps.grasps) {
      const Points3 cloud = apple.object.sample_surface(512, random).points;
      Eigen::MatrixXd D = dro::exact_matrix(apple.hand, grasp.q_full, cloud);
      for (Eigen::Index i = 0; i < D.size(); ++i)
        D.data()[i] = std::max(0.0, D.data()[i] + 0.002 * random.normal());
      entry->inputs.push_back(dro::RefineInput::matrix(D, cloud));
    }
  }
  return *entry;
}

void recover(benchmark::State& state, const std::string& hand_path, dro::Multilateration method) {
  const Scene& s = scene(hand_path);
  dro::MultilaterationOptions options;
  options.method = method;
  size_t i = 0;
  for (auto _ : state) {
    const dro::RefineInput& input = s.inputs[i++ % s.inputs.size()];
    const dro::Recovery recovery =
        dro::recover_pose(s.hand(), dro::multilaterate(input.distances, input.object_W, options));
    benchmark::DoNotOptimize(recovery.q_full.data());
  }
}

void multilaterate_only(benchmark::State& state, const std::string& hand_path, dro::Multilateration method) {
  const Scene& s = scene(hand_path);
  dro::MultilaterationOptions options;
  options.method = method;
  size_t i = 0;
  for (auto _ : state) {
    const dro::RefineInput& input = s.inputs[i++ % s.inputs.size()];
    const Points3 points = dro::multilaterate(input.distances, input.object_W, options);
    benchmark::DoNotOptimize(points.data());
  }
}

/// Matrix to refined grasp: refine_batch over the inputs on one thread (setup shared), time per grasp.
/// `iterations`: of the robust multilateration (0: the default).
void refine_grasps(benchmark::State& state, const std::string& hand_path, dro::Multilateration method,
                   int iterations) {
  const Scene& s = scene(hand_path);
  dro::RefineOptions options;
  options.multilateration.method = method;
  if (iterations > 0) options.multilateration.iterations = iterations;
  options.synthesis.threads = 1;
  std::vector<double> gaps;
  for (auto _ : state) {
    const dro::RefineResult result = dro::refine_batch(s.hand(), s.view(), s.inputs, options);
    for (const dro::RefinedGrasp& g : result.grasps) gaps.push_back(1000 * g.grasp.max_contact_distance);
  }
  std::sort(gaps.begin(), gaps.end());
  state.SetItemsProcessed(state.iterations() * s.inputs.size());
  state.counters["ms_per_grasp"] =
      benchmark::Counter(static_cast<double>(state.iterations() * s.inputs.size()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["median_contact_mm"] = gaps.empty() ? 0.0 : gaps[gaps.size() / 2];
}

/// One refine() call per grasp (its own candidates and palm frame each time).
void refine_one(benchmark::State& state, const std::string& hand_path) {
  const Scene& s = scene(hand_path);
  size_t i = 0;
  for (auto _ : state) {
    const dro::RefinedGrasp g = dro::refine(s.hand(), s.view(), s.inputs[i++ % s.inputs.size()]);
    benchmark::DoNotOptimize(g.grasp.q_full.data());
  }
}

/// The baseline: one grasp synthesised from scratch, one thread.
void synthesize_one(benchmark::State& state, const std::string& hand_path) {
  const Scene& s = scene(hand_path);
  SynthesisOptions options;
  options.num_grasps = 1;
  options.threads = 1;
  std::uint64_t seed = 100;
  for (auto _ : state) {
    options.seed = seed++;
    const SynthesisResult result = synthesize(s.hand(), s.view(), options);
    benchmark::DoNotOptimize(result.grasps[0].q_full.data());
  }
}

void register_all() {
  for (const auto& [label, path] : std::vector<std::pair<std::string, std::string>>{
           {"allegro", "allegro_hand/allegro_hand_right.urdf"}, {"leap", "leap_hand/leap_hand_right.urdf"}}) {
    benchmark::RegisterBenchmark(("multilaterate/closed_form/" + label).c_str(), multilaterate_only, path,
                                 dro::Multilateration::kClosedForm)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("multilaterate/robust/" + label).c_str(), multilaterate_only, path,
                                 dro::Multilateration::kRobust)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("matrix_to_q/closed_form/" + label).c_str(), recover, path,
                                 dro::Multilateration::kClosedForm)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("matrix_to_q/robust/" + label).c_str(), recover, path,
                                 dro::Multilateration::kRobust)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("matrix_to_grasp/robust/" + label).c_str(), refine_grasps, path,
                                 dro::Multilateration::kRobust, 0)
        ->Unit(benchmark::kMillisecond);
    // The earlier default, for the ratio in the same run.
    benchmark::RegisterBenchmark(("matrix_to_grasp/robust_3_iterations/" + label).c_str(), refine_grasps,
                                 path, dro::Multilateration::kRobust, 3)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("matrix_to_grasp/closed_form/" + label).c_str(), refine_grasps, path,
                                 dro::Multilateration::kClosedForm, 0)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("matrix_to_grasp_single_call/" + label).c_str(), refine_one, path)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("baseline_synthesize_one/" + label).c_str(), synthesize_one, path)
        ->Unit(benchmark::kMillisecond);
  }
}

}  // namespace
}  // namespace dexsynth::bench

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  dexsynth::bench::register_all();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
