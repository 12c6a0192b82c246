#pragma once
// The weighted sum of energy terms, contact candidates, and the ranking of grasps.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dexsynth/core/random.h"
#include "dexsynth/energies/terms.h"

namespace dexsynth {

/// `count` evenly spread points on a link's collision surface (visual when it has none; empty when it has
/// neither), in the link's frame: farthest-point samples of 1024 area-weighted random surface samples.
std::vector<LinkPoint> link_surface_points(const HandModel& hand, int link, int count, Random& random);

/// Candidate contact points on each finger's distal link, generated from its geometry: farthest-point
/// samples of the link's collision surface (visual when it has no collision geometry).
struct ContactCandidates {
  std::vector<std::vector<LinkPoint>> per_finger;  ///< one list per HandModel::finger_tips() entry

  /// `per_finger` candidates on each finger link, seeded. With `links_per_finger` > 1, contacts also on the
  /// links before each fingertip link (its phalanges, up to that many links with collision geometry in
  /// all, never a link shared by two fingers such as the palm): their lists come after the fingertips',
  /// which stay what links_per_finger 1 gives.
  static ContactCandidates from_hand(const HandModel& hand, int per_finger = 24, std::uint64_t seed = 0,
                                     int links_per_finger = 1);
  /// A per-hand override (never required): a JSON file
  ///   {"fingers": [{"link": "LINK", "points": [[x, y, z], ...]}, ...]}
  /// with candidate points in each link's frame (m); one entry per finger, any links of the hand. Throws
  /// InputError naming the file and the entry for a missing field, an unknown link or a bad point.
  static ContactCandidates from_file(const HandModel& hand, const std::filesystem::path& path);
  int num_fingers() const { return static_cast<int>(per_finger.size()); }
  /// The contact set picking candidate choice[f] on finger f.
  std::vector<LinkPoint> select(const std::vector<int>& choice) const;
  /// Per finger, the candidate nearest the object's surface (least |distance|; the first of ties) with the
  /// links at `data`'s pose: where a refinement from a given configuration starts.
  std::vector<int> nearest_to_surface(const HandData& data, const ObjectField& object) const;
};

/// Weights of the default terms. The residuals are squared, so distances enter as m^2: the contact
/// weight 1e5 makes a 1 mm gap cost 0.1, a tenth of a unit force-closure residual. Chosen on Allegro
/// around a 4 cm sphere (tests/solver/test_synthesis.cpp): median contact gap 0.7 mm, penetration 0.5 mm.
struct EnergyWeights {
  double force_closure = 1.0;
  double force_closure_rank = 0.0;  ///< DFC's rank term (ForceClosureRankTerm); 0 leaves it out
  /// WrenchResistanceTerm; 0 leaves it out (the earlier grasps). At 10 more grasps hold under strict and
  /// paper for about 1.4 times the synthesis time (docs/SYNTHESIS.md, "Wrench resistance").
  double wrench_resistance = 10.0;
  double contact_distance = 1e5;
  double hand_penetration = 1e5;
  double joint_limits = 1e2;
  double palm_orientation = 1e4;
  double table = 1e5;
  double self_penetration = 1e5;  ///< with SynthesisOptions::link_penetration
  double object_in_hand = 1e5;    ///< with SynthesisOptions::link_penetration
};

class GraspEnergy {
 public:
  GraspEnergy(const HandModel& hand, const ObjectField& object) : hand_(hand), object_(object) {}

  /// Adds a term; its energy enters as weight * ||r||^2.
  void add(std::shared_ptr<const EnergyTerm> term, double weight);
  /// The default terms: force closure, wrench resistance (unless its weight is 0), contact distance, hand
  /// penetration (point cloud), joint limits.
  static GraspEnergy with_default_terms(const HandModel& hand, const ObjectField& object,
                                        const EnergyWeights& weights = {});

  struct Evaluation {
    double value = 0.0;               ///< sum of weighted term energies
    std::vector<double> term_values;  ///< weighted energy of each term, in order of addition
    Eigen::VectorXd residuals;        ///< stacked sqrt(weight) * r
    Eigen::MatrixXd jacobian;         ///< d residuals / dq (only with_jacobian)
    Eigen::VectorXd gradient;         ///< dE/dq = 2 J^T r (only with_jacobian)
  };

  /// Evaluates at independent q with the given contacts; `data` is the scratch HandData (one per thread).
  void evaluate(const Eigen::VectorXd& q, const std::vector<LinkPoint>& contacts, HandData& data,
                Evaluation& out, bool with_jacobian) const;
  /// Value only.
  double value(const Eigen::VectorXd& q, const std::vector<LinkPoint>& contacts, HandData& data) const;

  int num_residuals(int num_contacts) const;
  int num_terms() const { return static_cast<int>(terms_.size()); }
  std::vector<std::string> term_names() const;
  /// Term i (in order of addition) and its weight: what a per-term breakdown evaluates.
  const EnergyTerm& term(int i) const { return *terms_[i].term; }
  double weight(int i) const { return terms_[i].weight; }
  const HandModel& hand() const { return hand_; }
  const ObjectField& object() const { return object_; }

 private:
  struct WeightedTerm {
    std::shared_ptr<const EnergyTerm> term;
    double weight;
  };
  const HandModel& hand_;
  const ObjectField& object_;
  std::vector<WeightedTerm> terms_;
};

/// Indices of grasps sorted by energy, lowest first (ties by index): the seed picks among the top 5.
std::vector<int> rank_by_energy(const std::vector<double>& energies);

}  // namespace dexsynth
