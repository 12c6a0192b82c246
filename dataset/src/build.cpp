#include "dexsynth/dataset/build.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <mutex>
#include <sstream>
#include <system_error>

#include <nlohmann/json.hpp>

#include "dexsynth/core/error.h"
#include "dexsynth/core/hash.h"
#include "dexsynth/dataset/synthesis_table.h"
#include "dexsynth/io/hdf5_table.h"
#include "dexsynth/kinematics/hand_model.h"
#include "run_folder.h"

namespace dexsynth {
namespace {

namespace fs = std::filesystem;

constexpr double kReferenceDensity = 500.0;  // the paper protocol's, for the object table's mass

std::string object_folder_name(int object_index, const std::string& name) {
  std::ostringstream out;
  out << std::setw(4) << std::setfill('0') << object_index << "-" << name;
  return out.str();
}

fs::path failed_marker(const fs::path& directory, int object_index, const std::string& name) {
  return directory / "chunks" / object_folder_name(object_index, name) / "failed.txt";
}

int num_chunks(const BuildOptions& options) {
  return (options.grasps_per_object + options.chunk_size - 1) / options.chunk_size;
}

std::uint64_t object_seed(std::uint64_t seed, const std::string& name) {
  return split_seed(seed, fnv1a(name));
}

nlohmann::json settings_json(const BuildOptions& options) {
  nlohmann::json objects = nlohmann::json::array();
  for (const ObjectSource& object : options.objects)
    objects.push_back({{"name", object.name}, {"source", object.source}});
  nlohmann::json settings = {{"format", "dexsynth-dataset-run 2"},
                             {"hand_urdf", fs::absolute(options.hand_urdf).lexically_normal().string()},
                             {"hand_content_hash", run_folder::file_hash(options.hand_urdf)},
                             {"grasps_per_object", options.grasps_per_object},
                             {"chunk_size", options.chunk_size},
                             {"seed", options.seed},
                             {"distance", options.distance},
                             {"solid", options.solid_with_pieces ? "mesh+pieces" : "mesh"},
                             {"synthesis", nlohmann::json::parse(synthesis_options_json(options.synthesis))},
                             {"objects", objects},
                             {"version", DEXSYNTH_VERSION}};
  // Only where set: a run folder of the random initialiser reads as before and still resumes.
  if (options.starts) {
    settings["init"] = {{"name", options.init}};
    if (!options.init_file.empty())
      settings["init"]["file_content_hash"] = run_folder::file_hash(options.init_file);
  }
  return settings;
}

void check_options(const BuildOptions& options) {
  require_input(options.grasps_per_object >= 1,
                "--grasps-per-object " + std::to_string(options.grasps_per_object) + ": must be at least 1");
  require_input(options.chunk_size >= 1,
                "--chunk-size " + std::to_string(options.chunk_size) + ": must be at least 1");
  require_input(!options.objects.empty(), "--objects: no object given");
  require_input(fs::is_regular_file(options.hand_urdf),
                "--hand '" + options.hand_urdf.string() + "': no such file");
  require_input(
      options.shard.count >= 1 && options.shard.index >= 0 && options.shard.index < options.shard.count,
      "--shard " + options.shard.describe() + ": expected i/N with 0 <= i < N");
}

}  // namespace

fs::path chunk_path(const fs::path& directory, int object_index, const std::string& object_name, int chunk) {
  std::ostringstream file;
  file << std::setw(4) << std::setfill('0') << chunk << ".h5";
  return directory / "chunks" / object_folder_name(object_index, object_name) / file.str();
}

BuildReport build_dataset(const BuildOptions& options, const fs::path& directory,
                          const BuildProgress& progress) {
  const auto begin = std::chrono::steady_clock::now();
  check_options(options);
  run_folder::prepare(directory);
  const fs::path log_file = directory / "log.txt";
  run_folder::check_or_write_settings(directory / "run.json", settings_json(options), "dataset build");
  run_folder::remove_stale_temporaries(directory, log_file);
  const HandModel hand = HandModel::from_urdf(options.hand_urdf);
  const int chunks_per_object = num_chunks(options);
  const int num_objects = static_cast<int>(options.objects.size());

  BuildReport report;
  report.chunks_total = static_cast<long>(chunks_per_object) * num_objects;
  // What this shard owns and what is left of it.
  long grasps_owned = 0, grasps_done = 0;
  std::vector<std::vector<int>> todo(num_objects);
  for (int o = 0; o < num_objects; ++o)
    for (int c = 0; c < chunks_per_object; ++c) {
      if (!options.shard.owns(static_cast<long>(o) * chunks_per_object + c)) continue;
      const int size = std::min(options.chunk_size, options.grasps_per_object - c * options.chunk_size);
      ++report.chunks_owned;
      grasps_owned += size;
      if (run_folder::chunk_present(chunk_path(directory, o, options.objects[o].name, c), log_file)) {
        ++report.chunks_present;
        grasps_done += size;
      } else {
        todo[o].push_back(c);
      }
    }
  run_folder::log(log_file, "build: shard " + options.shard.describe() + " starts, " +
                                std::to_string(report.chunks_owned - report.chunks_present) + " of its " +
                                std::to_string(report.chunks_owned) + " chunks to make");
  if (progress) progress(grasps_done, grasps_owned, "");

  fs::create_directories(directory / "cache");
  for (int o = 0; o < num_objects; ++o) {
    if (todo[o].empty()) continue;
    const ObjectSource& object = options.objects[o];
    const fs::path marker = failed_marker(directory, o, object.name);
    fs::create_directories(marker.parent_path());
    const std::uint64_t seed = object_seed(options.seed, object.name);
    std::optional<SynthesisTarget> target;
    try {
      target =
          load_synthesis_target(object.source, options.distance, seed,
                                directory / "cache" / (object.name + ".grid"), options.solid_with_pieces);
      target->prepare_retries(hand, options.synthesis);
    } catch (const std::exception& error) {
      const std::string reason = error.what();
      run_folder::log(log_file, "object " + object.name + " ('" + object.source + "') skipped: " + reason);
      write_atomically(marker,
                       [&](const fs::path& temporary) { std::ofstream(temporary) << reason << "\n"; });
      report.failed_objects.push_back(object.name + ": " + reason);
      for (int c : todo[o])
        grasps_done += std::min(options.chunk_size, options.grasps_per_object - c * options.chunk_size);
      if (progress) progress(grasps_done, grasps_owned, object.name);
      continue;
    }
    std::error_code ignored;
    fs::remove(marker, ignored);  // loads now (a fixed file, a bigger machine)
    const MassProperties& mass = target->model->mass_properties();
    for (int c : todo[o]) {
      SynthesisOptions synthesis = options.synthesis;
      synthesis.seed = seed;
      synthesis.first_index = static_cast<std::uint64_t>(c) * options.chunk_size;
      synthesis.num_grasps = std::min(options.chunk_size, options.grasps_per_object - c * options.chunk_size);
      const long done_before = grasps_done;
      SynthesisResult result;
      try {
        if (options.starts)
          synthesis.initial_q_full =
              options.starts(*target->model, seed, synthesis.first_index, synthesis.num_grasps);
        result = synthesize(hand, target->view(), synthesis, [&](int done, int) {
          if (progress) progress(done_before + done, grasps_owned, object.name);
        });
      } catch (const InputError& error) {
        // Bad for this object (too small for the hand, ...): skip it like an unloadable one.
        run_folder::log(log_file, "object " + object.name + " skipped: " + error.what());
        write_atomically(
            marker, [&](const fs::path& temporary) { std::ofstream(temporary) << error.what() << "\n"; });
        report.failed_objects.push_back(object.name + ": " + error.what());
        break;
      }
      Table chunk = synthesis_table(hand, result);
      const int n = synthesis.num_grasps;
      std::vector<std::int32_t> object_index(n, o), grasp_index(n);
      for (int i = 0; i < n; ++i) grasp_index[i] = static_cast<std::int32_t>(synthesis.first_index) + i;
      chunk.arrays["object_index"] = Array::from(std::move(object_index));
      chunk.arrays["grasp_index"] = Array::from(std::move(grasp_index));
      chunk.set_attribute("object_name", object.name);
      chunk.set_attribute("object_source", object.source);
      chunk.set_attribute("object_content_hash", std::to_string(target->model->content_hash()));
      chunk.number_attributes["object_volume"] = mass.volume;
      chunk.number_attributes["object_scale"] = 1.0;
      const fs::path file = chunk_path(directory, o, object.name, c);
      try {
        write_table(file, chunk);
      } catch (const std::system_error& error) {
        // A full disk, an I/O error: the reason (errno's) ends the message, and main() reports it as an
        // error of the run, not of the program.
        throw std::system_error(error.code(), "writing chunk '" + file.string() +
                                                  "' failed (the chunks written before are intact; rerun "
                                                  "the same command to resume)");
      } catch (const std::exception& error) {
        throw std::runtime_error("writing chunk '" + file.string() + "' failed (" + error.what() +
                                 "); the chunks written before are intact, rerun the same command to resume");
      }
      grasps_done += n;
      ++report.chunks_written;
      report.grasps_written += n;
      run_folder::log(log_file, "chunk " + file.lexically_relative(directory).string() + ": " +
                                    std::to_string(n) + " grasps in " + std::to_string(result.seconds) +
                                    " s");
      if (progress) progress(grasps_done, grasps_owned, object.name);
    }
  }
  if (options.merge) {
    std::string missing;
    report.merged = merge_dataset(directory, &missing);
    if (report.merged)
      report.dataset = directory / "grasps.h5";
    else
      run_folder::log(log_file,
                      "build: shard " + options.shard.describe() + " done; not merged yet: " + missing);
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  return report;
}

bool merge_dataset(const fs::path& directory, std::string* missing) {
  const fs::path settings_file = directory / "run.json";
  require_input(fs::exists(settings_file),
                "'" + directory.string() + "': no run.json (not a dataset build folder)");
  nlohmann::json settings;
  std::ifstream(settings_file) >> settings;
  BuildOptions options;
  options.grasps_per_object = settings.at("grasps_per_object").get<int>();
  options.chunk_size = settings.at("chunk_size").get<int>();
  const int chunks_per_object = num_chunks(options);
  const fs::path log_file = directory / "log.txt";

  Table merged;
  std::vector<std::string> names, sources, status;
  std::vector<std::uint64_t> hashes;
  std::vector<double> volumes, masses;
  std::vector<std::int32_t> counts;
  int o = 0;
  for (const auto& object : settings.at("objects")) {
    const std::string name = object.at("name"), source = object.at("source");
    names.push_back(name);
    sources.push_back(source);
    const fs::path marker = failed_marker(directory, o, name);
    if (fs::exists(marker)) {
      std::ifstream in(marker);
      std::string reason;
      std::getline(in, reason);
      status.push_back("failed: " + reason);
      hashes.push_back(0);
      volumes.push_back(NAN);
      masses.push_back(NAN);
      counts.push_back(0);
      ++o;
      continue;
    }
    int count = 0;
    for (int c = 0; c < chunks_per_object; ++c) {
      const fs::path file = chunk_path(directory, o, name, c);
      if (!fs::exists(file)) {
        if (missing)
          *missing = "chunk '" + file.lexically_relative(directory).string() + "' (and maybe others)";
        return false;
      }
      Table chunk = read_table(file);
      if (c == 0) {
        hashes.push_back(std::stoull(chunk.attribute("object_content_hash", file.string())));
        const double volume = chunk.number_attributes.at("object_volume");
        volumes.push_back(volume);
        masses.push_back(volume * kReferenceDensity);
      }
      count += static_cast<int>(chunk.at("q").rows);
      if (merged.arrays.empty()) {
        merged.arrays = std::move(chunk.arrays);
        for (const char* key : {"joint_names", "term_names", "hand"})
          if (chunk.string_attributes.count(key))
            merged.string_attributes[key] = chunk.string_attributes[key];
      } else {
        for (auto& [key, array] : chunk.arrays) {
          const auto found = merged.arrays.find(key);
          require_input(found != merged.arrays.end(),
                        "chunk '" + file.string() + "' has dataset '" + key + "' that the first chunk lacks");
          found->second.append(array, key);
        }
      }
    }
    status.push_back("ok");
    counts.push_back(count);
    ++o;
  }
  merged.arrays["objects/name"] = Array::from(names);
  merged.arrays["objects/source"] = Array::from(sources);
  merged.arrays["objects/content_hash"] = Array::from(hashes);
  merged.arrays["objects/scale"] = Array::from(std::vector<double>(names.size(), 1.0));
  merged.arrays["objects/volume"] = Array::from(volumes);
  merged.arrays["objects/volume"].attributes["units"] = "m^3";
  merged.arrays["objects/mass"] = Array::from(masses);
  merged.arrays["objects/mass"].attributes["units"] = "kg, at density 500 kg/m^3 (the paper protocol's)";
  merged.arrays["objects/num_grasps"] = Array::from(counts);
  merged.arrays["objects/status"] = Array::from(status);
  merged.set_attribute("format", "dexsynth-dataset 1");
  merged.set_attribute("hand_urdf", settings.at("hand_urdf").get<std::string>());
  merged.set_attribute("hand_content_hash", settings.at("hand_content_hash").get<std::string>());
  merged.set_attribute("options", settings.dump());
  merged.set_attribute("dexsynth_version", DEXSYNTH_VERSION);
  if (!merged.arrays.count("q")) {
    if (missing) *missing = "every object failed to load: nothing to merge (see log.txt)";
    return false;
  }
  write_table(directory / "grasps.h5", merged);
  run_folder::log(log_file, "merged " + std::to_string(merged.arrays.at("q").rows) + " grasps of " +
                                std::to_string(names.size()) + " objects into grasps.h5");
  return true;
}

}  // namespace dexsynth
