#include "dexsynth/io/grasp_file.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <system_error>

#include <hdf5.h>

#include "dexsynth/core/error.h"
#include "dexsynth/io/hdf5_table.h"
#include "dexsynth/kinematics/hand_model.h"
#include "hdf5_detail.h"

namespace dexsynth {
namespace {

using namespace hdf5_detail;

std::optional<std::vector<std::string>> find_strings(hid_t object, const char* name,
                                                     const std::filesystem::path& path) {
  if (H5Aexists(object, name) <= 0) return std::nullopt;
  Handle attribute(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  if (!attribute.ok()) return std::nullopt;
  try {
    return read_strings(attribute);
  } catch (const std::exception& error) {
    throw InputError("'" + path.string() + "', attribute '" + name + "': " + error.what());
  }
}

/// A failed write (a full disk, an I/O error): a system_error with the reason errno gives, which main()
/// reports as an error of the run (status 1), not as a broken program.
void check_write(herr_t status, const std::string& what) {
  if (status >= 0) return;
  const int reason = errno != 0 ? errno : EIO;
  throw std::system_error(reason, std::generic_category(), "HDF5: " + what + " failed");
}

Handle open_file(const std::filesystem::path& path) {
  silence_hdf5();
  require_input(std::filesystem::exists(path), "grasp file '" + path.string() + "': no such file");
  check_global_heaps(path);
  const hid_t id = H5Fopen(path.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  require_input(id >= 0, "grasp file '" + path.string() + "': not an HDF5 file (or truncated)");
  return Handle(id, H5Fclose);
}

// A float or integer dataset of `file` (open, read from `path`) as a matrix.
Eigen::MatrixXd read_matrix_of(hid_t file, const std::filesystem::path& path, const std::string& name) {
  const std::string where = "'" + path.string() + "', dataset '" + name + "'";
  require_input(H5Lexists(file, name.c_str(), H5P_DEFAULT) > 0, where + ": missing");
  Handle dataset(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  require_input(dataset.ok(), where + ": cannot be opened");
  Handle type(H5Dget_type(dataset), H5Tclose);
  require_input(H5Tget_class(type) == H5T_FLOAT || H5Tget_class(type) == H5T_INTEGER,
                where + ": not numeric");
  require_plausible_element_size(type, where);
  Handle space(H5Dget_space(dataset), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space);
  require_input(rank >= 0 && rank <= 2, where + ": rank " + std::to_string(rank) + ", expected 1 or 2");
  hsize_t dims[2] = {1, 1};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  const hsize_t rows = rank == 0 ? 1 : dims[0], cols = rank == 2 ? dims[1] : 1;
  // A corrupt header can claim any size: refuse what could not be a grasp file before allocating it.
  constexpr hsize_t kMaxValues = hsize_t{1} << 31;
  require_input(cols == 0 || rows <= kMaxValues / cols,
                where + ": " + std::to_string(rows) + " x " + std::to_string(cols) +
                    " values, more than the 2^31 a file can be read with");
  require_values_within_file(dataset, rows * cols, sizeof(double), where);
  RowMatrixXd buffer(rows, cols);
  if (rows * cols > 0)
    require_input(H5Dread(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()) >= 0,
                  where + ": the values cannot be read (a truncated or corrupt file)");
  return buffer;
}

}  // namespace

Eigen::MatrixXd read_matrix(const std::filesystem::path& path, const std::string& name) {
  Handle file = open_file(path);
  return read_matrix_of(file, path, name);
}

std::string read_string_attribute(const std::filesystem::path& path, const std::string& name) {
  Handle file = open_file(path);
  const auto values = find_strings(file, name.c_str(), path);
  require_input(values && !values->empty(), "'" + path.string() + "': no string attribute '" + name + "'");
  return values->front();
}

namespace {

void read_closing_poses(hid_t file, const std::filesystem::path& path, GraspSet& grasps) {
  const std::string where = "grasp file '" + path.string() + "': ";
  const bool has_pregrasp = H5Lexists(file, "q_pregrasp", H5P_DEFAULT) > 0;
  const bool has_squeeze = H5Lexists(file, "q_squeeze", H5P_DEFAULT) > 0;
  require_input(has_pregrasp == has_squeeze, where + "has '" + (has_pregrasp ? "q_pregrasp" : "q_squeeze") +
                                                 "' without '" + (has_pregrasp ? "q_squeeze" : "q_pregrasp") +
                                                 "' (a grasp's closing poses come in pairs)");
  if (!has_pregrasp) return;
  for (auto [name, poses] :
       {std::pair{"q_pregrasp", &grasps.q_pregrasp}, std::pair{"q_squeeze", &grasps.q_squeeze}}) {
    *poses = read_matrix_of(file, path, name);
    require_input(poses->rows() == grasps.q.rows() && poses->cols() == grasps.q.cols(),
                  where + "'" + name + "' is " + std::to_string(poses->rows()) + " x " +
                      std::to_string(poses->cols()) + ", 'q' is " + std::to_string(grasps.q.rows()) + " x " +
                      std::to_string(grasps.q.cols()));
    for (Eigen::Index i = 0; i < poses->rows(); ++i) {
      if (poses->row(i).array().isNaN().all()) continue;  // this grasp has none
      require_input(poses->row(i).allFinite() && poses->row(i).head<HandModel::kNumVirtual>() ==
                                                     grasps.q.row(i).head<HandModel::kNumVirtual>(),
                    where + "'" + name + "' row " + std::to_string(i) +
                        " is not finite or has another base pose (its first six values) than the grasp's");
    }
  }
}

}  // namespace

GraspSet read_grasp_file(const std::filesystem::path& path) {
  GraspSet grasps;
  // One open (and one heap check) for the whole file.
  Handle file = open_file(path);
  {
    require_input(H5Lexists(file, "q", H5P_DEFAULT) > 0,
                  "grasp file '" + path.string() + "': no dataset 'q' (n x num_full float64 joint vectors)");
    Handle dataset(H5Dopen2(file, "q", H5P_DEFAULT), H5Dclose);
    Handle type(H5Dget_type(dataset), H5Tclose);
    Handle space(H5Dget_space(dataset), H5Sclose);
    require_input(H5Tget_class(type) == H5T_FLOAT && H5Sget_simple_extent_ndims(space) == 2,
                  "grasp file '" + path.string() + "': dataset 'q' must be a 2-D float array (n x num_full)");
    auto names = find_strings(file, "joint_names", path);
    if (!names) names = find_strings(dataset, "joint_names", path);
    require_input(names.has_value(), "grasp file '" + path.string() +
                                         "': no string attribute 'joint_names' (the q_full joint order)");
    grasps.joint_names = *names;
    if (auto hand = find_strings(file, "hand", path); hand && !hand->empty()) grasps.hand = hand->front();
    if (auto object = find_strings(file, "object", path); object && !object->empty())
      grasps.object = object->front();
  }
  grasps.q = read_matrix_of(file, path, "q");
  require_input(grasps.q.cols() == static_cast<Eigen::Index>(grasps.joint_names.size()),
                "grasp file '" + path.string() + "': 'q' has " + std::to_string(grasps.q.cols()) +
                    " columns but 'joint_names' lists " + std::to_string(grasps.joint_names.size()) +
                    " joints");
  // A NaN or infinite joint value is no grasp: refused here, naming the row and the joint, rather than
  // simulated or refined into a result that looks like one.
  for (Eigen::Index i = 0; i < grasps.q.rows(); ++i)
    for (Eigen::Index j = 0; j < grasps.q.cols(); ++j)
      require_input(std::isfinite(grasps.q(i, j)),
                    "grasp file '" + path.string() + "': q[" + std::to_string(i) + ", " + std::to_string(j) +
                        "] (grasp " + std::to_string(i) + ", joint '" + grasps.joint_names[j] + "') is " +
                        std::to_string(grasps.q(i, j)));
  read_closing_poses(file, path, grasps);
  return grasps;
}

void check_joint_names(const GraspSet& grasps, const HandModel& hand, const std::string& where) {
  const std::vector<std::string> expected = hand.full_joint_names();
  const size_t n = std::min(expected.size(), grasps.joint_names.size());
  for (size_t i = 0; i < n; ++i)
    require_input(grasps.joint_names[i] == expected[i],
                  where + ": joint " + std::to_string(i) + " is '" + grasps.joint_names[i] + "' but hand '" +
                      hand.name() + "' has '" + expected[i] + "' there (q_full order: " +
                      std::to_string(HandModel::kNumVirtual) + " virtual joints, then the URDF joints)");
  require_input(expected.size() == grasps.joint_names.size(),
                where + ": " + std::to_string(grasps.joint_names.size()) + " joint names, hand '" +
                    hand.name() + "' has " + std::to_string(expected.size()));
}

void write_grasp_file(const std::filesystem::path& path, const GraspSet& grasps) {
  Hdf5Writer writer(path);
  writer.write("q", grasps.q);
  writer.attribute("joint_names", grasps.joint_names);
  writer.attribute("hand", grasps.hand);
  writer.attribute("object", grasps.object);
  if (grasps.q_pregrasp.size() > 0) {
    writer.write("q_pregrasp", grasps.q_pregrasp);
    writer.write("q_squeeze", grasps.q_squeeze);
  }
  writer.close();
}

Hdf5Writer::Hdf5Writer(const std::filesystem::path& path) : path_(path.string()) {
  silence_hdf5();
  // No modification times in the root group's header either (same results, same bytes).
  const hid_t properties = H5Pcreate(H5P_FILE_CREATE);
  H5Pset_obj_track_times(properties, false);
  file_ = H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, properties, H5P_DEFAULT);
  H5Pclose(properties);
  require_input(file_ >= 0, "cannot create HDF5 file '" + path_ + "'");
}

namespace {
std::atomic<bool> close_failed{false};
}  // namespace

bool hdf5_close_failed() { return close_failed.load(); }

Hdf5Writer::~Hdf5Writer() {
  if (file_ >= 0 && H5Fclose(file_) < 0) close_failed = true;
}

void Hdf5Writer::close() {
  if (file_ < 0) return;
  // Forgotten before the close can fail: HDF5 releases the id even then, and closing it again in the
  // destructor crashed inside HDF5 (a full disk made the first close fail).
  const hid_t file = file_;
  file_ = -1;
  if (H5Fclose(file) < 0) {
    close_failed = true;
    check_write(-1, "closing '" + path_ + "'");
  }
}

namespace {
void write_dataset(hid_t file, const std::string& name, hid_t file_type, hid_t memory_type, int rank,
                   const hsize_t* dims, const void* data) {
  Handle space(H5Screate_simple(rank, dims, nullptr), H5Sclose);
  // "group/name" creates the groups; no modification times, so that the same data gives the same bytes.
  Handle links(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(links, 1);
  Handle creation(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_obj_track_times(creation, false);
  Handle dataset(H5Dcreate2(file, name.c_str(), file_type, space, links, creation, H5P_DEFAULT), H5Dclose);
  if (!dataset.ok()) throw std::runtime_error("HDF5: cannot create dataset '" + name + "'");
  bool empty = false;
  for (int i = 0; i < rank; ++i) empty |= dims[i] == 0;
  if (!empty)
    check_write(H5Dwrite(dataset, memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
                "writing '" + name + "'");
}
}  // namespace

void Hdf5Writer::write(const std::string& name, const Eigen::MatrixXd& matrix) {
  const RowMatrixXd rows = matrix;
  const hsize_t dims[2] = {static_cast<hsize_t>(matrix.rows()), static_cast<hsize_t>(matrix.cols())};
  write_dataset(file_, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 2, dims, rows.data());
}
void Hdf5Writer::write(const std::string& name, const std::vector<double>& values) {
  const hsize_t dims[1] = {values.size()};
  write_dataset(file_, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, dims, values.data());
}
void Hdf5Writer::write(const std::string& name, const std::vector<std::int32_t>& values) {
  const hsize_t dims[1] = {values.size()};
  write_dataset(file_, name, H5T_STD_I32LE, H5T_NATIVE_INT32, 1, dims, values.data());
}
void Hdf5Writer::write(const std::string& name, const std::vector<std::uint64_t>& values) {
  const hsize_t dims[1] = {values.size()};
  write_dataset(file_, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, 1, dims, values.data());
}
void Hdf5Writer::write(const std::string& name, const Eigen::MatrixXi& matrix) {
  const Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows = matrix;
  const hsize_t dims[2] = {static_cast<hsize_t>(matrix.rows()), static_cast<hsize_t>(matrix.cols())};
  write_dataset(file_, name, H5T_STD_I32LE, H5T_NATIVE_INT, 2, dims, rows.data());
}
void Hdf5Writer::write_bool(const std::string& name, const std::vector<std::uint8_t>& values) {
  const hsize_t dims[1] = {values.size()};
  write_dataset(file_, name, H5T_STD_U8LE, H5T_NATIVE_UINT8, 1, dims, values.data());
}
void Hdf5Writer::write(const std::string& name, const std::vector<std::string>& values) {
  std::vector<const char*> pointers;
  for (const std::string& s : values) pointers.push_back(s.c_str());
  Handle type(vlen_utf8(), H5Tclose);
  const hsize_t dims[1] = {values.size()};
  write_dataset(file_, name, type, type, 1, dims, pointers.data());
}

namespace {
void write_string_attribute(hid_t object, const std::string& name, const std::vector<std::string>& values,
                            bool scalar) {
  Handle type(vlen_utf8(), H5Tclose);
  const hsize_t dims[1] = {values.size()};
  Handle space(scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, dims, nullptr), H5Sclose);
  Handle attribute(H5Acreate2(object, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attribute.ok()) throw std::runtime_error("HDF5: cannot create attribute '" + name + "'");
  std::vector<const char*> pointers;
  for (const std::string& s : values) pointers.push_back(s.c_str());
  if (!values.empty())
    check_write(H5Awrite(attribute, type, pointers.data()), "writing attribute '" + name + "'");
}
}  // namespace

void Hdf5Writer::attribute(const std::string& name, const std::string& value) {
  write_string_attribute(file_, name, {value}, true);
}
void Hdf5Writer::attribute(const std::string& name, const std::vector<std::string>& values) {
  write_string_attribute(file_, name, values, false);
}
void Hdf5Writer::attribute(const std::string& name, double value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attribute(H5Acreate2(file_, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT),
                   H5Aclose);
  if (!attribute.ok()) throw std::runtime_error("HDF5: cannot create attribute '" + name + "'");
  check_write(H5Awrite(attribute, H5T_NATIVE_DOUBLE, &value), "writing attribute '" + name + "'");
}
void Hdf5Writer::dataset_attribute(const std::string& dataset, const std::string& name,
                                   const std::string& value) {
  Handle handle(H5Dopen2(file_, dataset.c_str(), H5P_DEFAULT), H5Dclose);
  if (!handle.ok()) throw std::runtime_error("HDF5: no dataset '" + dataset + "'");
  write_string_attribute(handle, name, {value}, true);
}

}  // namespace dexsynth
