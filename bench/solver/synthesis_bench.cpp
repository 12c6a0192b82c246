// Grasp synthesis throughput and quality per refinement solver, on real hands and a real object, one
// thread unless the name ends in _threads_N (those count grasps per second of wall time). Counters: grasps
// per second, median energy, median max contact distance and penetration (mm), median polish CPU ms.

#include <algorithm>
#include <map>
#include <memory>

#include <benchmark/benchmark.h>

#include "apple_scene.h"

namespace dexsynth::bench {
namespace {

const AppleScene& scene(const std::string& hand_path) { return apple_scene(hand_path); }

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values.empty() ? 0.0 : values[values.size() / 2];
}

void run(benchmark::State& state, const std::string& hand_path, RefinementSolver solver,
         const std::string& algorithm, int explore_steps, bool link_penetration = false,
         IpoptLinearSolver linear_solver = IpoptLinearSolver::kDenseLdl, int threads = 1,
         double wrench_resistance = 0.0, double retry_wrench = RetryOptions{}.max_wrench_resistance) {
  const AppleScene& s = scene(hand_path);
  SynthesisOptions options;
  options.num_grasps = 16;
  options.threads = threads;
  options.ipopt.linear_solver = linear_solver;
  options.solver = solver;
  options.nlopt.algorithm = algorithm;
  options.explorer.steps = explore_steps;
  options.link_penetration = link_penetration;
  options.weights.wrench_resistance = wrench_resistance;  // explicit: the rows compare with and without
  options.retry.max_wrench_resistance = retry_wrench;
  std::vector<double> energy, distance, penetration, polish_ms, iterations;
  double attempts = 0.0;
  std::uint64_t seed = 0;
  for (auto _ : state) {
    options.seed = seed++;
    const SynthesisResult result = synthesize(s.hand, SynthesisObject{*s.field, s.surface}, options);
    for (const SynthesizedGrasp& grasp : result.grasps) {
      energy.push_back(grasp.energy);
      distance.push_back(1000 * grasp.max_contact_distance);
      penetration.push_back(1000 * grasp.max_penetration);
      polish_ms.push_back(1000 * grasp.summary.cpu_seconds);
      iterations.push_back(grasp.summary.iterations);
      attempts += grasp.attempts;
    }
  }
  state.counters["grasps_per_s"] = benchmark::Counter(16.0 * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["attempts_per_grasp"] = attempts / std::max<double>(1.0, static_cast<double>(energy.size()));
  state.counters["median_energy"] = median(energy);
  state.counters["median_contact_mm"] = median(distance);
  state.counters["median_penetration_mm"] = median(penetration);
  state.counters["median_polish_ms"] = median(polish_ms);  // CPU time of the refinement alone
  state.counters["median_iterations"] = median(iterations);
  std::vector<double> per_iteration;
  for (size_t i = 0; i < polish_ms.size(); ++i)
    if (iterations[i] > 0) per_iteration.push_back(polish_ms[i] / iterations[i]);
  state.counters["median_ms_per_iteration"] = median(per_iteration);
}

const char* kAllegro = "allegro_hand/allegro_hand_left.urdf";

BENCHMARK_CAPTURE(run, allegro_slsqp, kAllegro, RefinementSolver::kNlopt, "LD_SLSQP", 200)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, allegro_slsqp_link_penetration, kAllegro, RefinementSolver::kNlopt, "LD_SLSQP", 200,
                  true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, allegro_slsqp_link_penetration_wrench, kAllegro, RefinementSolver::kNlopt, "LD_SLSQP",
                  200, true, IpoptLinearSolver::kDenseLdl, 1, 10.0)
    ->Unit(benchmark::kMillisecond);
// The defaults without the wrench retry (--retry-wrench 0): what the retry costs.
BENCHMARK_CAPTURE(run, allegro_slsqp_link_penetration_wrench_no_wrench_retry, kAllegro,
                  RefinementSolver::kNlopt, "LD_SLSQP", 200, true, IpoptLinearSolver::kDenseLdl, 1, 10.0, 0.0)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, allegro_lbfgs, kAllegro, RefinementSolver::kNlopt, "LD_LBFGS", 200)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, allegro_ipopt, kAllegro, RefinementSolver::kIpopt, "", 200)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(4);
BENCHMARK_CAPTURE(run, allegro_ipopt_mumps, kAllegro, RefinementSolver::kIpopt, "", 200, false,
                  IpoptLinearSolver::kMumps)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(4);
BENCHMARK_CAPTURE(run, allegro_explore_only_200, kAllegro, RefinementSolver::kExploreOnly, "", 200)
    ->Unit(benchmark::kMillisecond);
// The DexGraspNet-style baseline: annealing alone, run ten times longer.
BENCHMARK_CAPTURE(run, allegro_explore_only_2000, kAllegro, RefinementSolver::kExploreOnly, "", 2000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, barrett_slsqp, "barrett_hand/bhand_model.urdf", RefinementSolver::kNlopt, "LD_SLSQP",
                  200)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, barrett_slsqp_link_penetration, "barrett_hand/bhand_model.urdf",
                  RefinementSolver::kNlopt, "LD_SLSQP", 200, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, barrett_ipopt, "barrett_hand/bhand_model.urdf", RefinementSolver::kIpopt, "", 200)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(4);
