#include "dexsynth/dataset/shard.h"

#include <cstdlib>

#include "dexsynth/core/error.h"

#ifdef DEXSYNTH_HAVE_MPI
#include <mpi.h>
#endif

namespace dexsynth {

Shard Shard::parse(const std::string& text) {
  const size_t slash = text.find('/');
  const std::string rule = "--shard '" + text + "': expected i/N with 0 <= i < N (e.g. 0/4)";
  require_input(slash != std::string::npos && slash > 0 && slash + 1 < text.size(), rule);
  const std::string index = text.substr(0, slash), count = text.substr(slash + 1);
  require_input(index.find_first_not_of("0123456789") == std::string::npos &&
                    count.find_first_not_of("0123456789") == std::string::npos,
                rule);
  Shard shard{std::stoi(index), std::stoi(count)};
  require_input(shard.count >= 1 && shard.index < shard.count, rule);
  return shard;
}

bool ProcessGroup::launched_by_mpi() {
  for (const char* variable : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "MPI_LOCALNRANKS"}) {
    const char* value = std::getenv(variable);
    if (value && std::atoi(value) > 1) return true;
  }
  return false;
}

ProcessGroup::ProcessGroup() {
  if (!launched_by_mpi()) return;
#ifdef DEXSYNTH_HAVE_MPI
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);  // only this thread calls MPI
  initialised_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
#else
  throw InputError(
      "launched by mpirun with several ranks, but this dexsynth was built without MPI (configure with "
      "-DDEXSYNTH_WITH_MPI=ON), so every rank would do all the work: use --shard i/N instead");
#endif
}

ProcessGroup::~ProcessGroup() {
#ifdef DEXSYNTH_HAVE_MPI
  if (initialised_) MPI_Finalize();
#endif
}

ProcessGroup& ProcessGroup::world() {
  static ProcessGroup group;
  return group;
}

void ProcessGroup::barrier() {
#ifdef DEXSYNTH_HAVE_MPI
  if (initialised_) MPI_Barrier(MPI_COMM_WORLD);
#endif
}

}  // namespace dexsynth
