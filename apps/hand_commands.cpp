// `dexsynth hand info` and `dexsynth hand fk`.

#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_parsing.h"
#include "commands.h"
#include "dexsynth/core/error.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dexsynth/kinematics/hand_model.h"

namespace dexsynth::cli {
namespace {

nlohmann::json finite_or_null(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

nlohmann::json hand_info_json(const HandModel& model) {
  nlohmann::json info;
  info["name"] = model.name();
  info["urdf"] = model.source_path().string();
  info["num_links"] = model.num_links();
  info["num_full"] = model.num_full();
  info["num_independent"] = model.num_independent();
  info["num_virtual"] = HandModel::kNumVirtual;
  info["num_mimic"] = model.num_full() - model.num_independent();
  info["base_link"] = model.link(model.base_link()).name;
  info["joints"] = nlohmann::json::array();
  for (int i = 0; i < model.num_full(); ++i) {
    const Link& link = model.link(model.full_joint_link(i));
    const Joint& joint = link.joint;
    nlohmann::json entry = {{"name", joint.name},
                            {"type", to_string(joint.type)},
                            {"full_index", joint.full_index},
                            {"independent_index", joint.is_mimic() ? -1 : joint.independent_index},
                            {"parent_link", link.parent >= 0 ? model.link(link.parent).name : "world"},
                            {"child_link", link.name},
                            {"axis", {joint.axis_J.x(), joint.axis_J.y(), joint.axis_J.z()}},
                            {"lower", finite_or_null(joint.lower)},
                            {"upper", finite_or_null(joint.upper)},
                            {"virtual", joint.is_virtual}};
    if (joint.is_mimic())
      entry["mimic"] = {
          {"joint", joint.mimic_of}, {"multiplier", joint.mimic_multiplier}, {"offset", joint.mimic_offset}};
    info["joints"].push_back(entry);
  }
  std::map<int, int> points_per_link;
  for (int link : model.point_cloud().link) ++points_per_link[link];
  info["links"] = nlohmann::json::array();
  for (int i = 0; i < model.num_links(); ++i) {
    const Link& link = model.link(i);
    info["links"].push_back({{"name", link.name},
                             {"parent", link.parent >= 0 ? model.link(link.parent).name : "world"},
                             {"joint", link.joint.name},
                             {"visuals", link.visuals.size()},
                             {"collisions", link.collisions.size()},
                             {"point_cloud_points", points_per_link[i]},
                             {"virtual", link.is_virtual}});
  }
  info["tip_links"] = nlohmann::json::array();
  for (const FingerTip& tip : model.finger_tips())
    info["tip_links"].push_back({{"name", model.link(tip.tip_link).name},
                                 {"finger_link", model.link(tip.finger_link).name},
                                 {"p_LT", {tip.p_LT.x(), tip.p_LT.y(), tip.p_LT.z()}}});
  info["point_cloud_size"] = model.point_cloud().size();
  info["warnings"] = model.warnings();
  return info;
}

void print_hand_info(const HandModel& model) {
  const nlohmann::json info = hand_info_json(model);
  std::cout << "hand " << model.name() << " (" << model.source_path().string() << ")\n"
            << "  q values: " << model.num_full() << " full (" << HandModel::kNumVirtual << " virtual + "
            << model.num_full() - HandModel::kNumVirtual << " URDF), " << model.num_independent()
            << " independent, " << info["num_mimic"] << " mimic\n"
            << "  links: " << model.num_links() << ", base link " << info["base_link"].get<std::string>()
            << "\n"
            << "joints (full order):\n";
  for (const auto& joint : info["joints"]) {
    std::cout << "  " << std::setw(3) << joint["full_index"].get<int>() << "  " << std::left << std::setw(28)
              << joint["name"].get<std::string>() << std::setw(11) << joint["type"].get<std::string>()
              << std::right;
    auto limit = [](const nlohmann::json& value) {
      std::ostringstream out;
      if (value.is_null())
        out << "inf";
      else
        out << std::fixed << std::setprecision(4) << value.get<double>();
      return out.str();
    };
    std::cout << " [" << limit(joint["lower"]) << ", " << limit(joint["upper"]) << "]";
    if (joint.contains("mimic"))
      std::cout << "  mimic " << joint["mimic"]["joint"].get<std::string>() << " x"
                << joint["mimic"]["multiplier"].get<double>() << " + "
                << joint["mimic"]["offset"].get<double>();
    if (joint["virtual"].get<bool>()) std::cout << "  (virtual)";
    std::cout << "\n";
  }
  std::cout << "tip links:\n";
  for (const auto& tip : info["tip_links"])
    std::cout << "  " << tip["name"].get<std::string>() << " on " << tip["finger_link"].get<std::string>()
              << " at (" << tip["p_LT"][0] << ", " << tip["p_LT"][1] << ", " << tip["p_LT"][2] << ")\n";
  std::cout << "point cloud: " << model.point_cloud().size() << " points over links:";
  for (const auto& link : info["links"])
    if (link["point_cloud_points"].get<int>() > 0)
      std::cout << " " << link["name"].get<std::string>() << "=" << link["point_cloud_points"];
  std::cout << "\n";
  for (const std::string& warning : model.warnings()) std::cout << "warning: " << warning << "\n";
}

}  // namespace

void add_hand_commands(CLI::App& app) {
  CLI::App* hand = app.add_subcommand("hand", "Inspect a hand URDF: joints, links, tips, forward kinematics");
  hand->require_subcommand(1);

  struct InfoArgs {
    std::string urdf;
    bool json = false;
  };
  auto info_args = std::make_shared<InfoArgs>();
  CLI::App* info =
      hand->add_subcommand("info", "Joints (names, limits, mimic), links, tip links and DOF counts");
  info->add_option("urdf", info_args->urdf, "Hand URDF file")->required()->check(existing_file());
  info->add_flag("--json", info_args->json, "Print one JSON object instead of text");
  info->callback([info_args] {
    const HandModel model = HandModel::from_urdf(info_args->urdf);
    if (info_args->json)
      std::cout << hand_info_json(model).dump(2) << "\n";
    else
      print_hand_info(model);
  });

  struct FkArgs {
    std::string urdf, q;
    bool independent = false, canonical = false, json = false;
  };
  auto fk_args = std::make_shared<FkArgs>();
  CLI::App* fk = hand->add_subcommand(
      "fk", "World pose (position, quaternion w,x,y,z) of every link for a configuration");
  fk->add_option("urdf", fk_args->urdf, "Hand URDF file")->required()->check(existing_file());
  auto* q_option = fk->add_option("--q", fk_args->q,
                                  "Comma-separated full q: x,y,z,roll,pitch,yaw, then the URDF joints in the "
                                  "order of `hand info` (metres, radians)");
  auto* canonical_option = fk->add_flag("--canonical", fk_args->canonical,
                                        "Use the canonical configuration (virtual 0, joints at 0.75 lower + "
                                        "0.25 upper) instead of --q");
  q_option->excludes(canonical_option);
  fk->add_flag("--independent", fk_args->independent,
               "--q holds the independent coordinates (mimic followers left out) instead of the full vector");
  fk->add_flag("--json", fk_args->json, "Print one JSON object instead of text");
  fk->callback([fk_args] {
    require_usage(fk_args->canonical || !fk_args->q.empty(), "hand fk: give --q or --canonical");
    const HandModel model = HandModel::from_urdf(fk_args->urdf);
    Eigen::VectorXd q_full;
    if (fk_args->canonical) {
      q_full = model.canonical_full_configuration();
    } else {
      const std::vector<double> values = parse_numbers(fk_args->q, "--q");
      const Eigen::VectorXd given = Eigen::Map<const Eigen::VectorXd>(values.data(), values.size());
      const int expected = fk_args->independent ? model.num_independent() : model.num_full();
      require_usage(given.size() == expected, "--q: hand '" + model.name() + "' needs " +
                                                  std::to_string(expected) +
                                                  (fk_args->independent ? " independent" : " full") +
                                                  " values, got " + std::to_string(given.size()));
      q_full = fk_args->independent ? model.full_from_independent(given) : given;
    }
    HandData data(model);
    forward_kinematics(model, data, q_full);
    nlohmann::json out;
    out["hand"] = model.name();
    out["q_full"] = std::vector<double>(q_full.data(), q_full.data() + q_full.size());
    out["links"] = nlohmann::json::array();
    for (int i = 0; i < model.num_links(); ++i) {
      const Eigen::Quaterniond quaternion(data.X_WL[i].linear());
      const Eigen::Vector3d p = data.X_WL[i].translation();
      out["links"].push_back(
          {{"name", model.link(i).name},
           {"position", {p.x(), p.y(), p.z()}},
           {"quaternion_wxyz", {quaternion.w(), quaternion.x(), quaternion.y(), quaternion.z()}}});
    }
    if (fk_args->json) {
      std::cout << out.dump(2) << "\n";
      return;
    }
    std::cout << "forward kinematics of " << model.name() << " (positions in m, quaternions w x y z)\n";
    std::cout << std::fixed << std::setprecision(6);
    for (const auto& link : out["links"]) {
      std::cout << "  " << std::left << std::setw(30) << link["name"].get<std::string>() << std::right;
      for (double v : link["position"]) std::cout << std::setw(11) << v;
      std::cout << "   ";
      for (double v : link["quaternion_wxyz"]) std::cout << std::setw(10) << v;
      std::cout << "\n";
    }
  });
}

}  // namespace dexsynth::cli
