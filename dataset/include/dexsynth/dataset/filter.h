#pragma once
// `dexsynth dataset filter`: every grasp of a dataset file through a physics protocol, keeping those
// that pass. Resumable like the build: results go to OUT.parts/OBJECT-PPPP.h5 (one file per part of an
// object's rows, renamed into place), and OUT is written from them once all exist.
//
// OUT holds the kept rows of every per-grasp dataset of the input (an earlier protocol's group
// included), the protocol's results in a group named after it (`paper/success`, `paper/displacement`,
// ...), `q_final` (the post-simulation q, base pose in the object's final frame), `object_pose_in_base`
// (the object's pose in the hand base frame at the end: x y z qw qx qy qz, the relative 6-D pose the
// paper stores), `source_row` (the row in the input), the object table with `objects/<protocol>_tested`
// and `objects/<protocol>_kept`, and the protocol's constants as attribute `<protocol>_protocol`.

#include <filesystem>
#include <functional>
#include <string>

#include "dexsynth/dataset/shard.h"
#include "dexsynth/sim/protocol.h"
#include "dexsynth/sim/validator.h"

namespace dexsynth {

enum class KeepRows {
  kFilter,   ///< the protocol's filter (paper: success and within 5 cm at the end; strict: success)
  kSuccess,  ///< the protocol's success
  kAll,      ///< every row, with its results (a test, not a filter)
};
KeepRows parse_keep_rows(const std::string& text);  ///< filter|success|all
const char* to_string(KeepRows keep);

struct FilterOptions {
  Protocol protocol = Protocol::paper();
  ValidateOptions validate;
  KeepRows keep = KeepRows::kFilter;
  int part_size = 250;  ///< grasps per part file
  /// Test only the first this many rows of each object (0: all): a sample, for a slow protocol on a big
  /// dataset. Rows beyond it are neither tested nor kept.
  long max_per_object = 0;
  std::filesystem::path hand_urdf;  ///< empty: the input's `hand_urdf` attribute
  Shard shard;
  int threads = 0;
  bool merge = true;
};

struct FilterReport {
  long parts_total = 0, parts_owned = 0, parts_present = 0, parts_written = 0;
  long tested = 0, kept = 0;  ///< over the whole input, once merged
  bool merged = false;
  double seconds = 0.0;
};

/// (grasps done, grasps owned by this shard, current object's name); serialised.
using FilterProgress = std::function<void(long, long, const std::string&)>;

FilterReport filter_dataset(const std::filesystem::path& input, const std::filesystem::path& output,
                            const FilterOptions& options, const FilterProgress& progress = {});

/// Writes `output` from the parts when all exist; else false with what is missing.
bool merge_filter(const std::filesystem::path& input, const std::filesystem::path& output,
                  const FilterOptions& options, FilterReport* report = nullptr,
                  std::string* missing = nullptr);

/// X_BO as x y z qw qx qy qz from a q_full whose first six values are the base pose in the object frame.
Eigen::Matrix<double, 7, 1> object_pose_in_base(const Eigen::VectorXd& q_full);

}  // namespace dexsynth
