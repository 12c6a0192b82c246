#include "dexsynth/dataset/stats.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <set>
#include <sstream>

#include "dexsynth/core/error.h"

namespace dexsynth {
namespace {

double quantile(std::vector<double> values, double fraction) {
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  const size_t index = std::min(values.size() - 1, static_cast<size_t>(fraction * (values.size() - 1) + 0.5));
  return values[index];
}

double diversity(const Eigen::MatrixXd& Q) {
  if (Q.rows() < 2) return 0.0;
  const Eigen::RowVectorXd mean = Q.colwise().mean();
  const Eigen::RowVectorXd variance = (Q.rowwise() - mean).array().square().colwise().sum() / Q.rows();
  return variance.array().sqrt().mean();  // population std, as numpy's default
}

std::vector<double> column(const Table& table, const std::string& name,
                           const std::vector<Eigen::Index>& rows) {
  std::vector<double> values;
  if (!table.has(name)) return values;
  const Eigen::MatrixXd all = table.at(name).matrix();
  for (Eigen::Index r : rows) values.push_back(all(r, 0));
  return values;
}

}  // namespace

DatasetStats dataset_stats(const Table& table) {
  const Eigen::MatrixXd Q = table.at("q", "stats").matrix();
  const std::vector<std::int32_t>& object_index = table.at("object_index", "stats").i32();
  const std::vector<std::string>& names = table.at("objects/name", "stats").text();
  std::set<std::string> protocols;
  for (const auto& [name, array] : table.arrays) {
    const size_t slash = name.find('/');
    if (slash != std::string::npos && name.substr(slash + 1) == "success" && name.rfind("objects/", 0) != 0)
      protocols.insert(name.substr(0, slash));
    const std::string suffix = "_tested";
    if (name.rfind("objects/", 0) == 0 && name.size() > suffix.size() + 8 &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      protocols.insert(name.substr(8, name.size() - 8 - suffix.size()));
  }
  DatasetStats stats;
  std::vector<std::vector<Eigen::Index>> rows(names.size());
  for (size_t r = 0; r < object_index.size(); ++r)
    rows.at(object_index[r]).push_back(static_cast<Eigen::Index>(r));
  std::vector<Eigen::Index> all_rows(object_index.size());
  for (size_t r = 0; r < all_rows.size(); ++r) all_rows[r] = static_cast<Eigen::Index>(r);
  auto fill = [&](ObjectStats& s, const std::vector<Eigen::Index>& of, int object) {
    s.grasps = static_cast<long>(of.size());
    Eigen::MatrixXd Q_object(static_cast<Eigen::Index>(of.size()), Q.cols());
    for (size_t i = 0; i < of.size(); ++i) Q_object.row(static_cast<Eigen::Index>(i)) = Q.row(of[i]);
    s.diversity = diversity(Q_object);
    const std::vector<double> energy = column(table, "energy", of);
    s.energy_median = quantile(energy, 0.5);
    s.energy_p90 = quantile(energy, 0.9);
    s.contact_distance_median = quantile(column(table, "max_contact_distance", of), 0.5);
    s.penetration_median = quantile(column(table, "max_penetration", of), 0.5);
    for (const std::string& protocol : protocols) {
      ProtocolCounts& counts = s.protocols[protocol];
      if (table.has(protocol + "/success")) {
        const std::vector<std::uint8_t>& success = table.at(protocol + "/success").u8();
        counts.rows = static_cast<long>(of.size());
        for (Eigen::Index r : of) counts.success += success[r];
      }
      if (table.has("objects/" + protocol + "_tested")) {
        const std::vector<std::int32_t>& tested = table.at("objects/" + protocol + "_tested").i32();
        const std::vector<std::int32_t>& kept = table.at("objects/" + protocol + "_kept").i32();
        for (size_t o = 0; o < tested.size(); ++o)
          if (object < 0 || static_cast<int>(o) == object) {
            counts.tested += tested[o];
            counts.kept += kept[o];
          }
      }
    }
  };
  double diversity_sum = 0.0;
  int with_grasps = 0;
  for (size_t o = 0; o < names.size(); ++o) {
    ObjectStats s;
    s.name = names[o];
    fill(s, rows[o], static_cast<int>(o));
    if (s.grasps > 1) {
      diversity_sum += s.diversity;
      ++with_grasps;
    }
    stats.objects.push_back(std::move(s));
  }
  stats.total.name = "total";
  fill(stats.total, all_rows, -1);
  stats.total.diversity = with_grasps ? diversity_sum / with_grasps : 0.0;
  return stats;
}

namespace {
std::string percent(long part, long whole) {
  if (whole <= 0) return "";
  std::ostringstream out;
  out << std::fixed << std::setprecision(1) << 100.0 * part / whole << " %";
  return out.str();
}
}  // namespace

std::string stats_markdown(const DatasetStats& stats) {
  std::ostringstream out;
  out << "| object | grasps | diversity | energy median | energy p90 | contact gap median (mm) | "
         "penetration median (mm) |";
  const std::map<std::string, ProtocolCounts>& protocols = stats.total.protocols;
  for (const auto& [protocol, counts] : protocols) {
    if (counts.tested > 0) out << " " << protocol << " kept / tested |";
    if (counts.rows > 0) out << " " << protocol << " success (rows here) |";
  }
  out << "\n|---|---|---|---|---|---|---|";
  for (const auto& [protocol, counts] : protocols) {
    if (counts.tested > 0) out << "---|";
    if (counts.rows > 0) out << "---|";
  }
  out << "\n";
  auto row = [&](const ObjectStats& s) {
    out << "| " << s.name << " | " << s.grasps << " | " << std::fixed << std::setprecision(3) << s.diversity
        << " | " << std::setprecision(4) << s.energy_median << " | " << s.energy_p90 << " | "
        << std::setprecision(2) << 1000 * s.contact_distance_median << " | " << 1000 * s.penetration_median
        << " |";
    for (const auto& [protocol, total] : protocols) {
      const auto found = s.protocols.find(protocol);
      const ProtocolCounts counts = found == s.protocols.end() ? ProtocolCounts{} : found->second;
      if (total.tested > 0)
        out << " " << counts.kept << " / " << counts.tested << " (" << percent(counts.kept, counts.tested)
            << ") |";
      if (total.rows > 0) out << " " << percent(counts.success, counts.rows) << " |";
    }
    out << "\n";
  };
  for (const ObjectStats& s : stats.objects) row(s);
  row(stats.total);
  return out.str();
}

std::string stats_csv(const DatasetStats& stats) {
  std::ostringstream out;
  out << "object,grasps,diversity,energy_median,energy_p90,contact_distance_median_m,penetration_median_m";
  for (const auto& [protocol, counts] : stats.total.protocols)
    out << "," << protocol << "_tested," << protocol << "_kept," << protocol << "_rows," << protocol
        << "_success";
  out << "\n" << std::setprecision(9);
  auto row = [&](const ObjectStats& s) {
    out << s.name << "," << s.grasps << "," << s.diversity << "," << s.energy_median << "," << s.energy_p90
        << "," << s.contact_distance_median << "," << s.penetration_median;
    for (const auto& [protocol, total] : stats.total.protocols) {
      const auto found = s.protocols.find(protocol);
      const ProtocolCounts c = found == s.protocols.end() ? ProtocolCounts{} : found->second;
      out << "," << c.tested << "," << c.kept << "," << c.rows << "," << c.success;
    }
    out << "\n";
  };
  for (const ObjectStats& s : stats.objects) row(s);
  row(stats.total);
  return out.str();
}

}  // namespace dexsynth
