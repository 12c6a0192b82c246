// HDF5 1.10 (Debian bookworm's) trusts the global heap collections of a file, where variable-length
// strings live: a free-space object of size zero makes its collection parser loop for ever, and an object
// that claims more bytes than its collection holds makes H5HG_read copy past the end of the buffer (both
// found by fuzz_grasp_file and fuzz_table, docs/RELIABILITY.md). dexsynth cannot intercept the parser, so
// it walks every collection the same way before HDF5 does and refuses a file the parser would misread.
// The layout is the HDF5 file format specification's, "Global Heap" (version 1).
// A string's reference into a collection (its object index) can be corrupt too, and H5HG_read then reads
// through an index beyond its table (fuzz_grasp_file: signal 11). Those references sit in attribute
// messages that the HDF5 API does not expose raw, so a child process reads every string first: if HDF5
// dies or hangs there, the file is refused and the caller's process never reads it.

#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <hdf5.h>

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DEXSYNTH_ADDRESS_SANITIZER 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(DEXSYNTH_ADDRESS_SANITIZER)
#include <sanitizer/common_interface_defs.h>
#endif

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

/// What the superblock says (the first one, searched where HDF5 searches: offset 0, then 512, 1024, ...).
struct Superblock {
  int lengths = 0;  ///< size of lengths (2, 4 or 8 bytes); 0 when no superblock was found
  std::string fault;
};

Superblock read_superblock(const unsigned char* file, std::uint64_t size) {
  static const unsigned char kSignature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  Superblock superblock;
  for (std::uint64_t at = 0; at + 16 <= size; at = at == 0 ? 512 : at * 2) {
    if (std::memcmp(file + at, kSignature, 8) != 0) continue;
    const int version = file[at + 8];
    const int offsets = version <= 1 ? file[at + 13] : file[at + 9];
    const int lengths = version <= 1 ? file[at + 14] : file[at + 10];
    if (lengths != 2 && lengths != 4 && lengths != 8) return superblock;
    superblock.lengths = lengths;
    // Versions 0 and 1 may name a driver information block, whose size HDF5 allocates and reads (past the
    // end of the file it reads zeros): a claimed 4 GB made `refine` resident at 4 GB for a 126-byte file.
    const std::uint64_t addresses = at + (version == 0 ? 24 : 28);
    if (version <= 1 && (offsets == 4 || offsets == 8) && addresses + 4 * offsets <= size) {
      const std::uint64_t base = decode(file + addresses, offsets);
      const std::uint64_t driver = decode(file + addresses + 3 * offsets, offsets);
      const bool defined = driver != (offsets == 8 ? ~std::uint64_t{0} : std::uint64_t{0xffffffff});
      if (defined) {
        const std::uint64_t block = base + driver;
        if (block > size || size - block < 16 || decode(file + block + 4, 4) > size - block - 16)
          superblock.fault = "the superblock's driver information block runs past the end of the file";
      }
    }
    return superblock;
  }
  return superblock;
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

/// Reads of strings that HDF5 refused in the child (a corrupt reference, or more memory than it may use).
int g_failed_string_reads = 0;

/// The child's exit status when HDF5 refused to read some of the strings.
constexpr int kStringReadFailed = 3;

/// Reads a variable-length string attribute or dataset whole and gives the strings back to HDF5.
herr_t read_strings_of(hid_t object, hid_t type, hid_t space,
                       const std::function<herr_t(hid_t, void*)>& read) {
  if (H5Tget_class(type) != H5T_STRING || H5Tis_variable_str(type) <= 0) return 0;
  const hssize_t count = H5Sget_simple_extent_npoints(space);
  // The readers refuse such claims themselves (a vlen string is a 16-byte reference in the file).
  if (count < 0 || !values_fit_in_file(object, static_cast<std::uint64_t>(count), 16)) return 0;
  std::vector<char*> strings(static_cast<std::size_t>(std::max<hssize_t>(count, 1)), nullptr);
  const hid_t memory = H5Tcopy(H5T_C_S1);
  H5Tset_size(memory, H5T_VARIABLE);
  H5Tset_cset(memory, H5Tget_cset(type));  // HDF5 converts no vlen string between character sets
  const herr_t status = read(memory, strings.data());
  if (status < 0) ++g_failed_string_reads;
  H5Dvlen_reclaim(memory, space, H5P_DEFAULT, strings.data());
  H5Tclose(memory);
  return status;
}

herr_t read_attribute_strings(hid_t location, const char* name, const H5A_info_t*, void*) {
  const hid_t attribute = H5Aopen(location, name, H5P_DEFAULT);
  if (attribute < 0) return 0;
  const hid_t type = H5Aget_type(attribute), space = H5Aget_space(attribute);
  read_strings_of(attribute, type, space,
                  [&](hid_t memory, void* buffer) { return H5Aread(attribute, memory, buffer); });
  H5Sclose(space);
  H5Tclose(type);
  H5Aclose(attribute);
  return 0;
}

herr_t read_object_strings(hid_t root, const char* name, const H5O_info_t* info, void*) {
  const hid_t object = H5Oopen(root, name, H5P_DEFAULT);
  if (object < 0) return 0;
  hsize_t index = 0;
  H5Aiterate2(object, H5_INDEX_NAME, H5_ITER_INC, &index, read_attribute_strings, nullptr);
  if (info->type == H5O_TYPE_DATASET) {
    const hid_t type = H5Dget_type(object), space = H5Dget_space(object);
    read_strings_of(object, type, space, [&](hid_t memory, void* buffer) {
      return H5Dread(object, memory, H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer);
    });
    H5Sclose(space);
    H5Tclose(type);
  }
  H5Oclose(object);
  return 0;
}

/// The memory the string-reading child may take beyond what it has. A string's bytes lie uncompressed in the
/// file's global heaps, so a real file's strings need about the file's size; 256 MiB is room for HDF5's
/// buffers and for one pointer per string of a compressed dataset. A corrupt length claims more.
[[maybe_unused]] std::uint64_t string_read_allowance(std::uint64_t file_size) {
  return std::min<std::uint64_t>(std::uint64_t{1} << 30, (std::uint64_t{256} << 20) + 16 * file_size);
}

/// In a child process: every string of every object (what any reader could ask for). The child leaves
/// with _exit: the parent's HDF5 files must not be flushed or closed by a copy of the library.
[[noreturn]] void read_every_string_and_exit(const std::filesystem::path& path,
                                             [[maybe_unused]] std::uint64_t file_size) {
  // Die of the signal itself: the parent's handlers (a crash reporter, a sanitizer, libFuzzer writing a
  // crash input) are for the parent's crashes, and this one is expected.
  for (int signal_number : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) std::signal(signal_number, SIG_DFL);
#if defined(__SANITIZE_ADDRESS__) || defined(DEXSYNTH_ADDRESS_SANITIZER)
  // So is a sanitizer's report of it: without this, libFuzzer's death callback wrote the child's expected
  // crash as a finding (fuzz_table, round 7); the exit status still tells the parent.
  __sanitizer_set_death_callback(nullptr);
#else
  // A corrupt string reference can claim gigabytes, which HDF5 allocates and zeroes before it finds out
  // (fuzz_table: 8.4 GB and 31 s for a 6 kB file): the child may use string_read_allowance more than it
  // has, and a read that fails for it refuses the file. (Not under ASan, whose shadow memory needs the
  // address space; the fuzzers cap allocations with its max_allocation_size_mb instead.)
  if (std::FILE* statm = std::fopen("/proc/self/statm", "r")) {
    unsigned long pages = 0;
    if (std::fscanf(statm, "%lu", &pages) == 1) {
      const rlim_t limit =
          static_cast<rlim_t>(pages) * ::sysconf(_SC_PAGESIZE) + string_read_allowance(file_size);
      const struct rlimit address_space { limit, limit };
      ::setrlimit(RLIMIT_AS, &address_space);
    }
    std::fclose(statm);
  }
#endif
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file >= 0) H5Ovisit2(file, H5_INDEX_NAME, H5_ITER_INC, read_object_strings, nullptr, H5O_INFO_BASIC);
  _exit(g_failed_string_reads > 0 ? kStringReadFailed : 0);
}

