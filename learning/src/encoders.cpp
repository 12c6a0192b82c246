#include <cmath>
#include <string>

#include <ATen/CPUGeneratorImpl.h>

#include "dexsynth/core/error.h"
#include "dexsynth/learning/dro_net.h"

namespace dexsynth::learning {

namespace nn = torch::nn;

namespace {

void require_cloud(const torch::Tensor& points, const std::string& where) {
  require_input(points.defined() && points.dim() == 3 && points.size(2) == 3,
                where + ": a (B, N, 3) point cloud is needed");
}

// 1x1 convolution + BatchNorm + LeakyReLU(0.2); the convolution has no bias, BatchNorm's shift replaces it.
nn::Sequential conv_bn_leaky_2d(int64_t in, int64_t out) {
  return nn::Sequential(nn::Conv2d(nn::Conv2dOptions(in, out, 1).bias(false)), nn::BatchNorm2d(out),
                        nn::LeakyReLU(nn::LeakyReLUOptions().negative_slope(0.2)));
}

}  // namespace

torch::Tensor knn_graph(const torch::Tensor& points, int64_t k) {
  require_cloud(points, "knn_graph");
  require_input(
      k >= 1 && k <= points.size(1),
      "knn_graph: k = " + std::to_string(k) + " must be in [1, N = " + std::to_string(points.size(1)) + "]");
  torch::NoGradGuard no_grad;
  // Squared distances (B, N, N) from coordinate differences, not |x|^2 - 2 x.y + |y|^2, whose cancellation
  // can reorder close neighbours.
  const torch::Tensor squared = (points.unsqueeze(2) - points.unsqueeze(1)).pow(2).sum(-1);
  return std::get<1>(squared.topk(k, /*dim=*/-1, /*largest=*/false, /*sorted=*/true));
}

namespace {
// (B, N, C) features of each point's neighbours on a graph (B, N, k) -> (B, N, k, C): x_j.
torch::Tensor gather_neighbours(const torch::Tensor& features, const torch::Tensor& graph) {
  const int64_t batch = features.size(0), points = features.size(1), channels = features.size(2);
  // Neighbour j of point i of sample b is row b * N + j of the flattened (B N, C) features.
  const torch::Tensor offsets = torch::arange(batch, graph.options()).view({batch, 1, 1}) * points;
  return features.reshape({batch * points, channels})
      .index_select(0, (graph + offsets).reshape({-1}))
      .view({batch, points, graph.size(2), channels});
}
}  // namespace

torch::Tensor edge_features(const torch::Tensor& features, const torch::Tensor& graph) {
  const torch::Tensor neighbours = gather_neighbours(features, graph);        // (B, N, k, C): x_j
  const torch::Tensor centres = features.unsqueeze(2).expand_as(neighbours);  // x_i
  return torch::cat({neighbours - centres, centres}, -1).permute({0, 3, 1, 2}).contiguous();  // (B, 2C, N, k)
}

EdgeConvStackImpl::EdgeConvStackImpl(int64_t in_features, const std::vector<int64_t>& channels) {
  int64_t in = 2 * in_features;
  for (size_t i = 0; i < channels.size(); ++i) {
    layers_.push_back(
        register_module("edge_conv" + std::to_string(i + 1), conv_bn_leaky_2d(in, channels[i])));
    in = channels[i];
    output_channels_ += channels[i];
  }
  last_channels_ = channels.back();
}

torch::Tensor EdgeConvStackImpl::forward(const torch::Tensor& features, const torch::Tensor& graph) {
  // The first convolution split: W [x_j - x_i; x_i] = W_d x_j + (W_c - W_d) x_i with W = [W_d | W_c], so
  // each point is projected once and the projections gathered: k times fewer multiply-adds than convolving
  // the (B, 2C, N, k) edge features, which are never built (the CVAE's have 2 (3 + E) channels).
  const int64_t channels = features.size(2);
  const torch::Tensor weight =
      (*layers_.front())[0]->as<torch::nn::Conv2dImpl>()->weight.flatten(1);  // (C_1, 2C)
  const torch::Tensor w_difference = weight.narrow(1, 0, channels);
  const torch::Tensor w_centre = weight.narrow(1, channels, channels);
  const torch::Tensor neighbour_part = gather_neighbours(torch::matmul(features, w_difference.t()), graph);
  const torch::Tensor centre_part = torch::matmul(features, (w_centre - w_difference).t()).unsqueeze(2);
  torch::Tensor x = (neighbour_part + centre_part).permute({0, 3, 1, 2}).contiguous();  // (B, C_1, N, k)
  std::vector<torch::Tensor> maxima;                                                    // each (B, C_l, N)
  for (size_t l = 0; l < layers_.size(); ++l) {
    // Layer 1's convolution is done above; its BatchNorm and LeakyReLU, and every later layer, here.
    if (l == 0) {
      x = (*layers_[0])[1]->as<torch::nn::BatchNorm2dImpl>()->forward(x);
      x = torch::leaky_relu(x, 0.2);
    } else {
      x = layers_[l]->forward(x);
    }
    maxima.push_back(std::get<0>(x.max(/*dim=*/-1)));
  }
  return torch::cat(maxima, 1);
}

torch::Tensor EdgeConvStackImpl::forward_edge_features(const torch::Tensor& features,
                                                       const torch::Tensor& graph) {
  torch::Tensor x = edge_features(features, graph);  // (B, 2C, N, k)
  std::vector<torch::Tensor> maxima;
  for (auto& layer : layers_) {
    x = layer->forward(x);
    maxima.push_back(std::get<0>(x.max(/*dim=*/-1)));
  }
  return torch::cat(maxima, 1);
}

DgcnnEncoderImpl::DgcnnEncoderImpl(const DroNetConfig& config) : neighbours_(config.neighbours) {
  edge_convs_ = register_module("edge_convs", EdgeConvStack(3, config.edge_channels));
  const int64_t concatenated = edge_convs_->output_channels() + edge_convs_->last_channels();
  projection_ =
      register_module("projection", nn::Conv1d(nn::Conv1dOptions(concatenated, config.embedding, 1)));
}

torch::Tensor DgcnnEncoderImpl::forward(const torch::Tensor& points) {
  require_cloud(points, "DgcnnEncoder");
  const torch::Tensor graph = knn_graph(points, neighbours_);
  const torch::Tensor maxima = edge_convs_->forward(points, graph);  // (B, sum C, N)
  const int64_t last = edge_convs_->last_channels();
  // The global feature: the last convolution's maxima averaged over the points, one per cloud.
  const torch::Tensor global = maxima.narrow(1, maxima.size(1) - last, last).mean(-1, /*keepdim=*/true);
  const torch::Tensor all = torch::cat({maxima, global.expand({-1, -1, maxima.size(2)})}, 1);
  return projection_->forward(all).transpose(1, 2);  // (B, N, E)
}

CrossAttentionBlockImpl::CrossAttentionBlockImpl(int64_t embedding, int64_t heads, int64_t feedforward)
    : heads_(heads) {
  query_projection = register_module("query_projection", nn::Linear(embedding, embedding));
  key_projection = register_module("key_projection", nn::Linear(embedding, embedding));
  value_projection = register_module("value_projection", nn::Linear(embedding, embedding));
  output_projection = register_module("output_projection", nn::Linear(embedding, embedding));
  query_norm_ = register_module("query_norm", nn::LayerNorm(nn::LayerNormOptions({embedding})));
  context_norm_ = register_module("context_norm", nn::LayerNorm(nn::LayerNormOptions({embedding})));
  feedforward_norm_ = register_module("feedforward_norm", nn::LayerNorm(nn::LayerNormOptions({embedding})));
  feedforward_ = register_module("feedforward", nn::Sequential(nn::Linear(embedding, feedforward), nn::ReLU(),
                                                               nn::Linear(feedforward, embedding)));
}

torch::Tensor CrossAttentionBlockImpl::attend(const torch::Tensor& query, const torch::Tensor& context) {
  const int64_t batch = query.size(0), embedding = query.size(2), head_size = embedding / heads_;
  // (B, N, E) -> (B, heads, N, E / heads)
  const auto split_heads = [&](const torch::Tensor& x) {
    return x.view({batch, x.size(1), heads_, head_size}).transpose(1, 2);
  };
  const torch::Tensor q = split_heads(query_projection->forward(query));
  const torch::Tensor k = split_heads(key_projection->forward(context));
  const torch::Tensor v = split_heads(value_projection->forward(context));
  const torch::Tensor weights =
      torch::softmax(torch::matmul(q, k.transpose(-2, -1)) / std::sqrt(static_cast<double>(head_size)), -1);
  const torch::Tensor heads = torch::matmul(weights, v);  // (B, heads, N_q, E / heads)
  return output_projection->forward(heads.transpose(1, 2).reshape({batch, query.size(1), embedding}));
}

torch::Tensor CrossAttentionBlockImpl::forward(const torch::Tensor& query, const torch::Tensor& context) {
  const torch::Tensor attended = query + attend(query_norm_->forward(query), context_norm_->forward(context));
  return attended + feedforward_->forward(feedforward_norm_->forward(attended));
}

CvaeEncoderImpl::CvaeEncoderImpl(const DroNetConfig& config) : neighbours_(config.neighbours) {
  const int64_t embedding = config.embedding;
  edge_convs_ = register_module("edge_convs", EdgeConvStack(3 + embedding, config.edge_channels));
  point_projection_ = register_module(
      "point_projection",
      nn::Sequential(nn::Conv1d(nn::Conv1dOptions(edge_convs_->output_channels(), embedding, 1).bias(false)),
                     nn::BatchNorm1d(embedding), nn::LeakyReLU(nn::LeakyReLUOptions().negative_slope(0.2))));
  // No BatchNorm on pooled (B, .) features: a batch of one grasp must train too.
  pooled_mlp_ = register_module("pooled_mlp",
                                nn::Sequential(nn::Linear(2 * embedding, config.cvae_hidden),
                                               nn::LeakyReLU(nn::LeakyReLUOptions().negative_slope(0.2)),
                                               nn::Linear(config.cvae_hidden, config.cvae_hidden),
                                               nn::LeakyReLU(nn::LeakyReLUOptions().negative_slope(0.2))));
  mu_head_ = register_module("mu_head", nn::Linear(config.cvae_hidden, config.latent));
  logvar_head_ = register_module("logvar_head", nn::Linear(config.cvae_hidden, config.latent));
}

LatentGaussian CvaeEncoderImpl::forward(const torch::Tensor& target_robot, const torch::Tensor& object,
                                        const torch::Tensor& robot_embedding,
                                        const torch::Tensor& object_embedding) {
  const torch::Tensor points = torch::cat({target_robot, object}, 1);                   // (B, N_R + N_O, 3)
  const torch::Tensor embeddings = torch::cat({robot_embedding, object_embedding}, 1);  // (B, N_R + N_O, E)
  const torch::Tensor graph = knn_graph(points, neighbours_);
  const torch::Tensor per_point = point_projection_->forward(
      edge_convs_->forward(torch::cat({points, embeddings}, -1), graph));  // (B, E, N)
  const torch::Tensor pooled =
      torch::cat({std::get<0>(per_point.max(-1)), per_point.mean(-1)}, 1);  // (B, 2E)
  const torch::Tensor hidden = pooled_mlp_->forward(pooled);
  return {mu_head_->forward(hidden), logvar_head_->forward(hidden)};
}

torch::Tensor reparameterise(const torch::Tensor& mu, const torch::Tensor& logvar) {
  return mu + torch::exp(0.5 * logvar) * torch::randn_like(mu);
}

torch::Tensor sample_prior_latent(int64_t batch, int64_t latent, uint64_t seed, const torch::Device& device) {
  const at::Generator generator = at::detail::createCPUGenerator(seed);
  return torch::randn({batch, latent}, generator, torch::TensorOptions().dtype(torch::kFloat32)).to(device);
}

}  // namespace dexsynth::learning
