#pragma once
// The learned D(R,O) network (docs/LEARNING.md, paper appendix F and H): two static-graph DGCNN encoders
// (robot, object), one cross-attention block per side, a CVAE latent, and a symmetric MLP distance kernel
// evaluated on every (robot point, object point) pair in tiles.
//
// Shapes: B batch, N_R robot points, N_O object points, E embedding size, L latent size, P = E + L.
// Clouds are float32 (B, N, 3) tensors on any torch::Device; every module computes on the device its
// inputs and parameters live on (move a module with `->to(device)`), nothing is tied to the CPU.
// A D(R,O) matrix is (B, N_R, N_O): row = robot point, column = object point (dro/refine.h's layout);
// to_eigen_matrix gives one of them as the float64 Eigen matrix the recovery takes.

#include <cstdint>
#include <vector>

#include <torch/torch.h>
#include <Eigen/Core>

namespace dexsynth::learning {

// ---------------------------------------------------------------------------------------------------
// Configuration

/// Every size of the network. paper() is the paper's network; small() one that trains on 2 CPU cores.
struct DroNetConfig {
  int64_t points = 512;     ///< points per cloud the data gives (N_R = N_O); the modules accept any N >= k
  int64_t neighbours = 32;  ///< k of the static kNN graph (the point itself included)
  std::vector<int64_t> edge_channels = {64, 64, 128, 256, 512};  ///< the five 1x1 convolutions' outputs
  int64_t embedding = 512;                                       ///< E: per-point embedding size
  int64_t heads = 4;                                             ///< attention heads (E % heads == 0)
  int64_t feedforward = 1024;  ///< hidden size of the attention block's feed-forward (the DCP code's 1024)
  int64_t latent = 64;         ///< L: CVAE latent size
  int64_t cvae_hidden = 256;   ///< hidden size of the CVAE's pooled-feature MLP (4 L, as the paper's code)
  std::vector<int64_t> kernel_hidden = {300, 100};  ///< the kernel MLP's hidden layers (then one output)
  int64_t blocks = 4;                               ///< D(R,O) computed in blocks x blocks tiles
  bool center_robot = true;  ///< subtract the robot cloud's mean before encoding (the paper does)

  /// The paper's sizes (the defaults above).
  static DroNetConfig paper();
  /// 256 points, k 16, channels {32, 32, 64, 128, 128}, E 128, feed-forward 256, L 32, CVAE MLP 128,
  /// kernel {64, 32}: docs/LEARNING.md gives its parameter count and cost.
  static DroNetConfig small();

  /// Throws InputError naming the field, its value and the rule unless every size is positive, there are
  /// five edge channels, E divides by heads, kernel_hidden is not empty and neighbours <= points.
  void validate() const;
};

/// Sum of numel() over module.parameters() (every trainable tensor, submodules included).
int64_t parameter_count(const torch::nn::Module& module);

/// libtorch's intra-op threads = `threads`, and the BLAS under it (OpenBLAS, found at run time) on
/// `blas_threads`: each BLAS call here is small, and OpenBLAS's own threads (one per core by default),
/// spinning beside libtorch's, made a training step and a forward pass slower (docs/BENCHMARKS.md).
/// Returns whether a BLAS thread control was found.
bool set_compute_threads(int threads, int blas_threads = 1);

// ---------------------------------------------------------------------------------------------------
// Static-graph DGCNN

/// Indices (B, N, k, int64) of each point's k nearest points of the same cloud (B, N, 3), nearest first,
/// the point itself included (distance 0). Built once per cloud: the graph is static. Requires k <= N.
torch::Tensor knn_graph(const torch::Tensor& points, int64_t k);

/// DGCNN edge features (B, 2C, N, k) of features (B, N, C) on a graph (B, N, k): [x_j - x_i, x_i] for
/// each point i and neighbour j.
torch::Tensor edge_features(const torch::Tensor& features, const torch::Tensor& graph);

/// Five (or any number of) 1x1 Conv2d + BatchNorm2d + LeakyReLU(0.2) layers, each on the previous one's
/// (B, C, N, k) output, the maximum over the k neighbours taken after each.
class EdgeConvStackImpl : public torch::nn::Module {
 public:
  EdgeConvStackImpl(int64_t in_features, const std::vector<int64_t>& channels);
  /// features (B, N, C_in), graph (B, N, k) -> the maxima concatenated (B, sum(channels), N). The first
  /// convolution is applied split (per-point projections, then gathered): no (B, 2 C_in, N, k) tensor.
  torch::Tensor forward(const torch::Tensor& features, const torch::Tensor& graph);
  /// The reference: the first convolution on edge_features(features, graph). Same result; for tests.
  torch::Tensor forward_edge_features(const torch::Tensor& features, const torch::Tensor& graph);
  int64_t output_channels() const { return output_channels_; }
  int64_t last_channels() const { return last_channels_; }

