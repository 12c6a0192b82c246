#pragma once
// Wall time and the calling thread's CPU time together: on a shared machine the CPU time is the steadier
// measure of what a piece of work costs (docs/BENCHMARKS.md quotes both).

#include <chrono>
#include <ctime>

namespace dexsynth {

class Stopwatch {
 public:
  Stopwatch() : wall_begin_(std::chrono::steady_clock::now()), cpu_begin_(thread_cpu_seconds()) {}

  double wall_seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_begin_).count();
  }
  double cpu_seconds() const { return thread_cpu_seconds() - cpu_begin_; }

  static double thread_cpu_seconds() {
    timespec now{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
    return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
  }

 private:
  std::chrono::steady_clock::time_point wall_begin_;
  double cpu_begin_;
};

}  // namespace dexsynth
