#pragma once
// `dexsynth dataset stats`: per object and in total, the grasp count, the paper's diversity measure (the
// mean over joint dimensions of the standard deviation of q), energy and contact quality, and for each
// protocol the file holds results of, its success rate and how many of the tested grasps were kept.

#include <map>
#include <string>
#include <vector>

#include "dexsynth/io/hdf5_table.h"

namespace dexsynth {

struct ProtocolCounts {
  long tested = 0, kept = 0;   ///< from objects/<protocol>_tested and _kept (the filter's input and output)
  long rows = 0, success = 0;  ///< rows of this file with results, and their successes
};

struct ObjectStats {
  std::string name;
  long grasps = 0;
  double diversity = 0.0;  ///< mean per-dimension std of q over this object's grasps (0 for < 2)
  double energy_median = 0.0, energy_p90 = 0.0;
  double contact_distance_median = 0.0, penetration_median = 0.0;  ///< m, NaN when absent
  std::map<std::string, ProtocolCounts> protocols;
};

struct DatasetStats {
  std::vector<ObjectStats> objects;
  ObjectStats total;  ///< diversity: the mean of the objects' (as the paper averages)
};

/// Throws InputError naming the missing dataset when `table` lacks q, object_index or objects/name.
DatasetStats dataset_stats(const Table& table);

std::string stats_markdown(const DatasetStats& stats);
std::string stats_csv(const DatasetStats& stats);

}  // namespace dexsynth
