#include "dexsynth/dataset/filter.h"

#include <chrono>
#include <fstream>
#include <iomanip>
#include <numeric>
#include <sstream>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "dexsynth/core/error.h"
#include "dexsynth/core/hash.h"
#include "dexsynth/io/hdf5_table.h"
#include "dexsynth/kinematics/hand_model.h"
#include "dexsynth/sim/results_file.h"
#include "dexsynth/sim/sim_object.h"
#include "run_folder.h"

namespace dexsynth {
namespace {

namespace fs = std::filesystem;

/// The input as the filter reads it: rows grouped by object, in input order within each object.
struct FilterInput {
  Table table;
  long rows = 0;
  std::vector<std::string> object_names, object_sources;
  std::vector<std::vector<Eigen::Index>> rows_of_object;
  std::string hand_urdf;
};

FilterInput read_input(const fs::path& input, const FilterOptions& options) {
  FilterInput in;
  in.table = read_table(input);
  const std::string where = "--in '" + input.string() + "'";
  in.rows = static_cast<long>(in.table.at("q", where).rows);
  const Array& object_index =
      in.table.at("object_index", where + " (not a dataset file: made by dataset build?)");
  in.object_names = in.table.at("objects/name", where).text();
  in.object_sources = in.table.at("objects/source", where).text();
  in.rows_of_object.resize(in.object_names.size());
  for (long r = 0; r < in.rows; ++r) {
    const int o = object_index.i32()[r];
    require_input(o >= 0 && o < static_cast<int>(in.object_names.size()),
                  where + ": row " + std::to_string(r) + " has object_index " + std::to_string(o) +
                      ", the table has " + std::to_string(in.object_names.size()) + " objects");
    // Beyond max_per_object an object's rows are not tested (a sample: grasp order carries no bias).
    if (options.max_per_object <= 0 ||
        static_cast<long>(in.rows_of_object[o].size()) < options.max_per_object)
      in.rows_of_object[o].push_back(r);
  }
  in.hand_urdf =
      !options.hand_urdf.empty() ? options.hand_urdf.string() : in.table.attribute("hand_urdf", where);
  require_input(fs::exists(in.hand_urdf), where + ": hand URDF '" + in.hand_urdf +
                                              "' not found (give --hand where the dataset was moved)");
  return in;
}

fs::path parts_folder(const fs::path& output) {
  fs::path folder = output;
  folder += ".parts";
  return folder;
}

fs::path part_path(const fs::path& output, int object_index, int part) {
  std::ostringstream name;
  name << std::setw(4) << std::setfill('0') << object_index << "-" << std::setw(4) << part << ".h5";
  return parts_folder(output) / name.str();
}

int num_parts(const FilterInput& in, int object, int part_size) {
  return static_cast<int>((in.rows_of_object[object].size() + part_size - 1) / part_size);
}

// Every field that decides the kept rows' bytes: bound by structured bindings, so a field added to
// FilterOptions, ValidateOptions or ControllerOptions stops this from compiling until it is written here.
nlohmann::json settings_json(const fs::path& input, const FilterInput& in, const FilterOptions& options) {
  const auto& [protocol, validate, keep, part_size, max_per_object, hand_urdf, shard, threads, merge] =
      options;
  // The input's hand below; per process; keep is applied when the parts are merged, not in them.
  (void)hand_urdf, (void)shard, (void)threads, (void)merge, (void)keep;
  const auto& [controller, run_all_directions, reuse_closing, closing_only] = validate;
  (void)reuse_closing;  // the same results either way (tested)
  (void)closing_only;   // synthesis's retries only; a filter always runs the whole test
  const auto& [min_score, max_tips_moved, overrides] = controller;
  const std::vector<double>& q = in.table.at("q").f64();
  return {{"format", "dexsynth-filter-run 2"},
          {"input", fs::absolute(input).lexically_normal().string()},
          {"input_rows", in.rows},
          {"input_q_hash", std::to_string(fnv1a(q.data(), q.size() * sizeof(double)))},
          {"hand_urdf", in.hand_urdf},
          {"protocol", nlohmann::json::parse(protocol.to_json())},
          {"run_all_directions", run_all_directions},
          {"controller",
           {{"min_score", min_score}, {"max_tips_moved", max_tips_moved}, {"overrides", overrides}}},
          {"part_size", part_size},
          {"max_per_object", max_per_object},
          {"version", DEXSYNTH_VERSION}};
}

// A failed result of the right sizes, for rows whose object the simulator cannot load.
GraspResult unloadable(const HandModel& hand, const Protocol& protocol, const Eigen::VectorXd& q,
                       const std::string& reason) {
  GraspResult result;
  result.failure = "object_load";
  result.warnings = {reason};
  const size_t D = protocol.directions.size();
  result.displacement.assign(D, NAN);
  result.rotation.assign(D, NAN);
  result.q_final = result.q_outer = result.q_inner = q;
  result.closing = ClosingDirections::Zero(hand.num_independent());
  return result;
}

}  // namespace

KeepRows parse_keep_rows(const std::string& text) {
  if (text == "filter") return KeepRows::kFilter;
  if (text == "success") return KeepRows::kSuccess;
  if (text == "all") return KeepRows::kAll;
  throw InputError("--keep '" + text + "': expected filter, success or all");
}

const char* to_string(KeepRows keep) {
  return keep == KeepRows::kFilter ? "filter" : keep == KeepRows::kSuccess ? "success" : "all";
}

Eigen::Matrix<double, 7, 1> object_pose_in_base(const Eigen::VectorXd& q_full) {
  Eigen::Isometry3d X_OB = Eigen::Isometry3d::Identity();
  X_OB.translation() = q_full.head<3>();
  X_OB.linear() = rotation_xyz(q_full.segment<3>(3));
  const Eigen::Isometry3d X_BO = X_OB.inverse();
  Eigen::Quaterniond quat_BO(X_BO.linear());
  quat_BO.normalize();
  if (quat_BO.w() < 0) quat_BO.coeffs() *= -1.0;  // one of the two signs, always the same
  Eigen::Matrix<double, 7, 1> pose;
  pose << X_BO.translation(), quat_BO.w(), quat_BO.x(), quat_BO.y(), quat_BO.z();
  return pose;
}

FilterReport filter_dataset(const fs::path& input, const fs::path& output, const FilterOptions& options,
                            const FilterProgress& progress) {
  const auto begin = std::chrono::steady_clock::now();
  require_input(options.part_size >= 1, "--part-size: must be at least 1");
  options.protocol.validate();
  const FilterInput in = read_input(input, options);
  const fs::path folder = parts_folder(output);
  run_folder::prepare(folder);
  const fs::path log_file = folder / "log.txt";
  run_folder::check_or_write_settings(folder / "filter.json", settings_json(input, in, options),
                                      "dataset filter");
  run_folder::remove_stale_temporaries(folder, log_file);
  run_folder::remove_stale_temporaries(output.has_parent_path() ? output.parent_path() : fs::path("."),
                                       log_file, output.filename().string());
  const HandModel hand = HandModel::from_urdf(in.hand_urdf);
  const Eigen::MatrixXd Q = in.table.at("q").matrix();
  require_input(Q.cols() == hand.num_full(), "--in '" + input.string() + "': q has " +
                                                 std::to_string(Q.cols()) + " columns, hand '" + hand.name() +
                                                 "' has " + std::to_string(hand.num_full()) + " joints");
  // Each grasp's own pre-grasp and squeeze, where synthesis stored them (the strict test closes along them).
  Eigen::MatrixXd Q_pregrasp, Q_squeeze;
  if (in.table.arrays.count("q_pregrasp") && in.table.arrays.count("q_squeeze")) {
    Q_pregrasp = in.table.at("q_pregrasp").matrix();
    Q_squeeze = in.table.at("q_squeeze").matrix();
  }

  FilterReport report;
  long owned = 0, done = 0, global = 0;
  const int num_objects = static_cast<int>(in.object_names.size());
  std::vector<std::vector<int>> todo(num_objects);
  for (int o = 0; o < num_objects; ++o)
    for (int p = 0; p < num_parts(in, o, options.part_size); ++p, ++global) {
      ++report.parts_total;
      if (!options.shard.owns(global)) continue;
      const long size =
          std::min<long>(options.part_size, in.rows_of_object[o].size() - p * options.part_size);
      ++report.parts_owned;
      owned += size;
      if (run_folder::chunk_present(part_path(output, o, p), log_file)) {
        ++report.parts_present;
        done += size;
      } else {
        todo[o].push_back(p);
      }
    }
  if (progress) progress(done, owned, "");
  run_folder::log(log_file, "filter (" + options.protocol.name + "): shard " + options.shard.describe() +
                                ", " + std::to_string(report.parts_owned - report.parts_present) +
                                " of its " + std::to_string(report.parts_owned) + " parts to test");

  for (int o = 0; o < num_objects; ++o) {
    if (todo[o].empty()) continue;
    std::unique_ptr<SimScene> scene;
    std::string load_error;
    try {
      scene = std::make_unique<SimScene>(
          SimScene::build(hand, load_sim_object(in.object_sources[o]), options.protocol));
    } catch (const std::exception& error) {
      load_error = error.what();
      run_folder::log(log_file, "object " + in.object_names[o] +
                                    ": the simulator cannot load it, its grasps fail: " + load_error);
    }
    for (int p : todo[o]) {
      const auto first = in.rows_of_object[o].begin() + static_cast<long>(p) * options.part_size;
      const std::vector<Eigen::Index> rows(
          first, first + std::min<long>(options.part_size, in.rows_of_object[o].end() - first));
      Eigen::MatrixXd Q_part(static_cast<Eigen::Index>(rows.size()), Q.cols());
      Eigen::MatrixXd pregrasp_part(Q_pregrasp.size() ? Q_part.rows() : 0, Q.cols()),
          squeeze_part = pregrasp_part;
      for (size_t i = 0; i < rows.size(); ++i) {
        const auto row = static_cast<Eigen::Index>(i);
        Q_part.row(row) = Q.row(rows[i]);
        if (Q_pregrasp.size()) {
          pregrasp_part.row(row) = Q_pregrasp.row(rows[i]);
          squeeze_part.row(row) = Q_squeeze.row(rows[i]);
        }
      }
      std::vector<GraspResult> results;
      if (scene) {
        results =
            validate_batch(*scene, Q_part, options.validate, options.threads, pregrasp_part, squeeze_part);
      } else {
        for (Eigen::Index i = 0; i < Q_part.rows(); ++i)
          results.push_back(unloadable(hand, options.protocol, Q_part.row(i).transpose(), load_error));
      }
      Table part = validation_table(results, hand, options.protocol);
      std::vector<std::int32_t> source_row(rows.begin(), rows.end());
      part.arrays["source_row"] = Array::from(std::move(source_row));
      write_table(part_path(output, o, p), part);
      ++report.parts_written;
      done += static_cast<long>(rows.size());
      if (progress) progress(done, owned, in.object_names[o]);
    }
  }
  if (options.merge) {
    std::string missing;
    report.merged = merge_filter(input, output, options, &report, &missing);
    if (!report.merged) run_folder::log(log_file, "filter: shard done; not merged yet: " + missing);
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  return report;
}

bool merge_filter(const fs::path& input, const fs::path& output, const FilterOptions& options,
                  FilterReport* report, std::string* missing) {
  const FilterInput in = read_input(input, options);
  const int num_objects = static_cast<int>(in.object_names.size());
  Table results;
  for (int o = 0; o < num_objects; ++o)
    for (int p = 0; p < num_parts(in, o, options.part_size); ++p) {
      const fs::path file = part_path(output, o, p);
      if (!fs::exists(file)) {
        if (missing) *missing = "part '" + file.string() + "' (and maybe others)";
        return false;
      }
      Table part = read_table(file);
      if (results.arrays.empty())
        results.arrays = std::move(part.arrays);
      else
        for (auto& [name, array] : part.arrays) results.arrays.at(name).append(array, name);
    }
  // Results in input row order.
  const long n = in.rows;
  std::vector<Eigen::Index> position(n, -1);
  if (!results.arrays.empty()) {
    const std::vector<std::int32_t>& source_row = results.arrays.at("source_row").i32();
    for (size_t i = 0; i < source_row.size(); ++i) position[source_row[i]] = static_cast<Eigen::Index>(i);
  }
  std::vector<Eigen::Index> kept_rows, kept_results;
  std::vector<std::int32_t> tested(num_objects, 0), kept(num_objects, 0);
  const std::vector<std::int32_t>& object_index = in.table.at("object_index").i32();
  long num_tested = 0;
  for (const auto& rows : in.rows_of_object) num_tested += static_cast<long>(rows.size());
  require_input(!results.arrays.empty() || num_tested == 0,
                "filter parts of '" + output.string() + "' are empty");
  const long found = results.arrays.empty() ? 0 : results.arrays.at("source_row").rows;
  require_input(found == num_tested, "filter parts of '" + output.string() + "' hold " +
                                         std::to_string(found) + " results for " +
                                         std::to_string(num_tested) + " tested rows");
  for (long r = 0; r < n; ++r) {
    const Eigen::Index i = position[r];
    if (i < 0) continue;  // not tested (max_per_object)
    ++tested[object_index[r]];
    const bool keep = options.keep == KeepRows::kAll ||
                      (options.keep == KeepRows::kSuccess ? results.arrays.at("success").u8()[i] != 0
                                                          : results.arrays.at("filter_success").u8()[i] != 0);
    if (!keep) continue;
    kept_rows.push_back(r);
    kept_results.push_back(i);
    ++kept[object_index[r]];
  }

  const std::string group = options.protocol.name + "/";
  Table out;
  out.string_attributes = in.table.string_attributes;
  out.number_attributes = in.table.number_attributes;
  for (const auto& [name, array] : in.table.arrays) {
    if (name.rfind("objects/", 0) == 0)
      out.arrays[name] = array;
    else if (name.rfind(group, 0) != 0)
      out.arrays[name] = array.rows_at(kept_rows);  // a retest replaces its group
  }
  for (const auto& [name, array] : results.arrays)
    if (name != "source_row") out.arrays[group + name] = array.rows_at(kept_results);
  const Array q_final = results.arrays.empty() ? Array::from(Eigen::MatrixXd(0, in.table.at("q").cols))
                                               : results.arrays.at("q_final").rows_at(kept_results);
  out.arrays["q_final"] = q_final;
  out.arrays["q_final"].attributes["frame"] =
      "base pose in the object's final frame (" + options.protocol.name + ")";
  Eigen::MatrixXd pose(static_cast<Eigen::Index>(kept_rows.size()), 7);
  const Eigen::MatrixXd Q_final = q_final.matrix();
  for (Eigen::Index i = 0; i < pose.rows(); ++i)
    pose.row(i) = object_pose_in_base(Q_final.row(i).transpose()).transpose();
  out.arrays["object_pose_in_base"] = Array::from(pose);
  out.arrays["object_pose_in_base"].attributes["columns"] =
      "x y z qw qx qy qz: X_BO, the object in the hand base frame";
  out.arrays["source_row"] = Array::from(std::vector<std::int32_t>(kept_rows.begin(), kept_rows.end()));
  out.arrays["objects/" + options.protocol.name + "_tested"] = Array::from(tested);
  out.arrays["objects/" + options.protocol.name + "_kept"] = Array::from(kept);
  out.set_attribute(options.protocol.name + "_protocol", options.protocol.to_json());
  const nlohmann::json summary = {{"input", fs::absolute(input).lexically_normal().string()},
                                  {"keep", to_string(options.keep)},
                                  {"tested", num_tested},
                                  {"max_per_object", options.max_per_object},
                                  {"kept", static_cast<long>(kept_rows.size())}};
  out.set_attribute("filter_" + options.protocol.name, summary.dump());
  write_table(output, out);
  run_folder::log(parts_folder(output) / "log.txt", "merged: kept " + std::to_string(kept_rows.size()) +
                                                        " of " + std::to_string(num_tested) +
                                                        " grasps into '" + output.string() + "'");
  if (report) {
    report->tested = num_tested;
    report->kept = static_cast<long>(kept_rows.size());
  }
  return true;
}

}  // namespace dexsynth
