#pragma once
// `dexsynth dataset build`: N grasps per object for one hand, in chunks that survive a crash.
//
// The output folder holds run.json (the settings; a second start with other settings is refused),
// log.txt (one line per event, from every process), cache/ (distance grids), chunks/OBJECT/CCCC.h5 (one
// file per chunk of grasps, each written to a temporary file and renamed) and, once every chunk exists,
// grasps.h5 (docs/FORMAT.md). Starting the same command again after a crash or kill -9 skips the chunks
// that exist: nothing is lost or duplicated. Grasp g of object o has its seed from (seed, o's name, g),
// so the bytes of grasps.h5 do not depend on threads, shards, processes or chunk order.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dexsynth/dataset/object_set.h"
#include "dexsynth/dataset/shard.h"
#include "dexsynth/geometry/object_model.h"
#include "dexsynth/solver/synthesis.h"

namespace dexsynth {

using ChunkStarts = std::function<std::vector<Eigen::VectorXd>(const ObjectModel& object, std::uint64_t seed,
                                                               std::uint64_t first_index, int count)>;

struct BuildOptions {
  std::filesystem::path hand_urdf;
  std::vector<ObjectSource> objects;
  int grasps_per_object = 1000;
  int chunk_size = 100;  ///< grasps per chunk file (the unit of resumption and sharding)
  std::uint64_t seed = 0;
  std::string distance = "default";  ///< default|cached|exact|analytic (load_synthesis_target)
  bool solid_with_pieces = false;    ///< grasps made against the mesh united with its convex pieces
  /// Everything but num_grasps, seed and first_index, which each chunk sets; threads is per process.
  SynthesisOptions synthesis;
  /// Instead of the random initialiser (when set): the starts of a chunk's grasps
  /// (SynthesisOptions::initial_q_full) from the object, its seed, the chunk's first grasp and its size,
  /// e.g. a trained network's (learning::NetworkStarts). They must depend on nothing else, so that the
  /// bytes still do not depend on threads, shards or chunk order. run.json records `init` and the hash of
  /// `init_file` (the model), so a run is not resumed with other starts.
  ChunkStarts starts;
  std::string init = "random";
  std::filesystem::path init_file;
  Shard shard;
  bool merge = true;  ///< write grasps.h5 when this process finds every chunk present
};

struct BuildReport {
  long chunks_total = 0;    ///< of the whole run
  long chunks_owned = 0;    ///< by this shard
  long chunks_present = 0;  ///< of those, already there when this process started
  long chunks_written = 0;  ///< by this process
  long grasps_written = 0;
  std::vector<std::string> failed_objects;  ///< "name: reason", skipped
  bool merged = false;
  std::filesystem::path dataset;  ///< grasps.h5 once merged
  double seconds = 0.0;
};

/// Called with (grasps done, grasps owned by this shard, current object's name); serialised.
using BuildProgress = std::function<void(long, long, const std::string&)>;

/// Runs (or resumes) the build into `directory`. Throws InputError for bad options, an unwritable
/// folder or a folder holding a run with other settings; an object that fails to load is logged,
/// recorded and skipped.
BuildReport build_dataset(const BuildOptions& options, const std::filesystem::path& directory,
                          const BuildProgress& progress = {});

/// Writes directory/grasps.h5 from the chunks when every chunk is present (or its object failed); else
/// returns false and, in `missing`, what is missing.
bool merge_dataset(const std::filesystem::path& directory, std::string* missing = nullptr);

/// The chunk file of object `object_index` and chunk `chunk` (exposed for tests).
std::filesystem::path chunk_path(const std::filesystem::path& directory, int object_index,
                                 const std::string& object_name, int chunk);

}  // namespace dexsynth