/// Why the child reading `path`'s strings failed (a signal, or no end within the time limit), or empty.
std::string probe_strings(const std::filesystem::path& path, std::uint64_t file_size) {
  const pid_t child = ::fork();
  if (child < 0) return {};  // no process to spare: the heap walk above is what is checked
  if (child == 0) read_every_string_and_exit(path, file_size);
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::seconds(60);
  int status = 0;
  auto pause = std::chrono::microseconds(200);
  pid_t waited = 0;
  while ((waited = ::waitpid(child, &status, WNOHANG)) == 0 || (waited < 0 && errno == EINTR)) {
    if (Clock::now() > deadline) {
      ::kill(child, SIGKILL);
      ::waitpid(child, &status, 0);
      return "HDF5 did not finish reading its variable-length strings within 60 s";
    }
    std::this_thread::sleep_for(pause);
    pause = std::min(2 * pause, std::chrono::microseconds(1000));
  }
  if (waited < 0) return {};  // not our child to wait for (SIGCHLD ignored by the caller): nothing known
  if (WIFSIGNALED(status))
    return std::string("HDF5 crashed reading its variable-length strings (signal ") +
           std::to_string(WTERMSIG(status)) + ", " + ::strsignal(WTERMSIG(status)) + ")";
  if (WEXITSTATUS(status) == kStringReadFailed)
    return "HDF5 could not read its variable-length strings (a corrupt reference, or strings claiming more "
           "memory than the file could need)";
  // Anything else is a sanitizer's report of a crash.
  if (WEXITSTATUS(status) != 0)
    return "HDF5 crashed reading its variable-length strings (exit status " +
           std::to_string(WEXITSTATUS(status)) + ")";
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
  const Superblock superblock = read_superblock(file, file_size);
  std::string fault = superblock.fault.empty() ? "" : "corrupt HDF5 superblock: " + superblock.fault;
  if (const int lengths = superblock.lengths; lengths > 0 && fault.empty()) {
    // Every place HDF5 could load a collection from: its signature and version 1 ("GCOL" 0x01).
    static const unsigned char kCollection[5] = {'G', 'C', 'O', 'L', 1};
    const unsigned char* end = file + file_size;
    for (const unsigned char* p = file; fault.empty();) {
      p = static_cast<const unsigned char*>(memmem(p, end - p, kCollection, sizeof kCollection));
      if (p == nullptr) break;
      const auto at = static_cast<std::uint64_t>(p - file);
      if (std::string why = collection_fault(file, file_size, at, lengths); !why.empty())
        fault =
            "corrupt HDF5 global heap (variable-length strings) at byte " + std::to_string(at) + ": " + why;
      ++p;
    }
  }
  ::munmap(mapped, file_size);
  if (fault.empty()) {
    const std::string crash = probe_strings(path, file_size);
    if (crash.empty()) return;
    fault = "a corrupt HDF5 file: " + crash;
  }
  std::string message(1, '\'');  // built by appends: GCC 12 warns falsely on "'" + string
  message.append(path.string()).append("': ").append(fault);
  throw InputError(message);
}

}  // namespace dexsynth
