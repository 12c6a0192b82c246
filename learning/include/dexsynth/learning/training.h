#pragma once
// Training the D(R,O) network (docs/LEARNING.md, "Training"): the paper's losses, Adam, checkpoints that a
// run resumes from exactly, and the model file inference loads.
//
// Determinism: the network's initial weights come from torch::manual_seed(seed); step s draws its batch
// from the permutation of epoch floor(s B / n) (seeded by (seed, epoch)), its data from (seed, epoch) per
// example, and the CVAE's noise from torch::manual_seed(split_seed(seed, s)). So a run is a function of
// (data, options, thread count), and a checkpoint (weights, BatchNorm statistics, Adam's moments, the step)
// holds everything a resumed run needs.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include <torch/torch.h>

#include "dexsynth/learning/dro_net.h"
#include "dexsynth/learning/training_data.h"

namespace dexsynth::learning {

// ---------------------------------------------------------------------------------------------------
// Differentiable recovery (the losses see the grasp the predicted matrix stands for)

/// Each robot point from its row of distances to the object cloud, by linear least squares: |p - o_j|^2 =
/// d_j^2 minus its mean over j, so -2 (o_j - o_mean) . p = d_j^2 - mean(d^2) - |o_j|^2 + mean(|o|^2).
/// distances (B, N_R, N_O), object (B, N_O, 3) -> (B, N_R, 3). Exact for an exact matrix of a cloud that
/// spans 3-D; differentiable.
torch::Tensor multilaterate(const torch::Tensor& distances, const torch::Tensor& object);

struct LinkPoses {
  torch::Tensor rotations;     ///< (B, L, 3, 3)
  torch::Tensor translations;  ///< (B, L, 3)
};

/// Each group's rigid pose by Kabsch (SVD, reflections fixed): R, t minimising sum |R p_L + t - p_W|^2
/// over the group's points. points_W (B, N_R, 3). Differentiable where the singular values are distinct.
LinkPoses fit_link_poses(const LinkPointGroups& groups, const torch::Tensor& points_W);

// ---------------------------------------------------------------------------------------------------
// Losses

/// The paper's weights (DESIGN.md): L1 on D x 1, KL x 0.01, SE(3) x 0.01, depth x 1.
struct LossWeights {
  double l1 = 1.0, kl = 0.01, se3 = 0.01, depth = 1.0;
};

struct DroLosses {
  torch::Tensor total;  ///< the weighted sum (scalar)
  torch::Tensor l1;     ///< mean |D - D_target| (m)
  torch::Tensor kl;     ///< mean over the batch of KL(q(z | grasp) || N(0, I)); 0 without a posterior
  torch::Tensor se3;    ///< mean over links of |t - t_target|^2 (m^2) + |R - R_target|_F^2
  torch::Tensor depth;  ///< mean over robot points of how far the recovered point lies inside the object
                        ///< (m): max(0, (o - p) . n) for the nearest object point o and its normal n
};

/// The losses of a forward pass on a batch (a weight of 0 skips its term's computation).
DroLosses dro_losses(const DroNetOutput& output, const TrainingBatch& batch, const LinkPointGroups& groups,
                     const LossWeights& weights);

// ---------------------------------------------------------------------------------------------------
// Training

struct TrainOptions {
  int64_t batch_size = 8;
  double learning_rate = 1e-4;  ///< Adam (the paper's)
  LossWeights weights;
  std::uint64_t seed = 0;
  /// Grasps of unseen objects in the fixed validation batch (evaluate()); at most that many exist.
  int64_t validation_grasps = 32;
};

/// One step's figures.
struct StepRecord {
  int64_t step = 0;  ///< the step just taken (1 for the first)
  int64_t epoch = 0;
  double total = 0, l1 = 0, kl = 0, se3 = 0, depth = 0;
  bool skipped = false;  ///< a non-finite loss or gradient: no update was made (reported, never applied)
};

/// Losses on the validation batch: with the CVAE's posterior (as in training) and with the prior latent
/// (as at inference; L1 only).
struct Evaluation {
  double total = 0, l1 = 0, kl = 0, se3 = 0, depth = 0, prior_l1 = 0;
  int64_t grasps = 0;
};

/// What a model file holds besides the weights.
struct ModelInfo {
  DroNetConfig config;
  TrainingDataOptions data;
  TrainOptions train;
  std::string hand_name;     ///< HandModel::name() of the hand it was trained on
  int64_t step = 0;          ///< optimiser steps taken
  int64_t train_grasps = 0;  ///< examples on train objects
  std::vector<std::string> validate_objects;
};

class DroTrainer {
 public:
  /// A fresh network (weights from torch::manual_seed(options.seed)) and Adam. Throws InputError when the
  /// set has no train grasps or the data's points differ from the config's.
  DroTrainer(const DroTrainingSet& data, const DroNetConfig& config, const TrainOptions& options);

  /// One Adam step on the next batch.
  StepRecord step();
  /// The losses on the fixed validation batch (unseen objects; train objects when there are none), in
  /// eval mode, no gradients.
  Evaluation evaluate();
  int64_t steps_done() const { return step_; }
  DroNet& model() { return model_; }
  ModelInfo info() const;

  /// Writes weights, BatchNorm statistics, Adam's state, the step and ModelInfo to `path` atomically
  /// (temporary file, then rename): a kill leaves the previous file whole. Without the optimiser's state
  /// (`with_optimizer` false) the file is a third of the size and serves inference only.
  void save(const std::filesystem::path& path, bool with_optimizer = true) const;
  /// Restores a file written by save (with the optimiser). Throws InputError naming the file and field
  /// when it is not such a file, has no optimiser state, or when its configuration, data or training options
  /// differ from this trainer's (a run resumes only with what started it).
  void resume(const std::filesystem::path& path);

 private:
  std::vector<int> batch_examples(int64_t step, int64_t& epoch) const;

  const DroTrainingSet& data_;
  DroNetConfig config_;
  TrainOptions options_;
  DroNet model_{nullptr};
  std::unique_ptr<torch::optim::Adam> optimizer_;
  int64_t step_ = 0;
  std::vector<int> validation_examples_;
};

/// A trained network for inference: the model (eval mode) and what it was trained with.
struct LoadedModel {
  DroNet model{nullptr};
  ModelInfo info;
};
/// Reads a file written by DroTrainer::save. Throws InputError naming the file when it is not one.
LoadedModel load_model(const std::filesystem::path& path);

}  // namespace dexsynth::learning
