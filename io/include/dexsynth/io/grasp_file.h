#pragma once
// HDF5 grasp files: a 2-D float64 dataset `q` (n x num_full) with a string-list attribute `joint_names`,
// plus whatever per-grasp datasets and attributes a producer adds. Generic so that the dataset module
// can reuse it. Strings are variable-length UTF-8 (h5py reads them as str). Not thread-safe (HDF5 is
// not): use from one thread.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace dexsynth {

class HandModel;

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// The grasps a file holds.
struct GraspSet {
  Eigen::MatrixXd q;                     ///< n x num_full
  std::vector<std::string> joint_names;  ///< num_full names, the q_full order
  std::string hand, object;              ///< optional `hand` / `object` attributes ("" when absent)
  /// Optional `q_pregrasp` / `q_squeeze` (n x num_full each, or both empty): each grasp's own closing
  /// poses (solver/closing_poses.h), with the grasp's base pose; a NaN row is a grasp without them.
  Eigen::MatrixXd q_pregrasp, q_squeeze;
};

/// Reads `q` and `joint_names` (and `hand`, `object`, `q_pregrasp` and `q_squeeze` when present). Throws
/// InputError naming the file and dataset when either is missing, `q` is not 2-D float, the sizes
/// disagree, or a pre-grasp or squeeze row has another base pose than its grasp.
GraspSet read_grasp_file(const std::filesystem::path& path);

/// Throws InputError unless `grasps.joint_names` equals the hand's q_full names, listing the first
/// difference and both counts.
void check_joint_names(const GraspSet& grasps, const HandModel& hand, const std::string& where);

/// Writes a grasp file with `q`, `joint_names`, `hand` and `object`.
void write_grasp_file(const std::filesystem::path& path, const GraspSet& grasps);

/// A new HDF5 file (truncated if it exists) written dataset by dataset; a name "group/name" creates the
/// group. Throws InputError when the file
/// cannot be created, std::runtime_error when HDF5 fails later.
class Hdf5Writer {
 public:
  explicit Hdf5Writer(const std::filesystem::path& path);
  ~Hdf5Writer();
  Hdf5Writer(const Hdf5Writer&) = delete;
  Hdf5Writer& operator=(const Hdf5Writer&) = delete;

  void write(const std::string& name, const Eigen::MatrixXd& matrix);             ///< float64, rows x cols
  void write(const std::string& name, const std::vector<double>& values);         ///< float64, n
  void write(const std::string& name, const std::vector<std::int32_t>& values);   ///< int32, n
  void write(const std::string& name, const std::vector<std::uint64_t>& values);  ///< uint64, n
  void write(const std::string& name, const Eigen::MatrixXi& matrix);             ///< int32, rows x cols
  void write_bool(const std::string& name, const std::vector<std::uint8_t>& values);  ///< uint8 0/1, n
  void write(const std::string& name, const std::vector<std::string>& values);  ///< vlen UTF-8 strings, n
  /// Root-group attributes.
  void attribute(const std::string& name, const std::string& value);
  void attribute(const std::string& name, const std::vector<std::string>& values);
  void attribute(const std::string& name, double value);
  /// An attribute on a dataset written before.
  void dataset_attribute(const std::string& dataset, const std::string& name, const std::string& value);
  void close();

 private:
  std::int64_t file_ = -1;
  std::string path_;
};

/// True once an HDF5 file failed to close (a full disk). HDF5 1.10 keeps such a file in its tables and its
/// exit handler then crashes closing it again (H5F__close_cb): a program that saw this must end with
/// std::_Exit after reporting the error (the dexsynth program does). Every output is written atomically
/// and flushed before, so nothing of value is lost with the exit handlers.
bool hdf5_close_failed();

/// Reads a float64 dataset (any rank <= 2) of an existing file as a matrix (1-D: n x 1). Throws
/// InputError when absent.
Eigen::MatrixXd read_matrix(const std::filesystem::path& path, const std::string& name);
/// Reads a string attribute of the root group (scalar, vlen or fixed length). Throws when absent.
std::string read_string_attribute(const std::filesystem::path& path, const std::string& name);

}  // namespace dexsynth
