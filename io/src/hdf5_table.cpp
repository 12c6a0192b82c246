#include "dexsynth/io/hdf5_table.h"

#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <system_error>
#include <type_traits>

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include "dexsynth/core/error.h"
#include "dexsynth/io/grasp_file.h"
#include "hdf5_detail.h"

namespace dexsynth {
namespace {

using namespace hdf5_detail;
using RowMatrixXi = Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

template <typename T>
std::vector<T> pick(const std::vector<T>& values, Eigen::Index cols, const std::vector<Eigen::Index>& rows) {
  std::vector<T> out;
  out.reserve(rows.size() * cols);
  for (Eigen::Index row : rows)
    for (Eigen::Index c = 0; c < cols; ++c) out.push_back(values[row * cols + c]);
  return out;
}

// Reads `count` elements of the dataset into a column of T through the memory type `memory`.
template <typename T>
std::vector<T> read_column(hid_t dataset, hid_t memory, size_t count, const std::string& what) {
  std::vector<T> values(count);
  if (count > 0)
    require_input(H5Dread(dataset, memory, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) >= 0,
                  what + ": the values cannot be read (a truncated or corrupt file)");
  return values;
}

Array read_array(hid_t file, const std::string& name, const std::string& where) {
  Handle dataset(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  require_input(dataset.ok(), where + ": cannot open dataset '" + name + "'");
  Handle type(H5Dget_type(dataset), H5Tclose);
  Handle space(H5Dget_space(dataset), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space);
  require_input(rank == 1 || rank == 2, where + ": dataset '" + name + "' has rank " + std::to_string(rank) +
                                            " (tables hold rank 1 and 2 only)");
  hsize_t dims[2] = {0, 1};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  Array array;
  array.rank = rank;
  array.rows = static_cast<Eigen::Index>(dims[0]);
  array.cols = rank == 2 ? static_cast<Eigen::Index>(dims[1]) : 1;
  // A corrupt header can claim any size (fuzz_table: 2^40 rows in an 8 kB file): refuse what could not be
  // a table before allocating it.
  constexpr hsize_t kMaxValues = hsize_t{1} << 31;
  require_input(dims[1] == 0 || dims[0] <= kMaxValues / dims[1],
                where + ": dataset '" + name + "' claims " + std::to_string(dims[0]) + " x " +
                    std::to_string(dims[1]) +
                    " values, more than the 2^31 a table can hold (a corrupt file)");
  const size_t count = static_cast<size_t>(array.rows * array.cols);
  const H5T_class_t type_class = H5Tget_class(type);
  const size_t size = H5Tget_size(type);
  const std::string what = where + ": " + name;
  require_plausible_element_size(type, what);
  require_values_within_file(dataset, count, std::max<size_t>(size, 8), what);
  if (type_class == H5T_FLOAT) {
    array.values = read_column<double>(dataset, H5T_NATIVE_DOUBLE, count, what);
  } else if (type_class == H5T_INTEGER && size == 1 && H5Tget_sign(type) == H5T_SGN_NONE) {
    array.values = read_column<std::uint8_t>(dataset, H5T_NATIVE_UINT8, count, what);
  } else if (type_class == H5T_INTEGER && size == 8 && H5Tget_sign(type) == H5T_SGN_NONE) {
    array.values = read_column<std::uint64_t>(dataset, H5T_NATIVE_UINT64, count, what);
  } else if (type_class == H5T_INTEGER && size <= 4) {
    array.values = read_column<std::int32_t>(dataset, H5T_NATIVE_INT32, count, what);
  } else if (type_class == H5T_STRING) {
    std::vector<std::string> text;
    if (H5Tis_variable_str(type) > 0) {
      Handle memory(vlen_utf8(), H5Tclose);
      std::vector<char*> buffer = read_column<char*>(dataset, memory, count, what);
      for (char* s : buffer) text.emplace_back(s ? s : "");
      if (count > 0) H5Dvlen_reclaim(memory, space, H5P_DEFAULT, buffer.data());
    } else {
      std::vector<char> buffer(size * count + 1, '\0');
      if (count > 0) check_read(H5Dread(dataset, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()), what);
      for (size_t i = 0; i < count; ++i) {
        std::string s(buffer.data() + i * size, size);
        s.erase(s.find_last_not_of(std::string("\0 ", 2)) + 1);
        text.push_back(s);
      }
    }
    array.values = std::move(text);
  } else {
    throw InputError(where + ": dataset '" + name + "' has an element type tables do not hold (float, " +
                     "int up to 32 bits, uint8, uint64, string)");
  }
  // String attributes of the dataset.
  const int attributes = H5Aget_num_attrs(dataset);
  for (int i = 0; i < attributes; ++i) {
    Handle attribute(H5Aopen_by_idx(dataset, ".", H5_INDEX_NAME, H5_ITER_INC, i, H5P_DEFAULT, H5P_DEFAULT),
                     H5Aclose);
    if (!attribute.ok()) continue;
    Handle attribute_type(H5Aget_type(attribute), H5Tclose);
    if (H5Tget_class(attribute_type) != H5T_STRING) continue;
    char attribute_name[256] = {0};
    H5Aget_name(attribute, sizeof attribute_name - 1, attribute_name);
    const std::vector<std::string> values = read_strings(attribute);
    array.attributes[attribute_name] = values.empty() ? "" : values.front();
  }
  return array;
}

herr_t collect_dataset(hid_t group, const char* name, const H5L_info_t*, void* names) {
  const hid_t object = H5Oopen(group, name, H5P_DEFAULT);
  if (object >= 0) {
    if (H5Iget_type(object) == H5I_DATASET) static_cast<std::vector<std::string>*>(names)->push_back(name);
    H5Oclose(object);
  }
  return 0;
}

herr_t collect_attribute(hid_t location, const char* name, const H5A_info_t*, void* table_pointer) {
  auto& table = *static_cast<Table*>(table_pointer);
  Handle attribute(H5Aopen(location, name, H5P_DEFAULT), H5Aclose);
  if (!attribute.ok()) return 0;
  Handle type(H5Aget_type(attribute), H5Tclose);
  Handle space(H5Aget_space(attribute), H5Sclose);
  const bool scalar = H5Sget_simple_extent_type(space) == H5S_SCALAR;
  if (H5Tget_class(type) == H5T_STRING) {
    table.string_attributes[name] = {read_strings(attribute), scalar};
  } else if ((H5Tget_class(type) == H5T_FLOAT || H5Tget_class(type) == H5T_INTEGER) && scalar) {
    require_plausible_element_size(type, std::string("attribute ") + name);
    double value = 0.0;
    check_read(H5Aread(attribute, H5T_NATIVE_DOUBLE, &value), std::string("reading attribute ") + name);
    table.number_attributes[name] = value;
  }
  return 0;
}

}  // namespace

void require_plausible_element_size(std::int64_t type_id, const std::string& what) {
  static_assert(std::is_same_v<hid_t, std::int64_t>, "hid_t is int64_t from HDF5 1.10 on");
  const H5T_class_t type_class = H5Tget_class(type_id);
  const size_t size = H5Tget_size(type_id);
  if (type_class == H5T_INTEGER || type_class == H5T_FLOAT)
    require_input(size >= 1 && size <= 16, what + ": its numbers claim " + std::to_string(size) +
                                               " bytes each (at most 16 in any HDF5 file: a corrupt file)");
  if (type_class == H5T_STRING && H5Tis_variable_str(type_id) <= 0)
    require_input(size <= (size_t{1} << 20), what + ": its fixed-length strings claim " +
                                                 std::to_string(size) +
                                                 " bytes each (more than 1 MiB: a corrupt file)");
}

namespace {

/// The size in bytes of the file holding `object_id`, or 0 when HDF5 cannot tell.
std::uint64_t file_size_of(hid_t object_id) {
  const hid_t file = H5Iget_file_id(object_id);
  if (file < 0) return 0;
  hsize_t size = 0;
  if (H5Fget_filesize(file, &size) < 0) size = 0;
  H5Fclose(file);
  return size;
}

}  // namespace

bool values_fit_in_file(std::int64_t object_id, std::uint64_t values, std::size_t element_size) {
  const std::uint64_t limit = 1100 * file_size_of(object_id) + (std::uint64_t{1} << 20);
  return element_size == 0 || values <= limit / element_size;
}

void require_values_within_file(std::int64_t object_id, std::uint64_t values, std::size_t element_size,
                                const std::string& what) {
  require_input(values_fit_in_file(object_id, values, element_size),
                what + " claims " + std::to_string(values) + " values, more than its file of " +
                    std::to_string(file_size_of(object_id)) +
                    " bytes can hold even compressed (a corrupt file)");
}

Array Array::from(const Eigen::MatrixXd& matrix) {
  Array array;
  array.rank = 2;
  array.rows = matrix.rows();
  array.cols = matrix.cols();
  const RowMatrixXd rows = matrix;
  array.values = std::vector<double>(rows.data(), rows.data() + rows.size());
  return array;
}

Array Array::from(const Eigen::MatrixXi& matrix) {
  Array array;
  array.rank = 2;
  array.rows = matrix.rows();
  array.cols = matrix.cols();
  const RowMatrixXi rows = matrix;
  array.values = std::vector<std::int32_t>(rows.data(), rows.data() + rows.size());
  return array;
}

namespace {

template <typename T>
Array column_array(std::vector<T> values) {
  Array array;
  array.rows = static_cast<Eigen::Index>(values.size());
  array.values = std::move(values);
  return array;
}

}  // namespace

Array Array::from(std::vector<double> values) { return column_array(std::move(values)); }
Array Array::from(std::vector<std::int32_t> values) { return column_array(std::move(values)); }
Array Array::from(std::vector<std::uint64_t> values) { return column_array(std::move(values)); }
Array Array::from(std::vector<std::string> values) { return column_array(std::move(values)); }
Array Array::bools(std::vector<std::uint8_t> values) { return column_array(std::move(values)); }

std::string Array::type_name(Type type) {
  switch (type) {
    case Type::kFloat64:
      return "float64";
    case Type::kInt32:
      return "int32";
    case Type::kUInt8:
      return "uint8";
    case Type::kUInt64:
      return "uint64";
    case Type::kString:
      return "string";
  }
  return "?";
}

void Array::throw_type_mismatch(Type wanted) const {
  throw InputError("an array of " + type_name() + " read as " + type_name(wanted));
}

Eigen::MatrixXd Array::matrix() const {
  require_input(type() != Type::kString, "a string array has no numeric matrix");
  Eigen::MatrixXd out(rows, cols);
  std::visit(
      [&](const auto& column) {
        using Element = typename std::decay_t<decltype(column)>::value_type;
        if constexpr (std::is_arithmetic_v<Element>) {
          for (Eigen::Index r = 0; r < rows; ++r)
            for (Eigen::Index c = 0; c < cols; ++c)
              out(r, c) = static_cast<double>(column[static_cast<size_t>(r * cols + c)]);
        }
      },
      values);
  return out;
}

Array Array::rows_at(const std::vector<Eigen::Index>& indices) const {
  Array out = *this;
  for (Eigen::Index row : indices)
    require_input(row >= 0 && row < rows,
                  "row " + std::to_string(row) + " of an array of " + std::to_string(rows) + " rows");
  out.rows = static_cast<Eigen::Index>(indices.size());
  std::visit([&](const auto& column) { out.values = pick(column, cols, indices); }, values);
  return out;
}

void Array::append(const Array& other, const std::string& name) {
  require_input(type() == other.type() && rank == other.rank && (cols == other.cols || other.rows == 0),
                "array '" + name + "': cannot append " + other.type_name() + " rank " +
                    std::to_string(other.rank) + " x " + std::to_string(other.cols) + " to " + type_name() +
                    " rank " + std::to_string(rank) + " x " + std::to_string(cols));
  rows += other.rows;
  std::visit(
      [&](auto& column) {
        const auto& more = std::get<std::decay_t<decltype(column)>>(other.values);
        column.insert(column.end(), more.begin(), more.end());
      },
      values);
}

const Array& Table::at(const std::string& name, const std::string& where) const {
  const auto found = arrays.find(name);
  require_input(found != arrays.end(), (where.empty() ? "" : where + ": ") + "no dataset '" + name + "'");
  return found->second;
}

const std::string& Table::attribute(const std::string& name, const std::string& where) const {
  const auto found = string_attributes.find(name);
  require_input(found != string_attributes.end() && !found->second.values.empty(),
                (where.empty() ? "" : where + ": ") + "no string attribute '" + name + "'");
  return found->second.values.front();
}

Table read_table(const std::filesystem::path& path) {
  silence_hdf5();
  const std::string where = "'" + path.string() + "'";
  require_input(std::filesystem::exists(path), where + ": no such file");
  check_global_heaps(path);
  Handle file(H5Fopen(path.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  require_input(file.ok(), where + ": not an HDF5 file (or truncated)");
  std::vector<std::string> names;
  check_read(H5Lvisit(file, H5_INDEX_NAME, H5_ITER_INC, collect_dataset, &names),
             where + ": listing datasets");
  Table table;
  for (const std::string& name : names) table.arrays[name] = read_array(file, name, where);
  hsize_t index = 0;
  check_read(H5Aiterate2(file, H5_INDEX_NAME, H5_ITER_INC, &index, collect_attribute, &table),
             where + ": reading attributes");
  return table;
}

namespace {

constexpr const char* kTemporaryMark = ".tmp-";

/// This host's name with anything but letters, digits, '.' and '_' replaced ('-' separates the fields).
std::string host_name() {
  char buffer[256] = {};
  if (gethostname(buffer, sizeof(buffer) - 1) != 0) return "unknown";
  std::string name(buffer);
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_') c = '_';
  return name.empty() ? "unknown" : name;
}

}  // namespace

bool is_stale_temporary(const std::filesystem::path& path) {
  const std::string name = path.filename().string();
  const size_t mark = name.rfind(kTemporaryMark);
  if (mark == std::string::npos) return false;
  // host-pid-counter, the host free of '-'.
  const std::string fields = name.substr(mark + std::strlen(kTemporaryMark));
  const size_t first = fields.find('-'),
               second = fields.find('-', first == std::string::npos ? 0 : first + 1);
  if (first == std::string::npos || second == std::string::npos) return false;
  if (fields.substr(0, first) != host_name()) return false;
  const std::string pid_text = fields.substr(first + 1, second - first - 1);
  if (pid_text.empty() || pid_text.find_first_not_of("0123456789") != std::string::npos) return false;
  const long pid = std::stol(pid_text);
  return pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
}

void write_atomically(const std::filesystem::path& path,
                      const std::function<void(const std::filesystem::path&)>& write) {
  static std::atomic<int> counter{0};
  static const std::string host = host_name();
  std::filesystem::path temporary = path;
  temporary += kTemporaryMark + host + "-" + std::to_string(getpid()) + "-" + std::to_string(counter++);
  try {
    write(temporary);
    const int descriptor = ::open(temporary.c_str(), O_RDONLY);
    if (descriptor < 0 || ::fsync(descriptor) != 0) {
      const int reason = errno;
      if (descriptor >= 0) ::close(descriptor);
      throw std::system_error(reason, std::generic_category(),
                              "'" + temporary.string() + "': flushing to disk failed");
    }
    ::close(descriptor);
    std::error_code error;
    std::filesystem::rename(temporary, path, error);
    if (error)
      throw std::system_error(error,
                              "renaming '" + temporary.string() + "' to '" + path.string() + "' failed");
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw;
  }
  // The rename itself reaches the disk with the folder.
  const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : ".";
  const int descriptor = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY);
  if (descriptor >= 0) {
    ::fsync(descriptor);
    ::close(descriptor);
  }
}

void write_table(const std::filesystem::path& path, const Table& table) {
  write_atomically(path, [&](const std::filesystem::path& temporary) {
    Hdf5Writer writer(temporary);
    for (const auto& entry : table.arrays) {
      // Not a structured binding: clang 14 (the fuzz and sanitizer builds) cannot capture one in the lambda.
      const std::string& name = entry.first;
      const Array& array = entry.second;
      if (array.rank == 2) {
        if (array.type() == Array::Type::kFloat64)
          writer.write(name, Eigen::MatrixXd(array.matrix()));
        else if (array.type() == Array::Type::kInt32)
          writer.write(name, Eigen::MatrixXi(
                                 Eigen::Map<const RowMatrixXi>(array.i32().data(), array.rows, array.cols)));
        else
          throw InputError("array '" + name + "': rank 2 " + array.type_name() + " is not written by tables");
      } else {
        std::visit(
            [&](const auto& column) {
              if constexpr (std::is_same_v<std::decay_t<decltype(column)>, std::vector<std::uint8_t>>)
                writer.write_bool(name, column);
              else
                writer.write(name, column);
            },
            array.values);
      }
      for (const auto& [key, value] : array.attributes) writer.dataset_attribute(name, key, value);
    }
    for (const auto& [name, attribute] : table.string_attributes) {
      if (attribute.scalar && attribute.values.size() == 1)
        writer.attribute(name, attribute.values.front());
      else
        writer.attribute(name, attribute.values);
    }
    for (const auto& [name, value] : table.number_attributes) writer.attribute(name, value);
    writer.close();
  });
}

}  // namespace dexsynth
