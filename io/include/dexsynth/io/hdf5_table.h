#pragma once
// A whole HDF5 file in memory, as named arrays and root attributes, for the dataset pipeline: chunk files
// are read, concatenated row-wise, filtered by rows and written again without each step knowing every
// column. Array names are full paths ("objects/name", "paper/success"); the writer creates the groups.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Core>

namespace dexsynth {

/// One dataset: rank 1 (rows) or rank 2 (rows x cols), row-major, of one element type.
struct Array {
  /// The element types, in the order of Column's alternatives.
  enum class Type { kFloat64, kInt32, kUInt8, kUInt64, kString };
  using Column = std::variant<std::vector<double>, std::vector<std::int32_t>, std::vector<std::uint8_t>,
                              std::vector<std::uint64_t>, std::vector<std::string>>;

  Column values;  ///< rows x cols elements, row-major
  int rank = 1;
  Eigen::Index rows = 0, cols = 1;
  std::map<std::string, std::string> attributes;  ///< string attributes of the dataset

  static Array from(const Eigen::MatrixXd& matrix);  ///< float64, rank 2
  static Array from(const Eigen::MatrixXi& matrix);  ///< int32, rank 2
  static Array from(std::vector<double> values);
  static Array from(std::vector<std::int32_t> values);
  static Array from(std::vector<std::uint64_t> values);
  static Array from(std::vector<std::string> values);
  static Array bools(std::vector<std::uint8_t> values);

  Type type() const { return static_cast<Type>(values.index()); }
  /// The elements as their own type; each throws InputError naming both types when the array holds another.
  const std::vector<double>& f64() const { return column<double>(); }
  const std::vector<std::int32_t>& i32() const { return column<std::int32_t>(); }
  const std::vector<std::uint8_t>& u8() const { return column<std::uint8_t>(); }
  const std::vector<std::uint64_t>& u64() const { return column<std::uint64_t>(); }
  const std::vector<std::string>& text() const { return column<std::string>(); }

  /// Numeric arrays as a rows x cols matrix of doubles; throws InputError for strings.
  Eigen::MatrixXd matrix() const;
  /// A new array of the given rows, in that order.
  Array rows_at(const std::vector<Eigen::Index>& indices) const;
  /// Appends the rows of `other`; throws InputError unless type, rank and cols agree.
  void append(const Array& other, const std::string& name = "");
  std::string type_name() const { return type_name(type()); }
  static std::string type_name(Type type);

 private:
  template <typename T>
  const std::vector<T>& column() const {
    if (const auto* found = std::get_if<std::vector<T>>(&values)) return *found;
    throw_type_mismatch(static_cast<Type>(Column(std::vector<T>()).index()));
  }
  [[noreturn]] void throw_type_mismatch(Type wanted) const;
};

struct StringAttribute {
  std::vector<std::string> values;
  bool scalar = true;  ///< one value, stored as a scalar (else a 1-D list)
};

struct Table {
  std::map<std::string, Array> arrays;
  std::map<std::string, StringAttribute> string_attributes;  ///< of the root group
  std::map<std::string, double> number_attributes;           ///< of the root group

  bool has(const std::string& name) const { return arrays.count(name) > 0; }
  /// The named array; throws InputError naming it and `where` when absent.
  const Array& at(const std::string& name, const std::string& where = "") const;
  /// A root string attribute's first value; throws InputError when absent.
  const std::string& attribute(const std::string& name, const std::string& where = "") const;
  void set_attribute(const std::string& name, std::string value) {
    string_attributes[name] = {{std::move(value)}, true};
  }
};

/// Every dataset (in every group) and the root attributes. Float datasets are read as float64, signed
/// integers of up to 32 bits as int32, uint8 as uint8, 64-bit unsigned as uint64, strings (vlen or
/// fixed) as strings. Throws InputError for a missing or unreadable file and other element types.
Table read_table(const std::filesystem::path& path);

/// Throws InputError when HDF5 1.10 would loop for ever or read out of bounds on the variable-length
/// strings of the HDF5 file at `path`: a global heap collection (where they are) that HDF5's parser would
/// misread, named by its byte; else, when a child process that reads every string of the file dies or
/// hangs (a corrupt reference into a collection). Every reader of dexsynth calls it before H5Fopen. A
/// file that cannot be opened, or is not HDF5, passes (H5Fopen says why). Costs one fork per file.
void check_global_heaps(const std::filesystem::path& path);

/// Throws InputError naming `what` unless the HDF5 datatype `type_id` (an hid_t) has an element size that
/// real numbers or strings have: at most 16 bytes for an integer or a float, at most 1 MiB for a
/// fixed-length string. HDF5 allocates and zeroes a conversion buffer of count x that size before it reads,
/// so a corrupt datatype message (fuzz_table: a float of three values claiming gigabytes each) cost 4 GB
/// and 25 s before the read failed. Every reader of numbers and strings calls it before reading.
void require_plausible_element_size(std::int64_t type_id, const std::string& what);

/// Whether `values` elements of `element_size` bytes could come from the file holding the dataset or
/// attribute `object_id` (an hid_t): at most 1,100 times the file's size (deflate, HDF5's strongest
/// standard filter, expands at most about 1,032 times) plus 1 MiB. A corrupt dataspace can claim any count,
/// and readers allocate for it (fuzz_table, fuzz_grasp_file: 8 GB and 36 s for a 6 kB file).
bool values_fit_in_file(std::int64_t object_id, std::uint64_t values, std::size_t element_size);

/// Throws InputError naming `what` unless values_fit_in_file.
void require_values_within_file(std::int64_t object_id, std::uint64_t values, std::size_t element_size,
                                const std::string& what);

/// Writes the table to `path` atomically: into a temporary file beside it, flushed to disk, then renamed,
/// so a reader (or a run killed at any moment) sees the old file or the whole new one, never a part.
/// Throws InputError when the folder is not writable, std::runtime_error when writing fails (a full disk);
/// the temporary file is removed either way.
void write_table(const std::filesystem::path& path, const Table& table);

/// Writes `path` through `write(temporary)`, then fsyncs and renames it into place (see write_table).
void write_atomically(const std::filesystem::path& path,
                      const std::function<void(const std::filesystem::path&)>& write);

/// A temporary of write_atomically ("<name>.tmp-<host>-<pid>-<n>") that a killed process left behind: one
/// made on this host by a process that no longer exists. Others (this host's live processes, other hosts
/// of an MPI run on a shared folder) are not stale.
bool is_stale_temporary(const std::filesystem::path& path);

}  // namespace dexsynth
