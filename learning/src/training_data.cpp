#include "dexsynth/learning/training_data.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <Eigen/Geometry>

#include "dexsynth/core/error.h"
#include "dexsynth/core/hash.h"
#include "dexsynth/core/random.h"
#include "dexsynth/dataset/synthesis_table.h"
#include "dexsynth/geometry/object_model.h"
#include "dexsynth/io/grasp_file.h"
#include "dexsynth/io/hdf5_table.h"
#include "dexsynth/kinematics/forward_kinematics.h"

namespace dexsynth::learning {

const char* to_string(ObjectCloud cloud) { return cloud == ObjectCloud::kPartial ? "partial" : "random"; }

ObjectCloud object_cloud_from_string(const std::string& name, const std::string& where) {
  if (name == "random") return ObjectCloud::kRandom;
  if (name == "partial") return ObjectCloud::kPartial;
  throw InputError(where + ": object cloud '" + name + "' is neither 'random' nor 'partial'");
}

void TrainingDataOptions::validate() const {
  const auto field = [](const std::string& name, double value, const std::string& rule) {
    return "training data: " + name + " = " + std::to_string(value) + ": " + rule;
  };
  require_input(points > 0, field("points", points, "must be > 0"));
  require_input(object_samples >= 2 * points,
                field("object_samples", object_samples, "must be at least 2 x points (partial views)"));
  require_input(std::isfinite(object_noise) && object_noise >= 0,
                field("object_noise", object_noise, "must be finite and >= 0"));
  require_input(std::isfinite(max_initial_rotation) && max_initial_rotation >= 0 &&
                    max_initial_rotation <= 3.141592653589793,
                field("max_initial_rotation", max_initial_rotation, "must be within [0, pi]"));
  require_input(
      std::isfinite(initial_joint_fraction) && initial_joint_fraction >= 0 && initial_joint_fraction <= 1,
      field("initial_joint_fraction", initial_joint_fraction, "must be within [0, 1]"));
  require_input(!q_dataset.empty(), "training data: q_dataset is empty");
}

LinkPointGroups LinkPointGroups::from_hand(const HandModel& hand) {
  const HandPointCloud& cloud = hand.point_cloud();
  std::map<int, std::vector<int64_t>> by_link;
  for (int i = 0; i < cloud.size(); ++i) by_link[cloud.link[i]].push_back(i);
  LinkPointGroups groups;
  // A rigid fit needs at least 3 points off a line; 4 keeps slivers of a link out.
  for (const auto& [link, indices] : by_link) {
    if (indices.size() < 4) continue;
    torch::Tensor p_L = torch::empty({static_cast<int64_t>(indices.size()), 3}, torch::kFloat32);
    auto p = p_L.accessor<float, 2>();
    for (size_t k = 0; k < indices.size(); ++k)
      for (int c = 0; c < 3; ++c) p[k][c] = static_cast<float>(cloud.p_L(indices[k], c));
    groups.links.push_back(link);
    groups.point_indices.push_back(torch::tensor(indices, torch::kInt64));
    groups.p_L.push_back(p_L);
  }
  return groups;
}

DroTrainingSet::DroTrainingSet(const HandModel& hand, std::vector<TrainingObject> objects,
                               std::vector<TrainingExample> examples, const TrainingDataOptions& options)
    : hand_(hand), options_(options), objects_(std::move(objects)), examples_(std::move(examples)) {
  options_.validate();
  require_input(hand_.point_cloud().size() == options_.points,
                "training data: the hand '" + hand_.name() + "' has a cloud of " +
                    std::to_string(hand_.point_cloud().size()) + " points, the network takes " +
                    std::to_string(options_.points) + " (load it with point_cloud_size = points)");
  std::vector<std::string> names;
  for (const TrainingObject& object : objects_) {
    require_input(object.surface.points.rows() >= 2 * options_.points,
                  "training data: object '" + object.name + "' has " +
                      std::to_string(object.surface.points.rows()) + " surface samples, fewer than 2 x " +
                      std::to_string(options_.points));
    names.push_back(object.name);
  }
  split_ = split_objects(names, options_.validate_fraction, options_.split_seed);
  const std::set<std::string> unseen(split_.validate.begin(), split_.validate.end());
  for (TrainingObject& object : objects_) object.validate = unseen.count(object.name) > 0;
  for (size_t e = 0; e < examples_.size(); ++e) {
    const TrainingExample& example = examples_[e];
    require_input(example.object >= 0 && example.object < static_cast<int>(objects_.size()),
                  "training data: grasp " + std::to_string(e) + " names object " +
                      std::to_string(example.object) + " of " + std::to_string(objects_.size()));
    require_input(example.q_full.size() == hand_.num_full() && example.q_full.allFinite(),
                  "training data: grasp " + std::to_string(e) + " is not " +
                      std::to_string(hand_.num_full()) + " finite values");
    (objects_[example.object].validate ? validate_ : train_).push_back(static_cast<int>(e));
  }
  link_groups_ = LinkPointGroups::from_hand(hand_);
}

DroTrainingSet DroTrainingSet::load(const std::filesystem::path& dataset, const HandModel& hand,
                                    const TrainingDataOptions& options) {
  options.validate();
  const std::string where = "training data " + dataset.string();
  const Table table = read_table(dataset);
  const Array& q_array = table.at(options.q_dataset, where);
  require_input(q_array.rank == 2 && q_array.cols == hand.num_full(),
                where + ": '" + options.q_dataset + "' is " + std::to_string(q_array.rows) + " x " +
                    std::to_string(q_array.cols) + ", the hand has " + std::to_string(hand.num_full()) +
                    " coordinates");
  GraspSet names_only;
  if (const auto found = table.string_attributes.find("joint_names"); found != table.string_attributes.end())
    names_only.joint_names = found->second.values;
  check_joint_names(names_only, hand, where);
  const Eigen::MatrixXd q = q_array.matrix();
  const std::vector<std::int32_t>& object_index = table.at("object_index", where).i32();
  const std::vector<std::string>& names = table.at("objects/name", where).text();
  const std::vector<std::string>& sources = table.at("objects/source", where).text();
  const std::vector<std::string>& status = table.at("objects/status", where).text();
  require_input(sources.size() == names.size() && status.size() == names.size(),
                where + ": the object table's columns differ in length");

  ObjectOptions object_options;
  object_options.build_grid = false;  // only the surface is sampled
  std::vector<TrainingObject> objects;
  std::vector<int> remap(names.size(), -1);
  for (size_t o = 0; o < names.size(); ++o) {
    if (status[o] != "ok") continue;
    TrainingObject object;
    object.name = names[o];
    try {
      const ObjectModel model = load_object_model(sources[o], object_options);
      Random random(split_seed(options.seed, fnv1a(object.name)));
      object.surface = model.sample_surface(options.object_samples, random);
    } catch (const InputError& error) {
      throw InputError(where + ": object '" + names[o] + "' (" + sources[o] + "): " + error.what());
    }
    remap[o] = static_cast<int>(objects.size());
    objects.push_back(std::move(object));
  }
  std::vector<TrainingExample> examples;
  for (Eigen::Index row = 0; row < q.rows(); ++row) {
    const std::int32_t o = object_index.at(static_cast<size_t>(row));
    require_input(o >= 0 && o < static_cast<std::int32_t>(names.size()),
                  where + ": object_index[" + std::to_string(row) + "] = " + std::to_string(o) +
                      " is outside the object table");
    if (remap[o] < 0 || !q.row(row).allFinite()) continue;
    examples.push_back({remap[o], q.row(row).transpose()});
  }
  return DroTrainingSet(hand, std::move(objects), std::move(examples), options);
}

Eigen::VectorXd DroTrainingSet::initial_configuration(const Eigen::VectorXd& q_full, Random& random) const {
  Eigen::VectorXd q = hand_.independent_from_full(q_full);
  const Eigen::Vector3d p_WB = q.head<3>();
  const Eigen::Matrix3d R_WB =
      (Eigen::AngleAxisd(q[3], Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(q[4], Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(q[5], Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  // The axis is orthogonal to the approach (base towards the object's origin), so the turn tilts the
  // palm rather than spinning it about the approach.
  const Eigen::Vector3d approach =
      p_WB.norm() > 1e-9 ? Eigen::Vector3d(-p_WB.normalized()) : Eigen::Vector3d::UnitZ();
  Eigen::Vector3d axis = random.unit_vector();
  axis -= axis.dot(approach) * approach;
  if (axis.norm() < 1e-9) axis = approach.unitOrthogonal();
  const double angle = random.uniform(0.0, options_.max_initial_rotation);
  const Eigen::Matrix3d R_turned = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix() * R_WB;
  q.segment<3>(3) = R_turned.eulerAngles(0, 1, 2);
  const Eigen::VectorXd lower = hand_.independent_lower(), upper = hand_.independent_upper();
  for (int i = HandModel::kNumVirtual; i < q.size(); ++i) {
    const double u = random.uniform();
    q[i] = std::isfinite(lower[i]) && std::isfinite(upper[i])
               ? lower[i] + u * options_.initial_joint_fraction * (upper[i] - lower[i])
               : 0.0;
  }
  return hand_.full_from_independent(q);
}

namespace {
torch::Tensor to_tensor(const Points3& points) {
  torch::Tensor out = torch::empty({points.rows(), 3}, torch::kFloat32);
  auto a = out.accessor<float, 2>();
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    for (int c = 0; c < 3; ++c) a[i][c] = static_cast<float>(points(i, c));
  return out;
}
}  // namespace

TrainingBatch DroTrainingSet::batch(const std::vector<int>& examples, std::uint64_t seed,
                                    std::uint64_t first_key) const {
  require_input(!examples.empty(), "training data: an empty batch");
  const int n = options_.points;
  const int links = static_cast<int>(link_groups_.links.size());
  std::vector<torch::Tensor> robot, object, normals, target, rotations, translations;
  HandData data(hand_);
  for (int e : examples) {
    require_input(e >= 0 && e < static_cast<int>(examples_.size()),
                  "training data: example " + std::to_string(e) + " of " + std::to_string(examples_.size()));
    const TrainingExample& example = examples_[e];
    Random random(split_seed(seed, first_key + static_cast<std::uint64_t>(e)));
    forward_kinematics(hand_, data, initial_configuration(example.q_full, random));
    robot.push_back(to_tensor(posed_point_cloud(hand_, data)));
    forward_kinematics(hand_, data, example.q_full);
    target.push_back(to_tensor(posed_point_cloud(hand_, data)));
    torch::Tensor R = torch::empty({links, 3, 3}, torch::kFloat32),
                  p = torch::empty({links, 3}, torch::kFloat32);
    auto Ra = R.accessor<float, 3>();
    auto pa = p.accessor<float, 2>();
    for (int l = 0; l < links; ++l) {
      const Eigen::Isometry3d& X_WL = data.X_WL[link_groups_.links[l]];
      for (int r = 0; r < 3; ++r) {
        pa[l][r] = static_cast<float>(X_WL.translation()[r]);
        for (int c = 0; c < 3; ++c) Ra[l][r][c] = static_cast<float>(X_WL.linear()(r, c));
      }
    }
    rotations.push_back(R);
    translations.push_back(p);

    // The object cloud: distinct samples (a partial draw takes twice as many, then keeps the facing half).
    const SurfaceSamples& surface = objects_[example.object].surface;
    const int draw = options_.object_cloud == ObjectCloud::kPartial ? 2 * n : n;
    std::vector<int> order(static_cast<size_t>(surface.points.rows()));
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    for (int i = 0; i < draw; ++i)  // partial Fisher-Yates: the first `draw` entries
      std::swap(order[i], order[i + random.index(order.size() - i)]);
    SurfaceSamples drawn;
    drawn.points.resize(draw, 3);
    drawn.normals.resize(draw, 3);
    for (int i = 0; i < draw; ++i) {
      drawn.points.row(i) = surface.points.row(order[i]);
      drawn.normals.row(i) = surface.normals.row(order[i]);
    }
    if (options_.object_cloud == ObjectCloud::kPartial) drawn = partial_view(drawn, random);
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) drawn.points(i, c) += random.normal(0.0, options_.object_noise);
    object.push_back(to_tensor(drawn.points));
    normals.push_back(to_tensor(drawn.normals));
  }
  TrainingBatch batch;
  batch.robot = torch::stack(robot);
  batch.object = torch::stack(object);
  batch.object_normals = torch::stack(normals);
  batch.target_robot = torch::stack(target);
  // Exact differences, not the |a|^2 + |b|^2 - 2ab shortcut, which loses float32 digits at these sizes.
  batch.target_matrix = torch::cdist(batch.target_robot, batch.object, 2.0, /*donot_use_mm=*/2);
  batch.link_rotations = torch::stack(rotations);
  batch.link_translations = torch::stack(translations);
  batch.examples = examples;
  return batch;
}

}  // namespace dexsynth::learning
