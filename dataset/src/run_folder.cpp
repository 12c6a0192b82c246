#include "run_folder.h"

#include <chrono>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <fcntl.h>
#include <unistd.h>

#include "dexsynth/core/error.h"
#include "dexsynth/core/hash.h"
#include "dexsynth/io/hdf5_table.h"

namespace dexsynth::run_folder {

void prepare(const std::filesystem::path& folder) {
  std::error_code error;
  std::filesystem::create_directories(folder, error);
  require_input(!error && std::filesystem::is_directory(folder),
                "output folder '" + folder.string() + "': cannot be created (" + error.message() + ")");
  const std::filesystem::path probe = folder / (".write-test-" + std::to_string(getpid()));
  const int descriptor = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const bool writable = descriptor >= 0 && ::write(descriptor, "x", 1) == 1;
  const std::string reason = std::strerror(errno);
  if (descriptor >= 0) ::close(descriptor);
  std::filesystem::remove(probe, error);
  require_input(writable, "output folder '" + folder.string() + "': not writable (" + reason + ")");
}

int remove_stale_temporaries(const std::filesystem::path& folder, const std::filesystem::path& log_file,
                             const std::string& only_of) {
  std::vector<std::filesystem::path> stale;
  std::error_code error;
  if (only_of.empty()) {
    for (auto it = std::filesystem::recursive_directory_iterator(folder, error);
         !error && it != std::filesystem::recursive_directory_iterator(); it.increment(error))
      if (it->is_regular_file(error) && is_stale_temporary(it->path())) stale.push_back(it->path());
  } else {
    for (auto it = std::filesystem::directory_iterator(folder, error);
         !error && it != std::filesystem::directory_iterator(); it.increment(error))
      if (it->path().filename().string().rfind(only_of + ".tmp-", 0) == 0 && is_stale_temporary(it->path()))
        stale.push_back(it->path());
  }
  int removed = 0;
  for (const std::filesystem::path& path : stale)
    if (std::filesystem::remove(path, error)) {
      ++removed;
      log(log_file,
          "removed " + path.lexically_relative(folder).string() + ", left by a process that is gone");
    }
  return removed;
}

namespace {
// The first path at which two JSON values differ, "" when equal.
std::string first_difference(const nlohmann::json& a, const nlohmann::json& b, const std::string& path) {
  if (a.is_object() && b.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it) {
      if (path.empty() && it.key() == "version") continue;
      if (!b.contains(it.key())) return path + it.key();
      const std::string inner = first_difference(it.value(), b.at(it.key()), path + it.key() + ".");
      if (!inner.empty()) return inner;
    }
    for (auto it = b.begin(); it != b.end(); ++it)
      if (!a.contains(it.key()) && !(path.empty() && it.key() == "version")) return path + it.key();
    return "";
  }
  return a == b ? "" : (path.empty() ? std::string("(root)") : path.substr(0, path.size() - 1));
}
}  // namespace

void check_or_write_settings(const std::filesystem::path& file, const nlohmann::json& settings,
                             const std::string& what) {
  if (std::filesystem::exists(file)) {
    std::ifstream in(file);
    nlohmann::json stored;
    try {
      in >> stored;
    } catch (const std::exception& error) {
      throw InputError("'" + file.string() + "': unreadable settings (" + error.what() +
                       "); remove the folder or pick another output");
    }
    const std::string difference = first_difference(stored, settings, "");
    require_input(difference.empty(),
                  "'" + file.parent_path().string() + "' holds a " + what + " with other settings: '" +
                      difference + "' differs (stored in '" + file.string() +
                      "'); run with the same options to resume it, or give another output");
    return;
  }
  write_atomically(file, [&](const std::filesystem::path& temporary) {
    std::ofstream out(temporary);
    out << settings.dump(2) << "\n";
    if (!out.good()) throw std::runtime_error("writing '" + temporary.string() + "' failed");
  });
}

void log(const std::filesystem::path& log_file, const std::string& line) {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  std::ostringstream text;
  text << std::put_time(&utc, "%Y-%m-%dT%H:%M:%SZ") << " [pid " << getpid() << "] " << line << "\n";
  const std::string bytes = text.str();
  const int descriptor = ::open(log_file.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (descriptor < 0) return;  // the log is a record, not the data: never fail a run for it
  [[maybe_unused]] const ssize_t written = ::write(descriptor, bytes.data(), bytes.size());
  ::close(descriptor);
}

bool chunk_present(const std::filesystem::path& path, const std::filesystem::path& log_file) {
  if (!std::filesystem::exists(path)) return false;
  try {
    read_table(path);
    return true;
  } catch (const std::exception& error) {
    log(log_file, "unreadable chunk '" + path.string() + "' removed, it is made again: " + error.what());
    std::error_code ignored;
    std::filesystem::remove(path, ignored);
    return false;
  }
}

std::string file_hash(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  require_input(in.good(), "'" + path.string() + "': cannot read");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ostringstream out;
  out << std::hex << std::setw(16) << std::setfill('0') << fnv1a(bytes);
  return out.str();
}

}  // namespace dexsynth::run_folder
