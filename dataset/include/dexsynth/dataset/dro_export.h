#pragma once
// `dexsynth dataset export --format dro`: a dataset in the layout the D(R,O) Grasp code's loader reads
// (its `data/` folder). This part writes what needs dexsynth's object models: the object split, each
// object's mesh as data_urdf/object/COLLECTION/NAME/NAME.stl, and each object's fixed point cloud;
// scripts/export_dro.py then writes the torch files (cmap_dataset.pt, PointCloud/object/...pt) and the
// split's JSON (docs/DATASET.md, "Export").

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "dexsynth/io/hdf5_table.h"

namespace dexsynth {

/// Which objects a learned model trains on and which it is evaluated on (unseen objects).
struct ObjectSplit {
  std::vector<std::string> train, validate;  ///< each sorted by name
};

/// `validate_fraction` of `names` (rounded to the nearest count; at least one and never all when there are
/// two or more names and the fraction is positive; none for a single name) go to `validate`: those whose
/// hash of (seed, name) is smallest, so the order of `names` does not matter. Throws InputError for a
/// fraction outside [0, 1) or repeated names.
ObjectSplit split_objects(const std::vector<std::string>& names, double validate_fraction,
                          std::uint64_t seed);

struct DroExportOptions {
  double validate_fraction = 0.125;  ///< CMapDataset's split keeps about one object in eight unseen
  std::uint64_t seed = 0;            ///< of the split and of the point clouds
  int cloud_points = 512;            ///< per object, farthest-point sampled from `cloud_samples`
  int cloud_samples = 65536;         ///< uniform area samples, as the D(R,O) loader draws from the mesh
};

/// The objects of `dataset` (a dataset file as read: objects/name, objects/source, objects/status) that
/// loaded ("ok"), split by `options`; for each, `folder`/data_urdf/object/C/N/N.stl (its mesh in the
/// frame its q are expressed in) and one table `objects_file` with `name` (string), `validate` (uint8)
/// and `cloud` (objects x cloud_points rows of x, y, z, nx, ny, nz, object by object). Throws InputError
/// naming the object whose source cannot be loaded.
ObjectSplit write_dro_objects(const Table& dataset, const DroExportOptions& options,
                              const std::filesystem::path& folder, const std::filesystem::path& objects_file);

}  // namespace dexsynth