BENCHMARK_CAPTURE(run, barrett_ipopt_mumps, "barrett_hand/bhand_model.urdf", RefinementSolver::kIpopt, "",
                  200, false, IpoptLinearSolver::kMumps)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(4);
BENCHMARK_CAPTURE(run, shadow_slsqp, "shadow_hand/shadow_hand_right.urdf", RefinementSolver::kNlopt,
                  "LD_SLSQP", 200)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, shadow_slsqp_link_penetration, "shadow_hand/shadow_hand_right.urdf",
                  RefinementSolver::kNlopt, "LD_SLSQP", 200, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, shadow_ipopt, "shadow_hand/shadow_hand_right.urdf", RefinementSolver::kIpopt, "", 200)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(4);
BENCHMARK_CAPTURE(run, shadow_ipopt_mumps, "shadow_hand/shadow_hand_right.urdf", RefinementSolver::kIpopt, "",
                  200, false, IpoptLinearSolver::kMumps)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(4);
BENCHMARK_CAPTURE(run, leap_slsqp, "leap_hand/leap_hand_right.urdf", RefinementSolver::kNlopt, "LD_SLSQP",
                  200)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, leap_slsqp_link_penetration, "leap_hand/leap_hand_right.urdf",
                  RefinementSolver::kNlopt, "LD_SLSQP", 200, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, leap_slsqp_link_penetration_wrench, "leap_hand/leap_hand_right.urdf",
                  RefinementSolver::kNlopt, "LD_SLSQP", 200, true, IpoptLinearSolver::kDenseLdl, 1, 10.0)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, leap_slsqp_link_penetration_wrench_no_wrench_retry, "leap_hand/leap_hand_right.urdf",
                  RefinementSolver::kNlopt, "LD_SLSQP", 200, true, IpoptLinearSolver::kDenseLdl, 1, 10.0, 0.0)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run, leap_ipopt, "leap_hand/leap_hand_right.urdf", RefinementSolver::kIpopt, "", 200)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(4);
BENCHMARK_CAPTURE(run, leap_ipopt_mumps, "leap_hand/leap_hand_right.urdf", RefinementSolver::kIpopt, "", 200,
                  false, IpoptLinearSolver::kMumps)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(4);

// What the closing poses (solver/closing_poses.h) add to each grasp: 16 grasps made once without them, then
// their pre-grasp and squeeze alone, per second; against the same hand's *_slsqp_link_penetration rate.
void closing_poses_only(benchmark::State& state, const std::string& hand_path) {
  const AppleScene& s = scene(hand_path);
  SynthesisOptions options;
  options.num_grasps = 16;
  options.threads = 1;
  options.closing_poses.pregrasp_distance = 0.0;
  const SynthesisResult result = synthesize(s.hand, SynthesisObject{*s.field, s.surface}, options);
  const ContactCandidates candidates = synthesis_contact_candidates(s.hand, options);
  double worst_error = 0.0;
  for (auto _ : state)
    for (const SynthesizedGrasp& grasp : result.grasps) {
      const ClosingPoses poses = closing_poses(s.hand, *s.field, grasp.q_full,
                                               candidates.select(grasp.contacts), ClosingPoseOptions{});
      worst_error = std::max(worst_error, poses.max_offset_error);
      benchmark::DoNotOptimize(poses.q_squeeze.data());
    }
  state.counters["grasps_per_s"] = benchmark::Counter(16.0 * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["max_offset_error_mm"] = 1000 * worst_error;
}
BENCHMARK_CAPTURE(closing_poses_only, allegro, kAllegro)->Unit(benchmark::kMillisecond)->Iterations(20);
BENCHMARK_CAPTURE(closing_poses_only, leap, "leap_hand/leap_hand_right.urdf")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(20);

// Scaling: the same 4 x 16 grasps on 1 and 2 threads, per second of wall time (issue 19). Ipopt's rows run a
// fixed 4 iterations (seeds 0 to 3), so that the dense and MUMPS rows and both thread counts polish the
// same grasps.
#define DEXSYNTH_SCALING(name, solver, algorithm, linear_solver)                                      \
  BENCHMARK_CAPTURE(run, name##_threads_1, kAllegro, solver, algorithm, 200, false, linear_solver, 1) \
      ->Unit(benchmark::kMillisecond)                                                                 \
      ->Iterations(4)                                                                                 \
      ->UseRealTime();                                                                                \
  BENCHMARK_CAPTURE(run, name##_threads_2, kAllegro, solver, algorithm, 200, false, linear_solver, 2) \
      ->Unit(benchmark::kMillisecond)                                                                 \
      ->Iterations(4)                                                                                 \
      ->UseRealTime()
DEXSYNTH_SCALING(allegro_slsqp, RefinementSolver::kNlopt, "LD_SLSQP", IpoptLinearSolver::kDenseLdl);
DEXSYNTH_SCALING(allegro_ipopt, RefinementSolver::kIpopt, "", IpoptLinearSolver::kDenseLdl);
DEXSYNTH_SCALING(allegro_ipopt_mumps, RefinementSolver::kIpopt, "", IpoptLinearSolver::kMumps);

}  // namespace
}  // namespace dexsynth::bench

BENCHMARK_MAIN();
