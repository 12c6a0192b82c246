#include "dexsynth/energies/grasp_energy.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>

#include <nlohmann/json.hpp>

#include "dexsynth/core/error.h"

namespace dexsynth {

std::vector<LinkPoint> link_surface_points(const HandModel& hand, int link_index, int count, Random& random) {
  const Link& link = hand.link(link_index);
  const std::vector<LinkGeometry>& pieces = link.collisions.empty() ? link.visuals : link.collisions;
  if (pieces.empty() || count <= 0) return {};
  // Dense samples over all pieces (area-weighted), thinned to evenly spread points.
  Points3 dense(0, 3);
  double total_area = 0;
  for (const LinkGeometry& piece : pieces) total_area += piece.shape.surface_area();
  for (const LinkGeometry& piece : pieces) {
    const int samples_here =
        std::max(1, static_cast<int>(std::lround(1024 * piece.shape.surface_area() / total_area)));
    const SurfaceSamples samples = sample_surface(piece.shape, samples_here, random);
    const Eigen::Index offset = dense.rows();
    dense.conservativeResize(offset + samples_here, 3);
    for (int i = 0; i < samples_here; ++i)
      dense.row(offset + i) = (piece.X_LG * Eigen::Vector3d(samples.points.row(i))).transpose();
  }
  std::vector<LinkPoint> points;
  for (int index : farthest_point_sampling(dense, count, 0))
    points.push_back({link_index, dense.row(index).transpose()});
  return points;
}

ContactCandidates ContactCandidates::from_hand(const HandModel& hand, int per_finger, std::uint64_t seed,
                                               int links_per_finger) {
  require_input(per_finger > 0, "contact candidates: per_finger must be positive");
  require_input(links_per_finger > 0, "contact candidates: links_per_finger must be positive");
  require_input(!hand.finger_tips().empty(),
                "hand '" + hand.name() + "' has no fingertips to place contacts on");
  ContactCandidates candidates;
  Random random(seed);
  for (const FingerTip& tip : hand.finger_tips())
    candidates.per_finger.push_back(link_surface_points(hand, tip.finger_link, per_finger, random));
  if (links_per_finger == 1) return candidates;
  // A link on the way to two fingertips (the palm, a hand's base) belongs to no finger.
  std::vector<int> fingers_through(hand.num_links(), 0);
  for (const FingerTip& tip : hand.finger_tips())
    for (int link = tip.finger_link; link >= 0; link = hand.link(link).parent) ++fingers_through[link];
  for (const FingerTip& tip : hand.finger_tips()) {
    int link = hand.link(tip.finger_link).parent;
    for (int added = 1; added < links_per_finger && link >= 0 && fingers_through[link] == 1;
         link = hand.link(link).parent) {
      if (hand.link(link).collisions.empty()) continue;
      candidates.per_finger.push_back(link_surface_points(hand, link, per_finger, random));
      ++added;
    }
  }
  return candidates;
}

ContactCandidates ContactCandidates::from_file(const HandModel& hand, const std::filesystem::path& path) {
  const std::string where = "contact file '" + path.string() + "'";
  std::ifstream in(path);
  require_input(in.good(), where + ": cannot be read");
  nlohmann::json json;
  try {
    in >> json;
  } catch (const std::exception& error) {
    throw InputError(where + ": not JSON (" + error.what() + ")");
  }
  require_input(
      json.is_object() && json.contains("fingers") && json["fingers"].is_array() && !json["fingers"].empty(),
      where + ": expected {\"fingers\": [{\"link\": ..., \"points\": [[x, y, z], ...]}, ...]}");
  ContactCandidates candidates;
  for (size_t f = 0; f < json["fingers"].size(); ++f) {
    const nlohmann::json& finger = json["fingers"][f];
    const std::string entry = where + ", fingers[" + std::to_string(f) + "]";
    require_input(finger.is_object() && finger.contains("link") && finger["link"].is_string(),
                  entry + ": field 'link' (a link name) missing");
    const std::string name = finger["link"].get<std::string>();
    const int link = hand.find_link(name);
    require_input(link >= 0, entry + ": hand '" + hand.name() + "' has no link '" + name + "'");
    require_input(finger.contains("points") && finger["points"].is_array() && !finger["points"].empty(),
                  entry + ": field 'points' (a non-empty list of [x, y, z] in the link frame, m) missing");
    std::vector<LinkPoint> points;
    for (size_t i = 0; i < finger["points"].size(); ++i) {
      const nlohmann::json& point = finger["points"][i];
      const std::string item = entry + ".points[" + std::to_string(i) + "]";
      require_input(point.is_array() && point.size() == 3, item + ": expected [x, y, z]");
      Eigen::Vector3d p_L;
      for (int k = 0; k < 3; ++k) {
        require_input(point[k].is_number() && std::isfinite(point[k].get<double>()),
                      item + ": not a finite number");
        p_L[k] = point[k].get<double>();
      }
      require_input(p_L.norm() < 1.0, item + ": more than 1 m from the link origin (units are metres)");
      points.push_back({link, p_L});
    }
    candidates.per_finger.push_back(std::move(points));
  }
  return candidates;
}

std::vector<LinkPoint> ContactCandidates::select(const std::vector<int>& choice) const {
  require_input(choice.size() == per_finger.size(), "contact choice: one index per finger expected");
  std::vector<LinkPoint> contacts;
  for (size_t f = 0; f < choice.size(); ++f) contacts.push_back(per_finger[f].at(choice[f]));
  return contacts;
}

std::vector<int> ContactCandidates::nearest_to_surface(const HandData& data,
                                                       const ObjectField& object) const {
  std::vector<int> choice;
  for (const auto& finger : per_finger) {
    int best = 0;
    double best_distance = INFINITY;
    for (size_t c = 0; c < finger.size(); ++c) {
      const double d =
          std::abs(object.signed_distance(data.X_WL[finger[c].link] * finger[c].p_L, nullptr, nullptr));
      if (d < best_distance) {
        best_distance = d;
        best = static_cast<int>(c);
      }
    }
    choice.push_back(best);
  }
  return choice;
}

void GraspEnergy::add(std::shared_ptr<const EnergyTerm> term, double weight) {
  require_input(term != nullptr, "energy: null term");
  require_input(std::isfinite(weight) && weight >= 0,
                "energy: weight of '" + term->name() + "' must be >= 0");
  terms_.push_back({std::move(term), weight});
}

GraspEnergy GraspEnergy::with_default_terms(const HandModel& hand, const ObjectField& object,
                                            const EnergyWeights& weights) {
  GraspEnergy energy(hand, object);
  energy.add(std::make_shared<ForceClosureTerm>(), weights.force_closure);
  if (weights.force_closure_rank > 0.0)
    energy.add(std::make_shared<ForceClosureRankTerm>(), weights.force_closure_rank);
  if (weights.wrench_resistance > 0.0)
    energy.add(std::make_shared<WrenchResistanceTerm>(), weights.wrench_resistance);
  energy.add(std::make_shared<ContactDistanceTerm>(), weights.contact_distance);
  energy.add(std::shared_ptr<const EnergyTerm>(HandPenetrationTerm::from_point_cloud(hand)),
             weights.hand_penetration);
  energy.add(std::make_shared<JointLimitTerm>(), weights.joint_limits);
  return energy;
}

int GraspEnergy::num_residuals(int num_contacts) const {
  int total = 0;
  for (const WeightedTerm& entry : terms_) total += entry.term->num_residuals(hand_, num_contacts);
  return total;
}

std::vector<std::string> GraspEnergy::term_names() const {
  std::vector<std::string> names;
  for (const WeightedTerm& entry : terms_) names.push_back(entry.term->name());
  return names;
}

void GraspEnergy::evaluate(const Eigen::VectorXd& q, const std::vector<LinkPoint>& contacts, HandData& data,
                           Evaluation& out, bool with_jacobian) const {
  require_input(q.size() == hand_.num_independent(), "energy: q has the wrong size");
  forward_kinematics(hand_, data, hand_.full_from_independent(q));
  const int rows = num_residuals(static_cast<int>(contacts.size()));
  const int columns = hand_.num_independent();
  out.residuals.resize(rows);
  if (with_jacobian) out.jacobian.resize(rows, columns);
  out.term_values.assign(terms_.size(), 0.0);
  const TermInput input{hand_, data, q, object_, contacts};
  int row = 0;
  for (size_t t = 0; t < terms_.size(); ++t) {
    const int m = terms_[t].term->num_residuals(hand_, static_cast<int>(contacts.size()));
    Eigen::Ref<Eigen::VectorXd> r = out.residuals.segment(row, m);
    if (with_jacobian) {
      Eigen::Ref<Eigen::MatrixXd> J = out.jacobian.middleRows(row, m);
      terms_[t].term->evaluate(input, r, &J);
      J *= std::sqrt(terms_[t].weight);
    } else {
      terms_[t].term->evaluate(input, r, nullptr);
    }
    r *= std::sqrt(terms_[t].weight);
    out.term_values[t] = r.squaredNorm();
    row += m;
  }
  out.value = out.residuals.squaredNorm();
  if (with_jacobian) out.gradient = 2.0 * out.jacobian.transpose() * out.residuals;
}

double GraspEnergy::value(const Eigen::VectorXd& q, const std::vector<LinkPoint>& contacts,
                          HandData& data) const {
  Evaluation evaluation;
  evaluate(q, contacts, data, evaluation, false);
  return evaluation.value;
}

std::vector<int> rank_by_energy(const std::vector<double>& energies) {
  std::vector<int> order(energies.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    // NaN energies sort last.
    const double ea = std::isnan(energies[a]) ? INFINITY : energies[a];
    const double eb = std::isnan(energies[b]) ? INFINITY : energies[b];
    return ea < eb;
  });
  return order;
}

}  // namespace dexsynth
