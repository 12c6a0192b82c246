// The cost of one evaluation of each energy term, residuals and Jacobian, at grasps of real hands on the
// ContactDB apple (its cached distance grid, as `generate` uses). The grasps are the explored ones of a
// seeded synthesis (no refinement), so the contacts sit near the surface as they do during a solve. The
// rows to compare: wrench_resistance against the whole default energy without it (energy_default).

#include <map>
#include <memory>

#include <benchmark/benchmark.h>

#include "apple_scene.h"
#include "dexsynth/energies/grasp_energy.h"

namespace dexsynth::bench {
namespace {

struct TermScene {
  const AppleScene* scene = nullptr;
  GraspEnergy energy;
  std::vector<Eigen::VectorXd> q;  // independent coordinates of the explored grasps
  std::vector<std::vector<LinkPoint>> contacts;
};

const TermScene& term_scene(const std::string& hand_path) {
  static std::map<std::string, std::unique_ptr<TermScene>> cache;
  auto& entry = cache[hand_path];
  if (!entry) {
    const AppleScene& s = apple_scene(hand_path);
    SynthesisOptions options;
    options.num_grasps = 8;
    options.threads = 1;
    options.solver = RefinementSolver::kExploreOnly;
    options.weights.wrench_resistance = 10.0;  // present whatever the default, so that its row exists
    const SynthesisResult result = synthesize(s.hand, s.view(), options);
    const ContactCandidates candidates = synthesis_contact_candidates(s.hand, options);
    entry = std::make_unique<TermScene>(TermScene{
        &s, build_synthesis_energy(s.hand, s.view(), estimate_palm_frame(s.hand), options, nullptr), {}, {}});
    for (const SynthesizedGrasp& grasp : result.grasps) {
      entry->q.push_back(s.hand.independent_from_full(grasp.q_full));
      entry->contacts.push_back(candidates.select(grasp.contacts));
    }
  }
  return *entry;
}

/// One term's evaluate (residuals + Jacobian), cycling over the grasps; "" for the whole energy less the
/// wrench term.
void evaluate_term(benchmark::State& state, const std::string& hand_path, const std::string& term_name) {
  const TermScene& t = term_scene(hand_path);
  const HandModel& hand = t.scene->hand;
  std::vector<int> terms;
  for (int i = 0; i < t.energy.num_terms(); ++i)
    if (term_name.empty() ? t.energy.term(i).name() != "wrench_resistance"
                          : t.energy.term(i).name() == term_name)
      terms.push_back(i);
  if (terms.empty()) {
    state.SkipWithError(("no term " + term_name).c_str());
    return;
  }
  std::vector<HandData> data;
  for (size_t g = 0; g < t.q.size(); ++g) {
    data.emplace_back(hand);
    forward_kinematics(hand, data.back(), hand.full_from_independent(t.q[g]));
  }
  size_t g = 0;
  for (auto _ : state) {
    for (int i : terms) {
      const EnergyTerm& term = t.energy.term(i);
      const int rows = term.num_residuals(hand, static_cast<int>(t.contacts[g].size()));
      Eigen::VectorXd r(rows);
      Eigen::MatrixXd J(rows, hand.num_independent());
      Eigen::Ref<Eigen::MatrixXd> J_ref(J);
      term.evaluate(TermInput{hand, data[g], t.q[g], *t.scene->field, t.contacts[g]}, r, &J_ref);
      benchmark::DoNotOptimize(r.data());
      benchmark::DoNotOptimize(J.data());
    }
    g = (g + 1) % t.q.size();
  }
}

const char* kAllegro = "allegro_hand/allegro_hand_right.urdf";
const char* kShadow = "shadow_hand/shadow_hand_right.urdf";

BENCHMARK_CAPTURE(evaluate_term, allegro_energy_default, kAllegro, "")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(evaluate_term, allegro_wrench_resistance, kAllegro, "wrench_resistance")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(evaluate_term, allegro_force_closure, kAllegro, "force_closure")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(evaluate_term, shadow_energy_default, kShadow, "")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(evaluate_term, shadow_wrench_resistance, kShadow, "wrench_resistance")
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace dexsynth::bench

BENCHMARK_MAIN();
