#pragma once
// What the build and the filter share about a run folder: its settings file, its log and its chunk
// files (private to dataset/).

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace dexsynth::run_folder {

/// Creates `folder` (and parents) and checks that files can be made in it; throws InputError naming it.
void prepare(const std::filesystem::path& folder);

/// Removes the temporaries a killed process of this host left (is_stale_temporary), logging each: anywhere
/// below `folder`, or with `only_of` a file name, only that file's temporaries directly in `folder`.
/// Returns how many.
int remove_stale_temporaries(const std::filesystem::path& folder, const std::filesystem::path& log_file,
                             const std::string& only_of = {});

/// Writes `settings` to `file` when absent; else throws InputError unless the stored settings are the
/// same (the field "version" excepted), naming the first field that differs.
void check_or_write_settings(const std::filesystem::path& file, const nlohmann::json& settings,
                             const std::string& what);

/// Appends a time-stamped line to `log` (one write, so lines of concurrent processes do not mix).
void log(const std::filesystem::path& log, const std::string& line);

/// Whether `path` holds a complete chunk (written by rename, so present means complete; an unreadable
/// one is removed and reported false).
bool chunk_present(const std::filesystem::path& path, const std::filesystem::path& log_file);

/// Content hash (FNV-1a) of a file's bytes, as 16 hex digits.
std::string file_hash(const std::filesystem::path& path);

}  // namespace dexsynth::run_folder
