#include "dexsynth/sim/results_file.h"

#include "dexsynth/core/error.h"

namespace dexsynth {

Table validation_table(const std::vector<GraspResult>& results, const HandModel& hand,
                       const Protocol& protocol, const std::string& prefix) {
  const int n = static_cast<int>(results.size()), F = hand.num_full(), K = hand.num_independent();
  const int D = static_cast<int>(protocol.directions.size());
  std::vector<std::uint8_t> success(n), filter(n), flagged(n), diverged(n);
  std::vector<std::string> failure(n), warnings(n);
  std::vector<double> final_distance(n), grasp_penetration(n), initial_penetration(n), grasp_self(n),
      initial_self(n), closing_displacement(n), closing_rotation(n);
  std::vector<std::int32_t> contacts(n), links(n);
  Eigen::MatrixXd displacement(n, D), rotation(n, D), q_final(n, F), q_outer(n, F), q_inner(n, F);
  Eigen::MatrixXi closing(n, K);
  for (int i = 0; i < n; ++i) {
    const GraspResult& r = results[i];
    success[i] = r.success;
    filter[i] = r.filter_success;
    flagged[i] = r.penetration_flagged;
    diverged[i] = r.diverged;
    failure[i] = r.failure;
    for (size_t w = 0; w < r.warnings.size(); ++w) warnings[i] += (w ? "; " : "") + r.warnings[w];
    final_distance[i] = r.final_distance;
    grasp_penetration[i] = r.grasp_penetration;
    initial_penetration[i] = r.initial_penetration;
    grasp_self[i] = r.grasp_self_penetration;
    initial_self[i] = r.initial_self_penetration;
    closing_displacement[i] = r.closing_displacement;
    closing_rotation[i] = r.closing_rotation;
    contacts[i] = r.contacts_after_closing;
    links[i] = r.links_in_contact;
    for (int k = 0; k < D; ++k) {
      displacement(i, k) = r.displacement[k];
      rotation(i, k) = r.rotation[k];
    }
    q_final.row(i) = r.q_final.transpose();
    q_outer.row(i) = r.q_outer.transpose();
    q_inner.row(i) = r.q_inner.transpose();
    if (r.closing.size() == K)
      closing.row(i) = r.closing.transpose();
    else
      closing.row(i).setZero();
  }
  Table table;
  auto& a = table.arrays;
  a[prefix + "success"] = Array::bools(success);
  a[prefix + "filter_success"] = Array::bools(filter);
  a[prefix + "failure"] = Array::from(failure);
  a[prefix + "displacement"] = Array::from(displacement);
  a[prefix + "rotation"] = Array::from(rotation);
  a[prefix + "final_distance"] = Array::from(final_distance);
  a[prefix + "grasp_penetration"] = Array::from(grasp_penetration);
  a[prefix + "initial_penetration"] = Array::from(initial_penetration);
  a[prefix + "grasp_self_penetration"] = Array::from(grasp_self);
  a[prefix + "initial_self_penetration"] = Array::from(initial_self);
  a[prefix + "closing_displacement"] = Array::from(closing_displacement);
  a[prefix + "closing_rotation"] = Array::from(closing_rotation);
  a[prefix + "penetration_flagged"] = Array::bools(flagged);
  a[prefix + "contacts_after_closing"] = Array::from(contacts);
  a[prefix + "links_in_contact"] = Array::from(links);
  a[prefix + "diverged"] = Array::bools(diverged);
  a[prefix + "warnings"] = Array::from(warnings);
  a[prefix + "q_final"] = Array::from(q_final);
  a[prefix + "q_outer"] = Array::from(q_outer);
  a[prefix + "q_inner"] = Array::from(q_inner);
  a[prefix + "closing_direction"] = Array::from(closing);
  a[prefix + "displacement"].attributes["units"] = "m";
  a[prefix + "rotation"].attributes["units"] = "rad";
  a[prefix + "closing_displacement"].attributes["units"] = "m";
  a[prefix + "closing_rotation"].attributes["units"] = "rad";
  a[prefix + "q_final"].attributes["frame"] = "base pose in the object's final frame";
  a[prefix + "closing_direction"].attributes["columns"] =
      "independent coordinates (mimic followers left out)";
  return table;
}

void write_validation_results(const std::filesystem::path& path, const GraspSet& grasps,
                              const std::vector<GraspResult>& results, const SimScene& scene,
                              const std::string& version) {
  require_input(static_cast<Eigen::Index>(results.size()) == grasps.q.rows(),
                "results: " + std::to_string(results.size()) + " results for " +
                    std::to_string(grasps.q.rows()) + " grasps");
  const HandModel& hand = scene.hand();
  const Protocol& protocol = scene.protocol();
  Table table = validation_table(results, hand, protocol);
  table.arrays["q"] = Array::from(grasps.q);
  table.string_attributes["joint_names"] = {hand.full_joint_names(), false};
  table.string_attributes["independent_joint_names"] = {hand.independent_joint_names(), false};
  table.set_attribute("hand", hand.name());
  table.set_attribute("object", scene.object_name());
  table.set_attribute("protocol", protocol.to_json());
  table.set_attribute("protocol_name", protocol.name);
  table.number_attributes["object_mass"] = scene.object_mass().mass;
  table.number_attributes["object_volume"] = scene.object_mass().volume;
  table.set_attribute("simulator", "MuJoCo 2.2.2");
  table.set_attribute("dexsynth_version", version);
  write_table(path, table);
}

}  // namespace dexsynth
