#include "dexsynth/sim/results_file.h"

#include "dexsynth/core/error.h"

namespace dexsynth {

void write_validation_results(const std::filesystem::path& path, const GraspSet& grasps,
                              const std::vector<GraspResult>& results, const SimScene& scene,
                              const std::string& version) {
  require_input(static_cast<Eigen::Index>(results.size()) == grasps.q.rows(),
                "results: " + std::to_string(results.size()) + " results for " +
                    std::to_string(grasps.q.rows()) + " grasps");
  const HandModel& hand = scene.hand();
  const Protocol& protocol = scene.protocol();
  const int n = static_cast<int>(results.size()), F = hand.num_full(), K = hand.num_independent();
  const int D = static_cast<int>(protocol.directions.size());
  std::vector<std::uint8_t> success(n), filter(n), flagged(n), diverged(n);
  std::vector<std::string> failure(n), warnings(n);
  std::vector<double> final_distance(n), grasp_penetration(n), initial_penetration(n);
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
  Hdf5Writer out(path);
  out.write("q", grasps.q);
  out.write_bool("success", success);
  out.write_bool("filter_success", filter);
  out.write("failure", failure);
  out.write("displacement", displacement);
  out.write("rotation", rotation);
  out.write("final_distance", final_distance);
  out.write("grasp_penetration", grasp_penetration);
  out.write("initial_penetration", initial_penetration);
  out.write_bool("penetration_flagged", flagged);
  out.write("contacts_after_closing", contacts);
  out.write("links_in_contact", links);
  out.write_bool("diverged", diverged);
  out.write("warnings", warnings);
  out.write("q_final", q_final);
  out.write("q_outer", q_outer);
  out.write("q_inner", q_inner);
  out.write("closing_direction", closing);
  out.dataset_attribute("displacement", "units", "m");
  out.dataset_attribute("rotation", "units", "rad");
  out.dataset_attribute("q_final", "frame", "base pose in the object's final frame");
  out.dataset_attribute("closing_direction", "columns", "independent coordinates (mimic followers left out)");
  out.attribute("joint_names", hand.full_joint_names());
  out.attribute("independent_joint_names", hand.independent_joint_names());
  out.attribute("hand", hand.name());
  out.attribute("object", scene.object_name());
  out.attribute("protocol", protocol.to_json());
  out.attribute("protocol_name", protocol.name);
  out.attribute("object_mass", scene.object_mass().mass);
  out.attribute("object_volume", scene.object_mass().volume);
  out.attribute("simulator", std::string("MuJoCo 2.2.2"));
  out.attribute("dexsynth_version", version);
  out.close();
}

}  // namespace dexsynth