 private:
  std::vector<torch::nn::Sequential> layers_;
  int64_t output_channels_ = 0;
  int64_t last_channels_ = 0;
};
TORCH_MODULE(EdgeConvStack);

/// The paper's point cloud encoder: static kNN graph, edge features of the coordinates through the edge
/// convolutions, the five maxima plus the global mean (over points) of the last one concatenated
/// (64+64+128+256+512 + 512 = 1536 at paper sizes), projected to E by a 1x1 convolution.
class DgcnnEncoderImpl : public torch::nn::Module {
 public:
  explicit DgcnnEncoderImpl(const DroNetConfig& config);
  /// points (B, N, 3) -> per-point embeddings (B, N, E).
  torch::Tensor forward(const torch::Tensor& points);

 private:
  int64_t neighbours_;
  EdgeConvStack edge_convs_{nullptr};
  torch::nn::Conv1d projection_{nullptr};
};
TORCH_MODULE(DgcnnEncoder);

// ---------------------------------------------------------------------------------------------------
// Cross attention

/// One pre-norm transformer block: x + MultiHead(LN(x), LN(context)), then + FeedForward(LN(.)), with a
/// ReLU feed-forward. Used once per side: robot attends to object, object to robot.
class CrossAttentionBlockImpl : public torch::nn::Module {
 public:
  CrossAttentionBlockImpl(int64_t embedding, int64_t heads, int64_t feedforward);
  /// query (B, N_q, E), context (B, N_c, E) -> (B, N_q, E).
  torch::Tensor forward(const torch::Tensor& query, const torch::Tensor& context);
  /// The multi-head attention alone (no norms, no residual): softmax(Q K^T / sqrt(E / heads)) V per head,
  /// heads concatenated and projected. query (B, N_q, E), context (B, N_c, E) -> (B, N_q, E).
  torch::Tensor attend(const torch::Tensor& query, const torch::Tensor& context);

  torch::nn::Linear query_projection{nullptr}, key_projection{nullptr}, value_projection{nullptr},
      output_projection{nullptr};

 private:
  int64_t heads_;
  torch::nn::LayerNorm query_norm_{nullptr}, context_norm_{nullptr}, feedforward_norm_{nullptr};
  torch::nn::Sequential feedforward_{nullptr};
};
TORCH_MODULE(CrossAttentionBlock);

// ---------------------------------------------------------------------------------------------------
// CVAE

struct LatentGaussian {
  torch::Tensor mu;      ///< (B, L)
  torch::Tensor logvar;  ///< (B, L): log of the variance
};

/// The CVAE's posterior encoder: a static-graph edge-convolution stack over the grasp's joint cloud (the
/// target robot cloud followed by the object cloud, (B, N_R + N_O, 3)) whose per-point features are the
/// coordinates and the attended embeddings; the maxima projected to E, max- and mean-pooled over points
/// (2 E), then an MLP to mu and logvar.
class CvaeEncoderImpl : public torch::nn::Module {
 public:
  explicit CvaeEncoderImpl(const DroNetConfig& config);
  /// target_robot (B, N_R, 3), object (B, N_O, 3), robot_embedding (B, N_R, E), object_embedding
  /// (B, N_O, E) -> mu, logvar (B, L).
  LatentGaussian forward(const torch::Tensor& target_robot, const torch::Tensor& object,
                         const torch::Tensor& robot_embedding, const torch::Tensor& object_embedding);

