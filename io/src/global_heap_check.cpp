// HDF5 1.10 (Debian bookworm's) trusts the global heap collections of a file, where variable-length
// strings live: a free-space object of size zero makes its collection parser loop for ever, and an object
// that claims more bytes than its collection holds makes H5HG_read copy past the end of the buffer (both
// found by fuzz_grasp_file and fuzz_table, docs/RELIABILITY.md). dexsynth cannot intercept the parser, so
// it walks every collection the same way before HDF5 does and refuses a file the parser would misread.
// The layout is the HDF5 file format specification's, "Global Heap" (version 1).

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <string>

#include "dexsynth/core/error.h"
#include "dexsynth/io/hdf5_table.h"

namespace dexsynth {
namespace {

/// A little-endian unsigned integer of `bytes` bytes (HDF5 stores its lengths that way).
std::uint64_t decode(const unsigned char* p, int bytes) {
  std::uint64_t value = 0;
  for (int i = bytes - 1; i >= 0; --i) value = (value << 8) | p[i];
  return value;
}

std::uint64_t align8(std::uint64_t n) { return (n + 7) & ~std::uint64_t{7}; }

/// The superblock's "size of lengths" (2, 4 or 8 bytes), searched where HDF5 searches: offset 0, then
/// 512, 1024, 2048, ... (a user block before it). 0 when no superblock is found.
int size_of_lengths(const unsigned char* file, std::uint64_t size) {
  static const unsigned char kSignature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  for (std::uint64_t at = 0; at + 16 <= size; at = at == 0 ? 512 : at * 2) {
    if (std::memcmp(file + at, kSignature, 8) != 0) continue;
    const int version = file[at + 8];
    const int lengths = version <= 1 ? file[at + 14] : file[at + 10];
    return lengths == 2 || lengths == 4 || lengths == 8 ? lengths : 0;
  }
  return 0;
}

/// Why HDF5's parser would misread the collection starting at `begin`, or empty when it would not.
std::string collection_fault(const unsigned char* file, std::uint64_t file_size, std::uint64_t begin,
                             int lengths) {
  const std::uint64_t header = align8(8 + lengths), object_header = 8 + lengths;
  if (begin + header > file_size) return "its header runs past the end of the file";
  const std::uint64_t size = decode(file + begin + 8, lengths);
  if (size < header || size > file_size - begin)
    return "it claims " + std::to_string(size) + " bytes, the file has " + std::to_string(file_size - begin) +
           " from there";
  const unsigned char* chunk = file + begin;
  for (std::uint64_t at = header; at < size;) {
    if (at + object_header > size) break;  // too small for an object: HDF5 takes it as free space
    const unsigned index = static_cast<unsigned>(decode(chunk + at, 2));
    const std::uint64_t object_size = decode(chunk + at + 8, lengths);
    if (object_size > size)
      return "object " + std::to_string(index) + " claims " + std::to_string(object_size) +
             " bytes in a collection of " + std::to_string(size);
    const std::uint64_t need = index > 0 ? object_header + align8(object_size) : object_size;
    if (need == 0) return "its free space has size zero";
    if (at + need > size || (index > 0 && at + object_header + object_size > size))
      return "object " + std::to_string(index) + " runs past the collection's end";
    at += need;
  }
  return {};
}

}  // namespace

void check_global_heaps(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return;  // the caller's own open reports it
  struct stat info {};
  if (::fstat(fd, &info) != 0 || info.st_size <= 0) {
    ::close(fd);
    return;
  }
  const auto file_size = static_cast<std::uint64_t>(info.st_size);
  void* mapped = ::mmap(nullptr, file_size, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (mapped == MAP_FAILED) return;
  const auto* file = static_cast<const unsigned char*>(mapped);
  std::string fault;
  std::uint64_t fault_at = 0;
  if (const int lengths = size_of_lengths(file, file_size); lengths > 0) {
    // Every place HDF5 could load a collection from: its signature and version 1 ("GCOL" 0x01).
    static const unsigned char kCollection[5] = {'G', 'C', 'O', 'L', 1};
    const unsigned char* end = file + file_size;
    for (const unsigned char* p = file; fault.empty();) {
      p = static_cast<const unsigned char*>(memmem(p, end - p, kCollection, sizeof kCollection));
      if (p == nullptr) break;
      fault_at = static_cast<std::uint64_t>(p - file);
      fault = collection_fault(file, file_size, fault_at, lengths);
      ++p;
    }
  }
  ::munmap(mapped, file_size);
  if (fault.empty()) return;
  std::string message(1, '\'');  // built by appends: GCC 12 warns falsely on "'" + string
  message.append(path.string()).append("': corrupt HDF5 global heap (variable-length strings) at byte ");
  message.append(std::to_string(fault_at)).append(": ").append(fault);
  throw InputError(message);
}

}  // namespace dexsynth
