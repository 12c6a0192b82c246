// D(R,O) matrix files: HDF5 (rank-3 batches, which io's Table does not hold: rank <= 2) and NumPy
// .npy, float32 or float64 (docs/FORMAT.md, "D(R,O) matrices").

#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <functional>
#include <optional>
#include <regex>
#include <sstream>
#include <stdexcept>

#include <hdf5.h>

#include "dexsynth/core/error.h"
#include "dexsynth/dro/refine.h"
#include "dexsynth/io/hdf5_table.h"

namespace dexsynth::dro {
namespace {

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// An n-dimensional array of doubles, C order.
struct NdArray {
  std::vector<std::size_t> shape;
  std::vector<double> values;
  bool float32 = false;
};

class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  operator hid_t() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

/// 'path' for messages (built by appends: GCC 12 warns falsely on "'" + string).
std::string quoted(const std::filesystem::path& path) {
  std::string text(1, '\'');
  text.append(path.string());
  text.push_back('\'');
  return text;
}

void silence() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

void check(herr_t status, const std::string& what) {
  if (status < 0) throw std::runtime_error("HDF5: " + what + " failed");
}

/// A read that fails is a bad file (truncated, corrupt), not a broken program.
void check_read(herr_t status, const std::string& what) {
  if (status < 0) throw InputError(what + " failed (a truncated or corrupt file)");
}

Handle open_hdf5(const std::filesystem::path& path) {
  silence();
  require_input(std::filesystem::exists(path), quoted(path) + ": no such file");
  check_global_heaps(path);
  const hid_t id = H5Fopen(path.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  require_input(id >= 0, quoted(path) + ": not an HDF5 file");
  return Handle(id, H5Fclose);
}

bool has_dataset(hid_t file, const std::string& name) {
  return H5Lexists(file, name.c_str(), H5P_DEFAULT) > 0;
}

/// A float (or, with `integer`, an integer) dataset as doubles, with its shape.
NdArray read_dataset(hid_t file, const std::string& name, const std::string& where, bool integer = false) {
  Handle dataset(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  require_input(dataset.ok(), where + ": dataset '" + name + "' cannot be opened");
  Handle type(H5Dget_type(dataset), H5Tclose);
  const H5T_class_t type_class = H5Tget_class(type);
  require_input(type_class == H5T_FLOAT || (integer && type_class == H5T_INTEGER),
                where + ": dataset '" + name + "' is not " + (integer ? "integer" : "float32 or float64"));
  require_plausible_element_size(type, where + ": dataset '" + name + "'");
  Handle space(H5Dget_space(dataset), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space);
  require_input(rank >= 1 && rank <= 3,
                where + ": dataset '" + name + "' has rank " + std::to_string(rank) + " (expected 1 to 3)");
  hsize_t dims[3] = {0, 0, 0};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  NdArray array;
  std::size_t count = 1;
  // A corrupt header can claim any size: refuse more than 2^31 values before allocating them.
  constexpr std::size_t kMaxValues = std::size_t{1} << 31;
  for (int k = 0; k < rank; ++k) {
    array.shape.push_back(dims[k]);
    require_input(dims[k] == 0 || count <= kMaxValues / dims[k],
                  where + ": dataset '" + name + "' claims more than 2^31 values (a corrupt file)");
    count *= dims[k];
  }
  require_values_within_file(dataset, count, sizeof(double), where + ": dataset '" + name + "'");
  array.float32 = type_class == H5T_FLOAT && H5Tget_size(type) == 4;
  array.values.resize(count);
  if (count > 0)
    require_input(
        H5Dread(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, array.values.data()) >= 0,
        where + ": dataset '" + name + "': the values cannot be read (a truncated or corrupt file)");
  return array;
}

std::optional<std::vector<std::string>> read_strings(hid_t file, const char* name) {
  if (H5Aexists(file, name) <= 0) return std::nullopt;
  Handle attribute(H5Aopen(file, name, H5P_DEFAULT), H5Aclose);
  Handle type(H5Aget_type(attribute), H5Tclose);
  if (H5Tget_class(type) != H5T_STRING) return std::nullopt;
  Handle space(H5Aget_space(attribute), H5Sclose);
  const hssize_t count = std::max<hssize_t>(H5Sget_simple_extent_npoints(space), 1);
  std::vector<std::string> values;
  if (H5Tis_variable_str(type) > 0) {
    std::vector<char*> pointers(count, nullptr);
    Handle memory(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(memory, H5T_VARIABLE);
    H5Tset_cset(memory, H5Tget_cset(type));
    check_read(H5Aread(attribute, memory, pointers.data()), std::string("reading attribute ") + name);
    for (char* p : pointers) values.emplace_back(p ? p : "");
    H5Dvlen_reclaim(memory, space, H5P_DEFAULT, pointers.data());
  } else {
    require_plausible_element_size(type, std::string("attribute ") + name);
    const std::size_t size = H5Tget_size(type);
    std::vector<char> buffer(size * count + 1, '\0');
    check_read(H5Aread(attribute, type, buffer.data()), std::string("reading attribute ") + name);
    for (hssize_t i = 0; i < count; ++i) {
      std::string value(buffer.data() + i * size, size);
      value.erase(value.find_last_not_of('\0') + 1);
      values.push_back(value);
    }
  }
  return values;
}

void write_dataset(hid_t file, const std::string& name, const std::vector<hsize_t>& dims,
                   const std::vector<double>& values, bool float32) {
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Handle dataset(H5Dcreate2(file, name.c_str(), float32 ? H5T_IEEE_F32LE : H5T_IEEE_F64LE, space, H5P_DEFAULT,
                            H5P_DEFAULT, H5P_DEFAULT),
                 H5Dclose);
  if (!dataset.ok()) throw std::runtime_error("HDF5: cannot create dataset '" + name + "'");
  if (!values.empty())
    check(H5Dwrite(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
          "writing " + name);
}

void write_ints(hid_t file, const std::string& name, const std::vector<int>& values) {
  const hsize_t dims[1] = {values.size()};
  Handle space(H5Screate_simple(1, dims, nullptr), H5Sclose);
  Handle dataset(H5Dcreate2(file, name.c_str(), H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                 H5Dclose);
  if (!dataset.ok()) throw std::runtime_error("HDF5: cannot create dataset '" + name + "'");
  if (!values.empty())
    check(H5Dwrite(dataset, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), "writing " + name);
}

void write_strings(hid_t file, const std::string& name, const std::vector<std::string>& values, bool scalar) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  const hsize_t dims[1] = {values.size()};
  Handle space(scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, dims, nullptr), H5Sclose);
  Handle attribute(H5Acreate2(file, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attribute.ok()) throw std::runtime_error("HDF5: cannot create attribute '" + name + "'");
  std::vector<const char*> pointers;
  for (const std::string& s : values) pointers.push_back(s.c_str());
  if (!pointers.empty()) check(H5Awrite(attribute, type, pointers.data()), "writing attribute " + name);
}

/// Fails early on a missing or unwritable folder (io's write_atomically then writes a temporary beside
/// `path`, flushes and renames it into place: a reader sees the old file or the whole new one).
void require_writable_folder(const std::filesystem::path& path) {
  const std::filesystem::path folder = std::filesystem::absolute(path).parent_path();
  require_input(std::filesystem::is_directory(folder),
                quoted(path) + ": folder '" + folder.string() + "' does not exist");
  require_input(::access(folder.c_str(), W_OK) == 0,
                quoted(path) + ": folder '" + folder.string() + "' is not writable");
}

// --- .npy (format versions 1 to 3; little-endian float32/float64; C or Fortran order)

NdArray read_npy(const std::filesystem::path& path) {
  const std::string where = quoted(path);
  std::ifstream in(path, std::ios::binary);
  require_input(static_cast<bool>(in), where + ": cannot open");
  // Every length in the header is checked against the bytes the file has before anything is allocated:
  // a corrupt or hostile header can claim any size.
  std::error_code size_error;
  const std::uintmax_t file_size = std::filesystem::file_size(path, size_error);
  require_input(!size_error, where + ": cannot tell its size (" + size_error.message() + ")");
  char magic[8];
  in.read(magic, 8);
  require_input(in && std::memcmp(magic, "\x93NUMPY", 6) == 0, where + ": not a NumPy .npy file");
  const int major = static_cast<unsigned char>(magic[6]);
  require_input(major >= 1 && major <= 3,
                where + ": format version " + std::to_string(major) + " (expected 1 to 3)");
  std::uint32_t header_length = 0;
  if (major == 1) {
    unsigned char bytes[2];
    in.read(reinterpret_cast<char*>(bytes), 2);
    header_length = bytes[0] | (bytes[1] << 8);
  } else {
    unsigned char bytes[4];
    in.read(reinterpret_cast<char*>(bytes), 4);
    header_length =
        bytes[0] | (bytes[1] << 8) | (bytes[2] << 16) | (static_cast<std::uint32_t>(bytes[3]) << 24);
  }
  const std::uintmax_t data_offset = (major == 1 ? 10u : 12u) + std::uintmax_t{header_length};
  require_input(static_cast<bool>(in) && data_offset <= file_size,
                where + ": truncated header (" + std::to_string(header_length) +
                    " bytes claimed, the file has " + std::to_string(file_size) + ")");
  std::string header(header_length, '\0');
  in.read(header.data(), header_length);
  require_input(static_cast<bool>(in), where + ": truncated header");
  std::smatch match;
  require_input(std::regex_search(header, match, std::regex("'descr'\\s*:\\s*'([^']*)'")),
                where + ": header has no 'descr'");
  const std::string descr = match[1];
  require_input(
      descr == "<f4" || descr == "<f8",
      where + ": element type '" + descr + "' (expected little-endian float32 '<f4' or float64 '<f8')");
  const bool fortran = std::regex_search(header, std::regex("'fortran_order'\\s*:\\s*True"));
  require_input(std::regex_search(header, match, std::regex("'shape'\\s*:\\s*\\(([^)]*)\\)")),
                where + ": header has no 'shape'");
  NdArray array;
  array.float32 = descr == "<f4";
  const std::string shape_field = match[1].str();
  std::stringstream shape_text(shape_field);
  const std::size_t element_size = array.float32 ? 4 : 8;
  const std::uintmax_t data_bytes = file_size - data_offset;
  std::size_t count = 1;
  for (std::string item; std::getline(shape_text, item, ',');) {
    const std::size_t first = item.find_first_not_of(" ");
    if (first == std::string::npos) continue;
    const std::size_t last = item.find_last_not_of(" ");
    const std::string digits = item.substr(first, last - first + 1);
    require_input(
        !digits.empty() && digits.size() <= 18 && digits.find_first_not_of("0123456789") == std::string::npos,
        where + ": 'shape' (" + shape_field + ") has '" + digits + "', not a size");
    array.shape.push_back(std::stoull(digits));
    require_input(array.shape.size() <= 3,
                  where + ": rank " + std::to_string(array.shape.size()) + "+ (expected 1 to 3)");
    // No overflow: each size is below 10^18 and the running product stays within the file's bytes.
    require_input(array.shape.back() == 0 || count <= data_bytes / element_size / array.shape.back(),
                  where + ": 'shape' (" + shape_field + ") needs more than the " +
                      std::to_string(data_bytes) + " bytes of data the file has (truncated data)");
    count *= array.shape.back();
  }
  require_input(array.shape.size() >= 1 && array.shape.size() <= 3,
                where + ": rank " + std::to_string(array.shape.size()) + " (expected 1 to 3)");
  std::vector<double> raw(count);
  if (array.float32) {
    std::vector<float> buffer(count);
    in.read(reinterpret_cast<char*>(buffer.data()), static_cast<std::streamsize>(count * 4));
    std::copy(buffer.begin(), buffer.end(), raw.begin());
  } else {
    in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(count * 8));
  }
  require_input(static_cast<bool>(in) || count == 0,
                where + ": truncated data (" + std::to_string(count) + " values expected)");
  if (!fortran) {
    array.values = std::move(raw);
    return array;
  }
  // Fortran order: the first index runs fastest.
  array.values.resize(count);
  std::vector<std::size_t> shape = array.shape;
  while (shape.size() < 3) shape.push_back(1);
  for (std::size_t i = 0; i < shape[0]; ++i)
    for (std::size_t j = 0; j < shape[1]; ++j)
      for (std::size_t k = 0; k < shape[2]; ++k)
        array.values[(i * shape[1] + j) * shape[2] + k] = raw[i + shape[0] * (j + shape[1] * k)];
  return array;
}

void write_npy(const std::filesystem::path& path, const std::vector<std::size_t>& shape,
               const std::vector<double>& values, bool float32) {
  std::string shape_text = "(";
  for (std::size_t d : shape) shape_text += std::to_string(d) + ",";
  if (shape.size() > 1) shape_text.pop_back();
  shape_text += ")";
  std::string header = std::string("{'descr': '") + (float32 ? "<f4" : "<f8") +
                       "', 'fortran_order': False, 'shape': " + shape_text + ", }";
  // Version 1: magic (6) + version (2) + length (2) + header padded with spaces to a multiple of 64, '\n'.
  const std::size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InputError(quoted(path) + ": cannot be created");
  out.write("\x93NUMPY\x01\x00", 8);
  const unsigned char length[2] = {static_cast<unsigned char>(header.size() & 0xff),
                                   static_cast<unsigned char>(header.size() >> 8)};
  out.write(reinterpret_cast<const char*>(length), 2);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  if (float32) {
    const std::vector<float> buffer(values.begin(), values.end());
    out.write(reinterpret_cast<const char*>(buffer.data()), static_cast<std::streamsize>(buffer.size() * 4));
  } else {
    out.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(values.size() * 8));
  }
  out.flush();
  if (!out) throw std::runtime_error(quoted(path) + ": writing failed");
}

// --- shapes

/// A 2-D (one) or 3-D (batch) array as matrices rows x cols; `what` names it in errors.
std::vector<Eigen::MatrixXd> as_matrices(const NdArray& array, const std::string& where,
                                         const std::string& what) {
  require_input(array.shape.size() == 2 || array.shape.size() == 3,
                where + ": '" + what + "' has rank " + std::to_string(array.shape.size()) +
                    " (expected 2 for one sample or 3 for a batch)");
  const std::size_t n = array.shape.size() == 3 ? array.shape[0] : 1;
  const std::size_t rows = array.shape[array.shape.size() - 2], cols = array.shape.back();
  std::vector<Eigen::MatrixXd> matrices;
  for (std::size_t s = 0; s < n; ++s)
    matrices.push_back(Eigen::Map<const RowMatrixXd>(array.values.data() + s * rows * cols,
                                                     static_cast<Eigen::Index>(rows),
                                                     static_cast<Eigen::Index>(cols)));
  return matrices;
}

std::vector<Points3> as_clouds(const NdArray& array, const std::string& where, const std::string& what) {
  const std::vector<Eigen::MatrixXd> matrices = as_matrices(array, where, what);
  std::vector<Points3> clouds;
  for (const Eigen::MatrixXd& m : matrices) {
    require_input(m.cols() == 3, where + ": '" + what + "' has " + std::to_string(m.cols()) +
                                     " columns (expected 3: x, y, z)");
    clouds.push_back(m);
  }
  return clouds;
}

void check_counts(const MatrixSet& set, const std::string& where) {
  const std::size_t n = set.distances.size();
  require_input(set.object_W.size() == 1 || set.object_W.size() == n,
                where + ": " + std::to_string(set.object_W.size()) + " object clouds for " +
                    std::to_string(n) + " matrices (expected one shared cloud or one per matrix)");
  for (std::size_t i = 1; i < n; ++i)
    require_input(set.distances[i].rows() == set.distances[0].rows() &&
                      set.distances[i].cols() == set.distances[0].cols(),
                  where + ": matrices of different shapes");
  if (set.q.size() > 0)
    require_input(
        static_cast<std::size_t>(set.q.rows()) == n,
        where + ": 'q' has " + std::to_string(set.q.rows()) + " rows for " + std::to_string(n) + " matrices");
}

}  // namespace

std::filesystem::path npy_object_cloud_path(const std::filesystem::path& matrices_npy) {
  std::filesystem::path cloud = matrices_npy;
  cloud.replace_extension(".object_points.npy");
  return cloud;
}

bool is_matrix_file(const std::filesystem::path& path) {
  if (path.extension() == ".npy") return true;
  Handle file = open_hdf5(path);
  return has_dataset(file, "distances");
}

MatrixSet read_matrices(const std::filesystem::path& path, const std::filesystem::path& object_cloud) {
  const std::string where = quoted(path);
  MatrixSet set;
  if (path.extension() == ".npy") {
    const NdArray distances = read_npy(path);
    set.float32 = distances.float32;
    set.distances = as_matrices(distances, where, "distances");
    const std::filesystem::path cloud_path =
        object_cloud.empty() ? npy_object_cloud_path(path) : object_cloud;
    require_input(std::filesystem::exists(cloud_path),
                  where + ": a .npy matrix needs its object cloud (N_O x 3 or n x N_O x 3 .npy): '" +
                      cloud_path.string() + "' does not exist (give it with --object-cloud)");
    set.object_W = as_clouds(read_npy(cloud_path), quoted(cloud_path), "object points");
    check_counts(set, where);
    return set;
  }
  Handle file = open_hdf5(path);
  require_input(has_dataset(file, "distances"),
                where + ": no dataset 'distances' (N_R x N_O or n x N_R x N_O distances, m)");
  require_input(has_dataset(file, "object_points"),
                where + ": no dataset 'object_points' (N_O x 3 or n x N_O x 3, object frame)");
  const NdArray distances = read_dataset(file, "distances", where);
  set.float32 = distances.float32;
  set.distances = as_matrices(distances, where, "distances");
  set.object_W = as_clouds(read_dataset(file, "object_points", where), where, "object_points");
  if (has_dataset(file, "robot_indices")) {
    const NdArray rows = read_dataset(file, "robot_indices", where, true);
    require_input(rows.shape.size() == 1, where + ": 'robot_indices' must be 1-D (N_R)");
    for (double value : rows.values) set.rows.push_back(static_cast<int>(value));
  }
  if (has_dataset(file, "q")) {
    const NdArray q = read_dataset(file, "q", where);
    require_input(q.shape.size() == 2, where + ": 'q' must be 2-D (n x num_full)");
    set.q = Eigen::Map<const RowMatrixXd>(q.values.data(), q.shape[0], q.shape[1]);
    if (auto names = read_strings(file, "joint_names")) set.joint_names = *names;
  }
  if (auto hand = read_strings(file, "hand"); hand && !hand->empty()) set.hand = hand->front();
  if (auto object = read_strings(file, "object"); object && !object->empty()) set.object = object->front();
  check_counts(set, where);
  return set;
}

std::vector<Points3> read_target_points(const std::filesystem::path& path, std::vector<int>& rows) {
  const std::string where = quoted(path);
  Handle file = open_hdf5(path);
  if (!has_dataset(file, "points")) return {};
  rows.clear();
  if (has_dataset(file, "robot_indices")) {
    const NdArray indices = read_dataset(file, "robot_indices", where, true);
    for (double value : indices.values) rows.push_back(static_cast<int>(value));
  }
  return as_clouds(read_dataset(file, "points", where), where, "points");
}

void write_matrices(const std::filesystem::path& path, const MatrixSet& set) {
  const std::string where = quoted(path);
  require_input(!set.distances.empty(), where + ": no matrices to write");
  check_counts(set, where);
  require_writable_folder(path);
  const std::size_t n = set.distances.size();
  const std::size_t rows = set.distances[0].rows(), cols = set.distances[0].cols();
  std::vector<double> distances;
  distances.reserve(n * rows * cols);
  for (const Eigen::MatrixXd& matrix : set.distances) {
    const RowMatrixXd row_major = matrix;
    distances.insert(distances.end(), row_major.data(), row_major.data() + row_major.size());
  }
  const std::size_t clouds = set.object_W.size(), points = set.object_W[0].rows();
  std::vector<double> object;
  for (const Points3& cloud : set.object_W) {
    require_input(static_cast<std::size_t>(cloud.rows()) == points,
                  where + ": object clouds of different sizes");
    object.insert(object.end(), cloud.data(), cloud.data() + cloud.size());  // Points3 is row-major
  }
  if (path.extension() == ".npy") {
    const std::filesystem::path cloud_path = npy_object_cloud_path(path);
    // The cloud first: a matrix file that exists always has its cloud beside it.
    write_atomically(cloud_path, [&](const std::filesystem::path& temporary) {
      write_npy(
          temporary,
          clouds == 1 ? std::vector<std::size_t>{points, 3} : std::vector<std::size_t>{clouds, points, 3},
          object, set.float32);
    });
    write_atomically(path, [&](const std::filesystem::path& temporary) {
      write_npy(temporary, {n, rows, cols}, distances, set.float32);
    });
    return;
  }
  write_atomically(path, [&](const std::filesystem::path& temporary) {
    silence();
    Handle file(H5Fcreate(temporary.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    require_input(file.ok(), where + ": cannot be created");
    write_dataset(file, "distances", {n, rows, cols}, distances, set.float32);
    write_dataset(file, "object_points",
                  clouds == 1 ? std::vector<hsize_t>{points, 3} : std::vector<hsize_t>{clouds, points, 3},
                  object, set.float32);
    if (!set.rows.empty()) write_ints(file, "robot_indices", set.rows);
    if (set.q.size() > 0) {
      const RowMatrixXd q = set.q;
      write_dataset(file, "q", {static_cast<hsize_t>(q.rows()), static_cast<hsize_t>(q.cols())},
                    std::vector<double>(q.data(), q.data() + q.size()), false);
      if (!set.joint_names.empty()) write_strings(file, "joint_names", set.joint_names, false);
    }
    if (!set.hand.empty()) write_strings(file, "hand", {set.hand}, true);
    if (!set.object.empty()) write_strings(file, "object", {set.object}, true);
    check(H5Fflush(file, H5F_SCOPE_GLOBAL), "flushing");
  });
}

}  // namespace dexsynth::dro
