// `dexsynth dataset build|merge|filter|stats|export`: the dataset pipeline (docs/DATASET.md,
// docs/FORMAT.md).

#include <cstdlib>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>

#include <sys/wait.h>
#include <unistd.h>

#include "cli_parsing.h"
#include "commands.h"
#include "dexsynth/core/error.h"
#include "dexsynth/dataset/build.h"
#include "dexsynth/dataset/dro_export.h"
#include "dexsynth/dataset/filter.h"
#include "dexsynth/dataset/stats.h"
#include "network_init.h"
#include "sim_cli.h"
#include "synthesis_cli.h"

namespace dexsynth::cli {
namespace {

namespace fs = std::filesystem;

/// Under mpirun: this rank's shard (refusing --shard as well); else the --shard given.
Shard resolve_shard(const std::string& shard_text, bool& under_mpi) {
  under_mpi = ProcessGroup::launched_by_mpi();
  if (!under_mpi) return shard_text.empty() ? Shard{} : as_usage([&] { return Shard::parse(shard_text); });
  require_usage(shard_text.empty(), "--shard: not with mpirun, where each rank is a shard already");
  ProcessGroup& world = ProcessGroup::world();
  return Shard{world.rank(), world.size()};
}

/// Under mpirun: waits for every rank, then rank 0 runs `merge` (which reports what is missing) and
/// refuses a failed one; true where this process merged. Without MPI each process merges itself.
bool merge_on_rank_zero(bool under_mpi, const Shard& shard, const std::function<bool(std::string*)>& merge) {
  if (!under_mpi) return false;
  ProcessGroup::world().barrier();
  if (shard.index != 0) return false;
  std::string missing;
  require_input(merge(&missing), "mpirun: every rank finished but the merge found missing " + missing);
  return true;
}

/// The export script: installed beside the program (share/dexsynth/scripts), else in the source tree.
fs::path find_script(const std::string& name) {
  std::error_code error;
  const fs::path program = fs::read_symlink("/proc/self/exe", error);
  for (const fs::path& candidate :
       {program.parent_path() / "../share/dexsynth/scripts" / name, fs::path(DEXSYNTH_SOURCE_SCRIPTS) / name})
    if (fs::exists(candidate)) return candidate.lexically_normal();
  throw InputError("cannot find the helper script '" + name + "' (looked in share/dexsynth/scripts and " +
                   DEXSYNTH_SOURCE_SCRIPTS + ")");
}

/// `dataset build`: chunked, resumable, sharded synthesis into OUT/grasps.h5.
void add_build_command(CLI::App* dataset) {
  struct BuildArgs {
    std::string hand, out, shard, init = "random";
    std::vector<std::string> objects;
    int grasps_per_object = 1000, chunk_size = 100;
    std::uint64_t seed = 0;
    bool quiet = false, progress = false;
    SynthesisArgs synthesis;
  };
  auto b = std::make_shared<BuildArgs>();
  CLI::App* build = dataset->add_subcommand(
      "build",
      "Generate --grasps-per-object grasps for every object into OUT/grasps.h5. Chunks are written as they "
      "finish: after a crash or kill, the same command resumes where it stopped. Same seed, same bytes, on "
      "any number of threads, shards (--shard i/N, e.g. a Slurm job array) or MPI ranks (mpirun -np K)");
  build->add_option("--hand", b->hand, "Hand URDF")->required()->check(existing_file());
  build
      ->add_option(
          "--objects", b->objects,
          "builtin:N (N of the 24 built-in procedural objects), a folder (every NAME/NAME.stl|obj|ply "
          "below it, e.g. ../shared/assets/objects), a list file (one entry per line), a mesh or a "
          "procedural spec; repeatable")
      ->required();
  build->add_option("--grasps-per-object", b->grasps_per_object, "Grasps per object")->capture_default_str();
  build->add_option("--out", b->out, "Output folder (run.json, log.txt, chunks/, grasps.h5)")->required();
  build->add_option("--seed", b->seed, "Seed of every random choice")->capture_default_str();
  build
      ->add_option("--chunk-size", b->chunk_size,
                   "Grasps per chunk file (the unit of resumption and sharding)")
      ->capture_default_str();
  build->add_option("--shard", b->shard,
                    "Do only shard i of N (i/N, 0-based) of the chunks; the last shard to finish merges");
  add_init_option(build, b->init);
  add_synthesis_options(build, b->synthesis);
  build->add_flag("--quiet", b->quiet, "No progress line (shown on a terminal only, anyway)");
  build->add_flag("--progress", b->progress, "Progress line even when stderr is not a terminal");
  build->callback([b] {
    require_usage(b->grasps_per_object >= 1,
                  "--grasps-per-object: " + std::to_string(b->grasps_per_object) + " must be >= 1");
    require_usage(b->chunk_size >= 1, "--chunk-size: " + std::to_string(b->chunk_size) + " must be >= 1");
    require_usage(!fs::exists(b->out) || fs::is_directory(b->out),
                  "--out '" + b->out + "': exists and is not a folder");
    BuildOptions options;
    options.init_file = init_model_file(b->init);
    if (!options.init_file.empty()) {
      // dexsynth hands the command over to dexsynth-learn here, before MPI starts or anything is read.
      options.starts = network_starts(options.init_file, b->hand, b->synthesis.threads);
      options.init = "dro";
    }
    options.hand_urdf = b->hand;
    options.objects = resolve_objects(b->objects);
    options.grasps_per_object = b->grasps_per_object;
    options.chunk_size = b->chunk_size;
    options.seed = b->seed;
    options.distance = b->synthesis.distance;
    options.solid_with_pieces = b->synthesis.solid_with_pieces();
    options.synthesis = make_synthesis_options(b->synthesis);
    bool under_mpi = false;  // resolve_shard below: a malformed --shard is a usage error
    options.shard = resolve_shard(b->shard, under_mpi);
    options.merge = !under_mpi;
    const bool root = options.shard.index == 0 || !under_mpi;
    ProgressLine progress(
        "dataset build" + (options.shard.count > 1 ? " shard " + options.shard.describe() : ""), "grasps",
        root && show_progress(b->quiet, b->progress));
    BuildReport report = build_dataset(
        options, b->out,
        [&](long done, long total, const std::string& object) { progress.update(done, total, object); });
    progress.finish();
    if (merge_on_rank_zero(under_mpi, options.shard,
                           [&](std::string* missing) { return merge_dataset(b->out, missing); })) {
      report.merged = true;
      report.dataset = fs::path(b->out) / "grasps.h5";
    }
    std::cout << "dataset build"
              << (options.shard.count > 1 ? " (shard " + options.shard.describe() + ")" : "") << ": "
              << report.grasps_written << " grasps in " << report.chunks_written << " new chunks ("
              << report.chunks_present << " of " << report.chunks_owned << " were there already) in "
              << std::fixed << std::setprecision(1) << report.seconds << " s";
    if (report.seconds > 0 && report.grasps_written > 0)
      std::cout << " (" << report.grasps_written / report.seconds << " grasps/s)";
    for (const std::string& failed : report.failed_objects) std::cout << "\n  skipped " << failed;
    if (report.merged)
      std::cout << "\n  -> " << report.dataset.string();
    else if (root)
      std::cout << "\n  not merged yet: other shards have chunks to make (see " << b->out << "/log.txt)";
    std::cout << "\n";
  });
}

/// `dataset merge`: grasps.h5 from the chunks of a build.
void add_merge_command(CLI::App* dataset) {
  auto merge_folder = std::make_shared<std::string>();
  CLI::App* merge = dataset->add_subcommand(
      "merge", "Write OUT/grasps.h5 from the chunks of a build (done by the build itself when it can)");
  merge->add_option("folder", *merge_folder, "The build's output folder")->required();
  merge->callback([merge_folder] {
    std::string missing;
    require_input(merge_dataset(*merge_folder, &missing), "dataset merge: missing " + missing);
    std::cout << "dataset merge: -> " << (fs::path(*merge_folder) / "grasps.h5").string() << "\n";
  });
}

/// `dataset filter`: every grasp through a protocol, the kept ones written with their results.
void add_filter_command(CLI::App* dataset) {
  struct FilterArgs {
    std::string in, out, hand, shard, keep = "filter";
    int part_size = 250, threads = 0;
    long max_per_object = 0;
    bool all_directions = false, quiet = false, progress = false, no_fast_paths = false;
    ProtocolArgs protocol;
  };
  auto f = std::make_shared<FilterArgs>();
  CLI::App* filter = dataset->add_subcommand(
      "filter",
      "Test every grasp of a dataset file in simulation and write the kept ones with their results, "
      "post-simulation q and object pose; resumable and shardable like build");
  filter->add_option("--in", f->in, "Dataset file (grasps.h5 of a build, or the output of another filter)")
      ->required()
      ->check(existing_file());
  filter->add_option("--out", f->out, "Output file (parts go to OUT.parts/ until it is written)")->required();
  add_protocol_options(filter, f->protocol);
  filter->add_option("--keep", f->keep, "Rows to keep: filter (the protocol's dataset filter), success, all")
      ->check(CLI::IsMember({"filter", "success", "all"}))
      ->capture_default_str();
  filter->add_option("--hand", f->hand, "Hand URDF (default: the dataset's hand_urdf attribute)")
      ->check(existing_file());
  filter->add_option("--part-size", f->part_size, "Grasps per part file")->capture_default_str();
  filter
      ->add_option("--max-per-object", f->max_per_object,
                   "Test only the first K grasps of each object (a sample; 0: all)")
      ->capture_default_str();
  filter->add_option("--shard", f->shard, "Do only shard i of N of the parts");
  filter->add_option("--threads", f->threads, "Worker threads (0: all cores); results do not depend on it");
  filter->add_flag("--all-directions", f->all_directions,
                   "strict: test all six directions after a failure too");
  filter->add_flag("--quiet", f->quiet, "No progress line");
  filter->add_flag("--progress", f->progress, "Progress line even when stderr is not a terminal");
  add_fast_paths_flag(filter, f->no_fast_paths);
  filter->callback([f] {
    apply_fast_paths_flag(f->no_fast_paths);
    require_usage(f->part_size >= 1, "--part-size: " + std::to_string(f->part_size) + " must be >= 1");
    require_usage(f->threads >= 0,
                  "--threads: " + std::to_string(f->threads) + " must be >= 0 (0: all cores)");
    require_usage(f->max_per_object >= 0,
                  "--max-per-object: " + std::to_string(f->max_per_object) + " must be >= 0 (0: all)");
    require_writable_output(f->out, "--out");
    FilterOptions options;
    options.protocol = make_protocol(f->protocol);
    options.validate = make_validate_options(f->protocol);
    options.validate.run_all_directions = f->all_directions;
    options.keep = parse_keep_rows(f->keep);
    options.part_size = f->part_size;
    options.max_per_object = f->max_per_object;
    options.hand_urdf = f->hand;
    options.threads = f->threads;
    bool under_mpi = false;
    options.shard = resolve_shard(f->shard, under_mpi);
    options.merge = !under_mpi;
    const bool root = options.shard.index == 0 || !under_mpi;
    ProgressLine progress("dataset filter (" + options.protocol.name + ")", "grasps",
                          root && show_progress(f->quiet, f->progress));
    FilterReport report = filter_dataset(
        f->in, f->out, options,
        [&](long done, long total, const std::string& object) { progress.update(done, total, object); });
    progress.finish();
    if (merge_on_rank_zero(under_mpi, options.shard, [&](std::string* missing) {
          return merge_filter(f->in, f->out, options, &report, missing);
        }))
      report.merged = true;
    std::cout << "dataset filter (" << options.protocol.name << "): " << report.parts_written
              << " new parts (" << report.parts_present << " of " << report.parts_owned
              << " were there already) in " << std::fixed << std::setprecision(1) << report.seconds << " s";
    if (report.merged)
      std::cout << "; kept " << report.kept << " of " << report.tested << " ("
                << (report.tested ? 100.0 * report.kept / report.tested : 0.0) << " %) -> " << f->out;
    std::cout << "\n";
  });
}

/// `dataset stats`: per-object counts, diversity, energy and yield.
void add_stats_command(CLI::App* dataset) {
  struct StatsArgs {
    std::string in, csv;
  };
  auto s = std::make_shared<StatsArgs>();
  CLI::App* stats = dataset->add_subcommand(
      "stats",
      "Per object and in total: grasps, diversity (mean std of q), energy, contact gap, penetration, "
      "success and yield per protocol; a markdown table on stdout (plots: scripts/plot_dataset.py)");
  stats->add_option("file", s->in, "Dataset file")->required()->check(existing_file());
  stats->add_option("--csv", s->csv, "Also write the table as CSV here");
  stats->callback([s] {
    if (!s->csv.empty()) require_writable_output(s->csv, "--csv");
    const DatasetStats result = as_file_error(s->in, [&] { return dataset_stats(read_table(s->in)); });
    std::cout << stats_markdown(result);
    if (!s->csv.empty()) {
      std::ofstream out(s->csv);
      require_usage(out.good(), "--csv '" + s->csv + "': cannot write");
      out << stats_csv(result);
    }
  });
}

/// Runs `words` (a program and its arguments) and waits; true when it exited with status 0.
bool run_program(std::vector<std::string> words) {
  std::vector<char*> argv;
  for (std::string& word : words) argv.push_back(word.data());
  argv.push_back(nullptr);
  const pid_t child = fork();
  if (child == 0) {
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  waitpid(child, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

/// `dataset export`: the D(R,O) Grasp code's data/ folder. The object files come from here, the torch
/// files from the installed Python script; everything is written into a temporary folder renamed at the
/// end, so an export is whole or absent.
void add_export_command(CLI::App* dataset) {
  struct ExportArgs {
    std::string in, out, format = "dro", robot_name, q = "q";
    DroExportOptions options;
  };
  auto e = std::make_shared<ExportArgs>();
  CLI::App* exporter = dataset->add_subcommand(
      "export",
      "Write a dataset in another layout: dro = the D(R,O) Grasp code's data/ folder: "
      "CMapDataset_filtered/cmap_dataset.pt ({'info': ..., 'metadata': [(q, object_name, robot_name), ...]}) "
      "and split_train_validate_objects.json, data_urdf/object/C/N/N.stl, PointCloud/object/C/N.pt (512 x 6 "
      "points and normals) (needs python3-torch)");
  exporter->add_option("--in", e->in, "Dataset file")->required()->check(existing_file());
  exporter->add_option("--out", e->out, "Output folder (the D(R,O) code's data/); must not exist yet")
      ->required();
  exporter->add_option("--format", e->format, "Layout")->check(CLI::IsMember({"dro"}))->capture_default_str();
  exporter->add_option("--robot-name", e->robot_name, "robot_name in the file (default: the hand's name)");
  exporter
      ->add_option("--q", e->q, "Which joint vector: q (the optimised grasp) or q_final (after simulation)")
      ->check(CLI::IsMember({"q", "q_final"}))
      ->capture_default_str();
  exporter
      ->add_option("--validate-fraction", e->options.validate_fraction,
                   "Share of the objects held out as unseen (the split's 'validate' list)")
      ->check(CLI::Range(0.0, 0.99))
      ->capture_default_str();
  exporter->add_option("--seed", e->options.seed, "Seed of the split and of the object point clouds")
      ->capture_default_str();
  exporter->callback([e] {
    require_usage(!fs::exists(e->out),
                  "--out '" + e->out + "': exists already (the export makes a new folder)");
    require_writable_output(e->out, "--out");
    const fs::path script = find_script("export_dro.py");
    const fs::path out = fs::absolute(e->out);
    const fs::path temporary = out.string() + ".tmp-" + std::to_string(::getpid());
    try {
      const Table table = as_file_error(e->in, [&] { return read_table(e->in); });
      fs::create_directories(temporary);
      const fs::path objects_file = temporary / "objects.h5";
      const ObjectSplit split = write_dro_objects(table, e->options, temporary, objects_file);
      std::vector<std::string> words = {"/usr/bin/python3",    script.string(), e->in, temporary.string(),
                                        objects_file.string(), "--q",           e->q};
      if (!e->robot_name.empty()) words.insert(words.end(), {"--robot-name", e->robot_name});
      require_input(run_program(words),
                    "dataset export: " + script.string() + " failed (see its message above)");
      fs::remove(objects_file);
      fs::rename(temporary, out);
      std::cout << "dataset export: " << split.train.size() << " train and " << split.validate.size()
                << " validate objects -> " << out.string() << "\n";
    } catch (...) {
      std::error_code ignored;
      fs::remove_all(temporary, ignored);
      throw;
    }
  });
}

}  // namespace

void add_dataset_commands(CLI::App& app) {
  CLI::App* dataset = app.add_subcommand(
      "dataset",
      "The dataset pipeline: build N grasps per object (resumable, sharded), filter them through a "
      "physics protocol, summarise, export");
  dataset->require_subcommand(1);
  add_build_command(dataset);
  add_merge_command(dataset);
  add_filter_command(dataset);
  add_stats_command(dataset);
  add_export_command(dataset);
}

}  // namespace dexsynth::cli