 private:
  int64_t neighbours_;
  EdgeConvStack edge_convs_{nullptr};
  torch::nn::Sequential point_projection_{nullptr};
  torch::nn::Sequential pooled_mlp_{nullptr};
  torch::nn::Linear mu_head_{nullptr}, logvar_head_{nullptr};
};
TORCH_MODULE(CvaeEncoder);

/// z = mu + exp(logvar / 2) * eps, eps ~ N(0, I) from torch's global generator (torch::manual_seed).
torch::Tensor reparameterise(const torch::Tensor& mu, const torch::Tensor& logvar);

/// z ~ N(0, I), (batch, latent) float32 on `device`, drawn on the CPU from a generator seeded with `seed`:
/// the same seed gives the same z on every device.
torch::Tensor sample_prior_latent(int64_t batch, int64_t latent, uint64_t seed, const torch::Device& device);

// ---------------------------------------------------------------------------------------------------
// Distance kernel

/// The four per-point projections of the kernel's first layer W = [W_a, W_b] (each (B, N, H_1), no bias):
/// a_first = W_a Phi_a, a_second = W_b Phi_a, b_first = W_a Phi_b, b_second = W_b Phi_b.
struct KernelProjections {
  torch::Tensor a_first, a_second, b_first, b_second;
};

/// K(Phi_a, Phi_b) = softplus((MLP([Phi_a, Phi_b]) + MLP([Phi_b, Phi_a])) / 2): symmetric, > 0. The MLP is
/// Linear(2 P, H_1), ReLU, ..., Linear(H_last, 1). Its first layer is applied split: W [Phi_a; Phi_b] =
/// W_a Phi_a + W_b Phi_b, so each point is projected once and pairs only add (B, N_a, 1, H_1) +
/// (B, 1, N_b, H_1): a 512 x 512 matrix costs 2 x 512 x 512 x H_1 additions there instead of the
/// 2 x 512 x 512 x 2 P x H_1 multiply-adds of concatenating each pair.
class DistanceKernelImpl : public torch::nn::Module {
 public:
  DistanceKernelImpl(int64_t phi_size, const std::vector<int64_t>& hidden);
  /// phi_a (B, N_a, P), phi_b (B, N_b, P) -> the per-point projections (for pairwise, any tiles of them).
  KernelProjections project(const torch::Tensor& phi_a, const torch::Tensor& phi_b);
  /// K on every pair of the given projections (rows of a_*, columns of b_*) -> (B, n_a, n_b).
  torch::Tensor pairwise(const KernelProjections& projections);
  /// pairwise(project(phi_a, phi_b)): (B, N_a, N_b) in one piece.
  torch::Tensor forward(const torch::Tensor& phi_a, const torch::Tensor& phi_b);
  /// The reference: each pair concatenated, then the whole MLP. Same result, (B, N_a, N_b, 2 P) memory;
  /// for tests.
  torch::Tensor forward_concatenated(const torch::Tensor& phi_a, const torch::Tensor& phi_b);

  torch::nn::Linear first_layer{nullptr};  ///< (2 P -> H_1): columns [0, P) are W_a, [P, 2 P) W_b

 private:
  int64_t phi_size_;
  torch::nn::Sequential rest_{nullptr};  ///< ReLU, Linear, ..., Linear(H_last, 1)
};
TORCH_MODULE(DistanceKernel);

/// D(R,O) (B, N_R, N_O) = kernel on every (robot, object) pair, in blocks x blocks tiles (robot rows x
/// object columns; the last tile of a side smaller when blocks does not divide N): at most one tile's
/// (B, ceil(N_R / blocks), ceil(N_O / blocks), H_1) pair activations at a time when run without grad.
/// The per-point projections are made once for the whole clouds. Equals kernel->forward up to rounding.
torch::Tensor dro_matrix(DistanceKernel& kernel, const torch::Tensor& phi_robot,
                         const torch::Tensor& phi_object, int64_t blocks);

// ---------------------------------------------------------------------------------------------------
// The network

struct DroNetOutput {
  torch::Tensor matrix;  ///< D(R,O) (B, N_R, N_O), >= 0
  torch::Tensor latent;  ///< z (B, L)
  torch::Tensor mu;      ///< (B, L) with a target robot cloud; undefined without
  torch::Tensor logvar;  ///< (B, L) with a target robot cloud; undefined without
};

class DroNetImpl : public torch::nn::Module {
 public:
  /// Calls config.validate(). Parameters are drawn from torch's global generator: torch::manual_seed
  /// before construction makes them reproducible.
  explicit DroNetImpl(const DroNetConfig& config);

  /// robot (B, N_R, 3): the hand's cloud at any pose (centred here when config.center_robot); object
  /// (B, N_O, 3); target_robot (B, N_R, 3) the grasp's robot cloud in the object frame, or an undefined
  /// tensor. With a target (training) z comes from the CVAE posterior (reparameterise, global generator);
  /// without, z ~ N(0, I) from sample_prior_latent(latent_seed). Throws InputError on wrong shapes or
  /// clouds smaller than k.
  DroNetOutput forward(const torch::Tensor& robot, const torch::Tensor& object,
                       const torch::Tensor& target_robot = {}, uint64_t latent_seed = 0);

  const DroNetConfig& config() const { return config_; }

  DgcnnEncoder robot_encoder{nullptr}, object_encoder{nullptr};
  CrossAttentionBlock robot_attention{nullptr}, object_attention{nullptr};
  CvaeEncoder cvae_encoder{nullptr};
  DistanceKernel kernel{nullptr};

 private:
  DroNetConfig config_;
};
TORCH_MODULE(DroNet);

/// One matrix (N_R, N_O) of any float dtype and device -> N_R x N_O float64 (row = robot point).
Eigen::MatrixXd to_eigen_matrix(const torch::Tensor& matrix);

}  // namespace dexsynth::learning
