// The C++ side of bench/python/bench_refine.py: dro::refine_batch on the rough grasps of a grasp file, timed
// the same way the Python side times dexsynth.refine (wall clock around the call, median of REPS).
// Usage: dexsynth_refine_bench HAND.urdf OBJECT SEED GRASPS.h5 REPS THREADS
// Prints one line: "cpp_median_s=<s> n=<grasps> first_q0=<bits of q[0][0]>" (the bits check that both sides
// refined the same inputs to the same result).

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "dexsynth/dataset/synthesis_table.h"
#include "dexsynth/dro/refine.h"
#include "dexsynth/io/grasp_file.h"

int main(int argc, char** argv) {
  using namespace dexsynth;
  if (argc != 7) {
    std::cerr << "usage: dexsynth_refine_bench HAND.urdf OBJECT SEED GRASPS.h5 REPS THREADS\n";
    return 2;
  }
  const HandModel hand = HandModel::from_urdf(argv[1]);
  const std::uint64_t seed = std::stoull(argv[3]);
  const SynthesisTarget target = load_synthesis_target(argv[2], "default", seed);
  const GraspSet grasps = read_grasp_file(argv[4]);
  const int reps = std::stoi(argv[5]);
  std::vector<dro::RefineInput> inputs;
  for (Eigen::Index i = 0; i < grasps.q.rows(); ++i)
    inputs.push_back(dro::RefineInput::configuration(grasps.q.row(i).transpose()));
  dro::RefineOptions options;
  options.synthesis.seed = seed;
  options.synthesis.threads = std::stoi(argv[6]);
  std::vector<double> seconds;
  dro::RefineResult result;
  for (int r = 0; r < reps; ++r) {
    const auto begin = std::chrono::steady_clock::now();
    result = dro::refine_batch(hand, target.view(), inputs, options);
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count());
  }
  std::sort(seconds.begin(), seconds.end());
  std::uint64_t bits = 0;
  std::memcpy(&bits, &result.grasps[0].grasp.q_full[0], sizeof bits);
  std::cout << "cpp_median_s=" << seconds[seconds.size() / 2] << " n=" << inputs.size() << " first_q0=" << bits
            << "\n";
  return 0;
}
