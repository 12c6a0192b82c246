#pragma once
// Splitting a run's work units (chunks) over processes: shard i of N takes every chunk whose global
// index is i modulo N. Slurm-style job arrays pass --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT;
// MPI ranks are shards too (process_group.h).

#include <string>

namespace dexsynth {

struct Shard {
  int index = 0, count = 1;
  /// "i/N" with 0 <= i < N; throws InputError naming the rule broken.
  static Shard parse(const std::string& text);
  bool owns(long chunk) const { return chunk % count == index; }
  std::string describe() const { return std::to_string(index) + "/" + std::to_string(count); }
};

/// The processes of this run: an MPI world when launched by mpirun (and built with DEXSYNTH_WITH_MPI),
/// else this process alone. MPI is initialised on the first call and finalised at exit.
class ProcessGroup {
 public:
  static ProcessGroup& world();
  int rank() const { return rank_; }
  int size() const { return size_; }
  void barrier();
  /// Whether the environment says an MPI launcher started this process with more than one rank.
  static bool launched_by_mpi();
  ~ProcessGroup();

 private:
  ProcessGroup();
  int rank_ = 0, size_ = 1;
  bool initialised_ = false;
};

}  // namespace dexsynth
