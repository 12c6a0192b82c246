#pragma once
// Inference with a trained D(R,O) network (docs/LEARNING.md, "Inference"): matrices for an object, ready
// for dro::refine (RefineInput::matrix).

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dexsynth/geometry/shape.h"
#include "dexsynth/kinematics/hand_model.h"
#include "dexsynth/learning/training.h"

namespace dexsynth::learning {

struct PredictedMatrices {
  std::vector<Eigen::MatrixXd> distances;  ///< n matrices, N_R x N_O (rows: the hand's cloud, in order)
  std::vector<Points3> object_W;           ///< the object cloud each was predicted for, N_O x 3
};

/// `count` matrices of `hand` (loaded with point_cloud_size = the model's points) on an object given by
/// its surface samples (at least 2 x points). Grasp i's robot input is the hand's cloud at a uniformly
/// random base orientation, then the training's initial pose around it (turned up to
/// max_initial_rotation, joints near their lower limits); the object cloud is `points` of the samples,
/// without noise; the latent is the prior's, seeded by (seed, i). So grasp i does not depend on `count`.
PredictedMatrices predict_matrices(const LoadedModel& model, const HandModel& hand,
                                   const SurfaceSamples& surface, int count, std::uint64_t seed);

}  // namespace dexsynth::learning
