#pragma once
// Inference with a trained D(R,O) network (docs/LEARNING.md, "Inference"): matrices for an object, ready
// for dro::refine (RefineInput::matrix).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dexsynth/geometry/object_model.h"
#include "dexsynth/geometry/shape.h"
#include "dexsynth/kinematics/hand_model.h"
#include "dexsynth/learning/training.h"

namespace dexsynth::learning {

struct PredictedMatrices {
  std::vector<Eigen::MatrixXd> distances;  ///< n matrices, N_R x N_O (rows: the hand's cloud, in order)
  std::vector<Points3> object_W;           ///< the object cloud each was predicted for, N_O x 3
};

/// Matrices of grasps [first_index, first_index + count) of `hand` (loaded with point_cloud_size = the
/// model's points) on an object given by its surface samples (at least 2 x points). Grasp g's robot input
/// is the hand's cloud at a uniformly random base orientation, then the training's initial pose around it
/// (turned up to max_initial_rotation, joints near their lower limits); the object cloud is `points` of
/// the samples, without noise; the latent is the prior's. Every choice of grasp g is drawn from (seed, g),
/// so a run split into chunks predicts what one run does, on any number of `threads` (TBB; 0: all cores;
/// call set_compute_threads(1) first, so that each forward pass keeps to its thread).
PredictedMatrices predict_matrices(const LoadedModel& model, const HandModel& hand,
                                   const SurfaceSamples& surface, int count, std::uint64_t seed,
                                   std::uint64_t first_index = 0, int threads = 1);

/// The hand of `urdf` with a point cloud of `points` (a model's config.points), as the network sees it.
HandModel hand_at_cloud_size(const std::filesystem::path& urdf, int points);

/// The hand of `urdf` at `model`'s cloud size. Throws InputError, naming `model_file`, when it is not the
/// hand the model was trained on.
HandModel hand_for_model(const LoadedModel& model, const std::filesystem::path& model_file,
                         const std::filesystem::path& urdf);

/// The surface samples the network's object clouds are drawn from: the model's object_samples of `object`,
/// from (seed, the object's name).
SurfaceSamples network_surface_samples(const LoadedModel& model, const ObjectModel& object,
                                       std::uint64_t seed);

/// Starts for `synthesize` from a trained network, instead of its random initialiser (`generate --init
/// dro:MODEL`, `dataset build --init dro:MODEL`; docs/LEARNING.md): grasp g's start is the pose that
/// dro's recovery (multilateration, Kabsch, IK) finds in the network's matrix g.
class NetworkStarts {
 public:
  /// Loads the model and `hand_urdf` at the model's cloud size; predicts and recovers on `threads` (0: all
  /// cores), with the same result for any number. Throws InputError when the file is no model or the hand
  /// is not the one it was trained on.
  NetworkStarts(const std::filesystem::path& model_file, const std::filesystem::path& hand_urdf,
                int threads = 1);

  /// Full configurations of grasps [first_index, first_index + count) on `object` (any HandModel of the
  /// same URDF takes them); the network's choices are drawn from `seed` as in predict_matrices.
  std::vector<Eigen::VectorXd> operator()(const ObjectModel& object, std::uint64_t seed,
                                          std::uint64_t first_index, int count) const;

  const ModelInfo& info() const { return model_.info; }

 private:
  int threads_;
  LoadedModel model_;
  HandModel hand_;
};

}  // namespace dexsynth::learning
