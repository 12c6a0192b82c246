#pragma once
// Training data of the D(R,O) network from a grasp dataset (docs/LEARNING.md, "Data"; paper appendix G):
// per grasp, the hand's cloud at a randomised initial configuration, a noisy (or partial) object cloud
// drawn from 65,536 surface samples, the grasp's own robot cloud (point-cloud FK) and its D(R,O) matrix.
// Objects are split into train and unseen (validate) objects by the rule of `dataset export --format dro`,
// so a network trained here is evaluated on the objects the export holds out.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <torch/torch.h>
#include <Eigen/Core>

#include "dexsynth/core/random.h"
#include "dexsynth/dataset/dro_export.h"
#include "dexsynth/geometry/shape.h"
#include "dexsynth/kinematics/hand_model.h"

namespace dexsynth::learning {

enum class ObjectCloud {
  kRandom,   ///< `points` of the surface samples, uniformly without replacement, plus Gaussian noise
  kPartial,  ///< the seed's partial view (appendix C): 2 x `points` drawn, the half facing a random side
};
const char* to_string(ObjectCloud cloud);
/// "random" or "partial"; throws InputError naming `where` otherwise.
ObjectCloud object_cloud_from_string(const std::string& name, const std::string& where);

struct TrainingDataOptions {
  int points = 256;             ///< N_R = N_O: the network's DroNetConfig::points (the hand's cloud size)
  int object_samples = 65536;   ///< surface samples per object, drawn once (seeded by the object's name)
  double object_noise = 0.002;  ///< m, standard deviation of the noise added to each coordinate
  ObjectCloud object_cloud = ObjectCloud::kRandom;
  /// The initial hand pose: the grasp's base turned by up to this angle (rad) about an axis orthogonal
  /// to its approach direction (the base towards the object's origin), as the seed's code.
  double max_initial_rotation = 0.5235987755982988;  // 30 degrees
  /// Initial joints uniform in [lower, lower + fraction x range] ("near their lower limits"); 0 for
  /// unlimited joints.
  double initial_joint_fraction = 0.25;
  /// Unseen objects: dataset export's split (split_objects) with these, so both hold out the same objects.
  double validate_fraction = 0.125;
  std::uint64_t split_seed = 0;
  /// The dataset of each grasp's configuration: "q", or a filtered file's post-simulation "paper/q_final".
  std::string q_dataset = "q";
  std::uint64_t seed = 0;  ///< of the object surface samples

  /// Throws InputError naming the field unless every size is positive, samples >= 2 x points, the
  /// noise, angle and fraction are finite and in range.
  void validate() const;
};

/// What one batch holds. B grasps, N = points; float32 on the CPU (move with .to(device)).
struct TrainingBatch {
  torch::Tensor robot;              ///< (B, N, 3): the hand's cloud at the randomised initial q
  torch::Tensor object;             ///< (B, N, 3): the object cloud, noisy, object frame
  torch::Tensor object_normals;     ///< (B, N, 3): the outward normals of the samples the cloud came from
  torch::Tensor target_robot;       ///< (B, N, 3): the grasp's robot cloud, object frame
  torch::Tensor target_matrix;      ///< (B, N, N): |target_robot_i - object_j|
  torch::Tensor link_rotations;     ///< (B, L, 3, 3): R_WL at the grasp of each fitted link (LinkPointGroups)
  torch::Tensor link_translations;  ///< (B, L, 3): p_WL of the same links
  std::vector<int> examples;        ///< the example indices the batch was made of
};

/// The hand's cloud grouped by link, for the SE(3) loss: the links holding at least 4 cloud points, each
/// with the indices of its points and their coordinates in the link frame.
struct LinkPointGroups {
  std::vector<int> links;                    ///< link indices (HandModel::links())
  std::vector<torch::Tensor> point_indices;  ///< per link, int64 (n_l)
  std::vector<torch::Tensor> p_L;            ///< per link, float32 (n_l, 3)
  static LinkPointGroups from_hand(const HandModel& hand);
};

/// One grasp of the set.
struct TrainingExample {
  int object = -1;         ///< index into DroTrainingSet::objects()
  Eigen::VectorXd q_full;  ///< the grasp (base pose first), the hand's q_full order
};

struct TrainingObject {
  std::string name;  ///< collection+name
  bool validate = false;
  SurfaceSamples surface;  ///< object_samples points and normals, object frame
};

class DroTrainingSet {
 public:
  /// Every grasp of a dataset file (`dataset build`'s grasps.h5 or a filtered file) whose object loaded:
  /// its `q_dataset` rows (joint names checked against `hand`), `object_index` and the object table
  /// (objects/name, objects/source, objects/status), each object's mesh loaded from its source and
  /// sampled. `hand` must have been loaded with point_cloud_size = options.points. Throws InputError
  /// naming the file and field for what is missing or does not fit.
  static DroTrainingSet load(const std::filesystem::path& dataset, const HandModel& hand,
                             const TrainingDataOptions& options);
  /// From objects and grasps already in memory (tests, other front ends); objects' `validate` flags are
  /// set from the split.
  DroTrainingSet(const HandModel& hand, std::vector<TrainingObject> objects,
                 std::vector<TrainingExample> examples, const TrainingDataOptions& options);

  const HandModel& hand() const { return hand_; }
  const TrainingDataOptions& options() const { return options_; }
  const std::vector<TrainingObject>& objects() const { return objects_; }
  const std::vector<TrainingExample>& examples() const { return examples_; }
  const ObjectSplit& split() const { return split_; }
  /// Example indices on train objects / on unseen objects, ascending.
  const std::vector<int>& train_examples() const { return train_; }
  const std::vector<int>& validate_examples() const { return validate_; }
  const LinkPointGroups& link_groups() const { return link_groups_; }

  /// The batch of `examples` (indices into examples()): every random choice (initial pose, which samples,
  /// noise, partial-view side) from split_seed(seed, first_key + example index), so a batch depends only
  /// on its examples and the seed, not on which other examples it holds. `first_key` lets a set that holds
  /// grasps [first_key, first_key + n) of a longer run draw what the whole run's set would.
  TrainingBatch batch(const std::vector<int>& examples, std::uint64_t seed,
                      std::uint64_t first_key = 0) const;

  /// The randomised initial configuration of a grasp (the network's robot input).
  Eigen::VectorXd initial_configuration(const Eigen::VectorXd& q_full, Random& random) const;

 private:
  HandModel hand_;
  TrainingDataOptions options_;
  std::vector<TrainingObject> objects_;
  std::vector<TrainingExample> examples_;
  ObjectSplit split_;
  std::vector<int> train_, validate_;
  LinkPointGroups link_groups_;
};

}  // namespace dexsynth::learning
