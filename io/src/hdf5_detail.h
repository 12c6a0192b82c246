#pragma once
// Small pieces of the HDF5 C API shared by the grasp files and the generic tables (private to io/).

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include <hdf5.h>

#include "dexsynth/core/error.h"
#include "dexsynth/io/hdf5_table.h"

namespace dexsynth::hdf5_detail {

// HDF5 prints its error stack to stderr by default; we report errors ourselves.
inline void silence_hdf5() {
  static bool done = false;
  if (!done) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    done = true;
  }
}

// Closes an HDF5 handle on scope exit.
struct Handle {
  hid_t id = -1;
  herr_t (*closer)(hid_t) = nullptr;
  Handle(hid_t value, herr_t (*close)(hid_t)) : id(value), closer(close) {}
  ~Handle() {
    if (id >= 0 && closer) closer(id);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  operator hid_t() const { return id; }
  bool ok() const { return id >= 0; }
};

/// A read that fails is a bad file (truncated, corrupt), not a broken program: an InputError.
inline void check_read(herr_t status, const std::string& what) {
  require_input(status >= 0, what + " failed (a truncated or corrupt file)");
}

inline hid_t vlen_utf8() {
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  return type;
}

// Reads a string or string-list attribute (vlen or fixed length).
inline std::vector<std::string> read_strings(hid_t attribute) {
  Handle type(H5Aget_type(attribute), H5Tclose);
  Handle space(H5Aget_space(attribute), H5Sclose);
  require_input(H5Tget_class(type) == H5T_STRING, "attribute is not a string");
  require_plausible_element_size(type, "a string attribute");
  const hssize_t count = std::max<hssize_t>(1, H5Sget_simple_extent_npoints(space));
  // A claim of more strings than the file holds is a corrupt dataspace, refused before a buffer for them
  // is allocated.
  require_values_within_file(attribute, static_cast<std::uint64_t>(count), 16, "a string attribute");
  std::vector<std::string> values;
  if (H5Tis_variable_str(type) > 0) {
    Handle memory(vlen_utf8(), H5Tclose);
    std::vector<char*> buffer(count, nullptr);
    const herr_t status = H5Aread(attribute, memory, buffer.data());
    // Reclaimed on failure too: a read that fails part-way has allocated some strings (fuzz_grasp_file).
    if (status >= 0)
      for (char* s : buffer) values.emplace_back(s ? s : "");
    Handle dataspace(H5Aget_space(attribute), H5Sclose);
    H5Dvlen_reclaim(memory, dataspace, H5P_DEFAULT, buffer.data());
    require_input(status >= 0, "a string attribute cannot be read (a truncated or corrupt file)");
  } else {
    const size_t size = H5Tget_size(type);
    std::vector<char> buffer(size * count + 1, '\0');
    check_read(H5Aread(attribute, type, buffer.data()), "reading a string attribute");
    for (hssize_t i = 0; i < count; ++i) {
      std::string s(buffer.data() + i * size, size);
      s.erase(s.find_last_not_of(std::string("\0 ", 2)) + 1);
      values.push_back(s);
    }
  }
  return values;
}

}  // namespace dexsynth::hdf5_detail
