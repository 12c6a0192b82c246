// The learned D(R,O) network (learning/): each piece against an independent computation on tiny clouds.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "dexsynth/core/error.h"
#include "dexsynth/learning/dro_net.h"

namespace dexsynth::learning {
namespace {

// The small configuration on 64-point clouds: a few milliseconds a forward pass.
constexpr int64_t kPoints = 64;

torch::Tensor random_cloud(int64_t batch, int64_t points, uint64_t seed) {
  torch::manual_seed(seed);
  return torch::rand({batch, points, 3}) * 0.2 - 0.1;  // a 20 cm cube, like a hand or an object
}

double max_abs_difference(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<double>();
}

// Sum over an edge-convolution stack of conv weights (no bias) and BatchNorm weight + bias.
int64_t edge_stack_parameters(int64_t in_features, const std::vector<int64_t>& channels) {
  int64_t count = 0, in = 2 * in_features;
  for (int64_t out : channels) {
    count += in * out + 2 * out;
    in = out;
  }
  return count;
}

// The architecture's parameter count written out layer by layer from the configuration.
int64_t expected_parameters(const DroNetConfig& c) {
  const int64_t e = c.embedding, f = c.feedforward, h = c.cvae_hidden, l = c.latent, p = e + l;
  int64_t channel_sum = 0;
  for (int64_t channels : c.edge_channels) channel_sum += channels;
  const int64_t encoder =
      edge_stack_parameters(3, c.edge_channels) + (channel_sum + c.edge_channels.back()) * e + e;
  const int64_t attention = 4 * (e * e + e) + 3 * 2 * e + (e * f + f) + (f * e + e);
  const int64_t cvae = edge_stack_parameters(3 + e, c.edge_channels) + channel_sum * e + 2 * e +
                       (2 * e * h + h) + (h * h + h) + 2 * (h * l + l);
  int64_t kernel = 2 * p * c.kernel_hidden.front() + c.kernel_hidden.front();
  for (size_t i = 0; i < c.kernel_hidden.size(); ++i) {
    const int64_t out = i + 1 < c.kernel_hidden.size() ? c.kernel_hidden[i + 1] : 1;
    kernel += c.kernel_hidden[i] * out + out;
  }
  return 2 * encoder + 2 * attention + cvae + kernel;
}

TEST(DroNetConfig, PaperAndSmallAreValidAndBadFieldsThrow) {
  EXPECT_NO_THROW(DroNetConfig::paper().validate());
  EXPECT_NO_THROW(DroNetConfig::small().validate());
  EXPECT_EQ(DroNetConfig::paper().embedding, 512);
  EXPECT_EQ(DroNetConfig::paper().neighbours, 32);

  DroNetConfig heads = DroNetConfig::small();
  heads.heads = 3;  // 128 % 3 != 0
  EXPECT_THROW(heads.validate(), InputError);
  DroNetConfig channels = DroNetConfig::small();
  channels.edge_channels = {32, 32, 64, 128};
  EXPECT_THROW(channels.validate(), InputError);
  DroNetConfig neighbours = DroNetConfig::small();
  neighbours.neighbours = neighbours.points + 1;
  EXPECT_THROW(neighbours.validate(), InputError);
  DroNetConfig kernel = DroNetConfig::small();
  kernel.kernel_hidden = {};
  EXPECT_THROW(kernel.validate(), InputError);
  EXPECT_THROW(DroNet{kernel}, InputError);
}

TEST(DroNetConfig, ParameterCountsMatchTheArchitecture) {
  for (const auto& [name, config] :
       {std::pair{"paper", DroNetConfig::paper()}, {"small", DroNetConfig::small()}}) {
    DroNet net(config);
    const int64_t counted = parameter_count(*net);
    EXPECT_EQ(counted, expected_parameters(config)) << name;
    std::cout << name << " configuration: " << counted << " parameters\n";
  }
}

TEST(KnnGraph, MatchesBruteForce) {
  const int64_t batch = 2, k = 16;
  const torch::Tensor cloud = random_cloud(batch, kPoints, 1);
  const torch::Tensor graph = knn_graph(cloud, k);
  ASSERT_EQ(graph.sizes(), (std::vector<int64_t>{batch, kPoints, k}));
  const torch::Tensor cloud_double = cloud.to(torch::kFloat64);
  const auto points = cloud_double.accessor<double, 3>();
  const auto neighbours = graph.accessor<int64_t, 3>();
  for (int64_t b = 0; b < batch; ++b) {
    for (int64_t i = 0; i < kPoints; ++i) {
      std::vector<double> distances(kPoints);
      for (int64_t j = 0; j < kPoints; ++j) {
        double squared = 0;
        for (int c = 0; c < 3; ++c) squared += std::pow(points[b][i][c] - points[b][j][c], 2);
        distances[j] = std::sqrt(squared);
      }
      std::vector<double> sorted = distances;
      std::sort(sorted.begin(), sorted.end());
      std::set<int64_t> distinct;
      for (int64_t n = 0; n < k; ++n) {
        const int64_t j = neighbours[b][i][n];
        ASSERT_GE(j, 0);
        ASSERT_LT(j, kPoints);
        distinct.insert(j);
        // The n-th neighbour is at the n-th smallest distance (ties would allow either index).
        EXPECT_NEAR(distances[j], sorted[n], 1e-6) << "b " << b << " i " << i << " n " << n;
      }
      EXPECT_EQ(distinct.size(), static_cast<size_t>(k));
      EXPECT_EQ(neighbours[b][i][0], i);  // the point itself, at distance 0
    }
  }
  EXPECT_THROW(knn_graph(cloud, kPoints + 1), InputError);
}

TEST(EdgeFeatures, AreNeighbourMinusCentreThenCentre) {
  const int64_t batch = 2, points = 10, channels = 5, k = 4;
  torch::manual_seed(2);
  const torch::Tensor features = torch::randn({batch, points, channels});
  const torch::Tensor graph = torch::randint(0, points, {batch, points, k}, torch::kInt64);  // any graph
  const torch::Tensor edges = edge_features(features, graph);
  ASSERT_EQ(edges.sizes(), (std::vector<int64_t>{batch, 2 * channels, points, k}));
  const auto x = features.accessor<float, 3>();
  const auto g = graph.accessor<int64_t, 3>();
  const auto e = edges.accessor<float, 4>();
  for (int64_t b = 0; b < batch; ++b)
    for (int64_t i = 0; i < points; ++i)
      for (int64_t n = 0; n < k; ++n)
        for (int64_t c = 0; c < channels; ++c) {
          EXPECT_FLOAT_EQ(e[b][c][i][n], x[b][g[b][i][n]][c] - x[b][i][c]);
          EXPECT_FLOAT_EQ(e[b][channels + c][i][n], x[b][i][c]);
        }
}

TEST(EdgeConvStack, SplitFirstConvolutionEqualsConvolvingEdgeFeatures) {
  torch::manual_seed(23);
  const int64_t channels = 7;  // any per-point features, as the CVAE's coordinates + embeddings
  EdgeConvStack stack(channels, std::vector<int64_t>{16, 16, 32, 32, 48});
  const torch::Tensor features = torch::randn({2, 30, channels}, torch::requires_grad());
  const torch::Tensor graph = knn_graph(random_cloud(2, 30, 24), 8);
  for (bool training : {true, false}) {
    stack->train(training);
    const torch::Tensor split = stack->forward(features, graph);
    const torch::Tensor reference = stack->forward_edge_features(features, graph);
    ASSERT_EQ(split.sizes(), (std::vector<int64_t>{2, 16 + 16 + 32 + 32 + 48, 30}));
    EXPECT_LT(max_abs_difference(split, reference), 1e-5) << "training " << training;
    // And the same gradients, for the features and the first convolution.
    const torch::Tensor weights = torch::randn_like(split);
    const auto gradients = [&](const torch::Tensor& out) {
      return torch::autograd::grad({(out * weights).sum()}, {features, stack->parameters().front()});
    };
    const auto split_gradients = gradients(split), reference_gradients = gradients(reference);
    for (size_t i = 0; i < split_gradients.size(); ++i)
      EXPECT_LT(max_abs_difference(split_gradients[i], reference_gradients[i]),
                1e-5 * std::max(1.0, reference_gradients[i].abs().max().item<double>()))  // float32 sums
          << i;
  }
}

TEST(DgcnnEncoder, GivesPerPointEmbeddingsThatFollowAPermutation) {
  torch::manual_seed(3);
  const DroNetConfig config = DroNetConfig::small();
  DgcnnEncoder encoder(config);
  encoder->eval();  // BatchNorm on running statistics: each cloud is encoded on its own
  const torch::Tensor cloud = random_cloud(2, kPoints, 4);
  const torch::Tensor embedding = encoder->forward(cloud);
  ASSERT_EQ(embedding.sizes(), (std::vector<int64_t>{2, kPoints, config.embedding}));
  // The graph, the maxima and the global mean do not depend on the points' order.
  const torch::Tensor order = torch::randperm(kPoints, torch::kInt64);
  const torch::Tensor permuted = encoder->forward(cloud.index_select(1, order));
  EXPECT_LT(max_abs_difference(permuted, embedding.index_select(1, order)), 1e-5);
}

TEST(DgcnnEncoder, EqualsTheArchitectureWrittenOutFromItsWeights) {
  torch::manual_seed(21);
  DroNetConfig config = DroNetConfig::small();
  config.edge_channels = {8, 8, 16, 16, 24};
  config.embedding = 20;
  DgcnnEncoder encoder(config);
  encoder->eval();
  auto parameters = encoder->named_parameters();
  auto buffers = encoder->named_buffers();
  {
    torch::NoGradGuard no_grad;  // BatchNorm statistics away from (0, 1), so that eval mode is not a no-op
    for (auto& item : buffers) {
      if (item.key().find("running_mean") != std::string::npos) item.value().normal_(0.0, 0.5);
      if (item.key().find("running_var") != std::string::npos) item.value().uniform_(0.5, 2.0);
    }
    for (auto& item : parameters)
      if (item.key().find(".1.") != std::string::npos) item.value().normal_(0.5, 0.3);  // BatchNorm affine
  }
  const int64_t points = 40, k = config.neighbours;
  const torch::Tensor cloud = random_cloud(1, points, 22)[0];  // (N, 3)

  // Written out on one cloud: neighbours by sorting distances, each layer a matrix product on every edge.
  const torch::Tensor order = std::get<1>(torch::cdist(cloud, cloud).sort(-1));  // (N, N)
  std::vector<torch::Tensor> edges;                                              // each (k, 6)
  for (int64_t i = 0; i < points; ++i) {
    const torch::Tensor neighbours = cloud.index_select(0, order[i].narrow(0, 0, k));
    edges.push_back(torch::cat({neighbours - cloud[i], cloud[i].expand({k, 3})}, 1));
  }
  torch::Tensor x = torch::stack(edges);  // (N, k, C)
  std::vector<torch::Tensor> maxima;      // each (N, C_l)
  for (int layer = 1; layer <= 5; ++layer) {
    const std::string prefix = "edge_convs.edge_conv" + std::to_string(layer);
    const torch::Tensor weight = parameters[prefix + ".0.weight"].flatten(1);  // (C_out, C_in)
    const torch::Tensor normalised = (torch::matmul(x, weight.t()) - buffers[prefix + ".1.running_mean"]) /
                                     torch::sqrt(buffers[prefix + ".1.running_var"] + 1e-5);
    const torch::Tensor y = normalised * parameters[prefix + ".1.weight"] + parameters[prefix + ".1.bias"];
    x = torch::where(y > 0, y, 0.2 * y);
    maxima.push_back(std::get<0>(x.max(1)));
  }
  const torch::Tensor global = maxima.back().mean(0).expand({points, config.edge_channels.back()});
  maxima.push_back(global);
  const torch::Tensor expected =
      torch::matmul(torch::cat(maxima, 1), parameters["projection.weight"].flatten(1).t()) +
      parameters["projection.bias"];  // (N, E)

  const torch::Tensor embedding = encoder->forward(cloud.unsqueeze(0))[0];
  ASSERT_EQ(embedding.sizes(), expected.sizes());
  EXPECT_LT(max_abs_difference(embedding, expected), 1e-4);
}

TEST(CrossAttentionBlock, AttentionEqualsTorchMultiheadAttention) {
  const int64_t embedding = 32, heads = 4;
  torch::manual_seed(5);
  CrossAttentionBlock block(embedding, heads, 64);
  torch::nn::MultiheadAttention reference(torch::nn::MultiheadAttentionOptions(embedding, heads));
  {
    torch::NoGradGuard no_grad;
    reference->in_proj_weight.narrow(0, 0, embedding).copy_(block->query_projection->weight);
    reference->in_proj_weight.narrow(0, embedding, embedding).copy_(block->key_projection->weight);
    reference->in_proj_weight.narrow(0, 2 * embedding, embedding).copy_(block->value_projection->weight);
    reference->in_proj_bias.narrow(0, 0, embedding).copy_(block->query_projection->bias);
    reference->in_proj_bias.narrow(0, embedding, embedding).copy_(block->key_projection->bias);
    reference->in_proj_bias.narrow(0, 2 * embedding, embedding).copy_(block->value_projection->bias);
    reference->out_proj->weight.copy_(block->output_projection->weight);
    reference->out_proj->bias.copy_(block->output_projection->bias);
  }
  const torch::Tensor query = torch::randn({2, 7, embedding});    // (B, N_q, E)
  const torch::Tensor context = torch::randn({2, 9, embedding});  // (B, N_c, E)
  const torch::Tensor ours = block->attend(query, context);
  // torch's module takes (N, B, E).
  const torch::Tensor theirs =
      std::get<0>(reference->forward(query.transpose(0, 1), context.transpose(0, 1), context.transpose(0, 1)))
          .transpose(0, 1);
  EXPECT_LT(max_abs_difference(ours, theirs), 1e-5);
  const torch::Tensor out = block->forward(query, context);
  EXPECT_EQ(out.sizes(), query.sizes());
}

TEST(DistanceKernel, IsSymmetricAndPositive) {
  torch::manual_seed(6);
  const int64_t phi = 24;
  DistanceKernel kernel(phi, std::vector<int64_t>{16, 8});
  const torch::Tensor x = torch::randn({2, 11, phi}) * 3;  // (B, N_a, P)
  const torch::Tensor y = torch::randn({2, 13, phi}) * 3;  // (B, N_b, P)
  const torch::Tensor xy = kernel->forward(x, y);
  const torch::Tensor yx = kernel->forward(y, x);
  ASSERT_EQ(xy.sizes(), (std::vector<int64_t>{2, 11, 13}));
  EXPECT_LT(max_abs_difference(xy, yx.transpose(1, 2)), 1e-6);
  EXPECT_TRUE(torch::isfinite(xy).all().item<bool>());
  EXPECT_GT(xy.min().item<double>(), 0.0);
  // Symmetric by the average, not by accident: one order alone is not.
  const torch::Tensor one_order = kernel->first_layer->forward(torch::cat({x[0][0], y[0][0]}));
  const torch::Tensor other_order = kernel->first_layer->forward(torch::cat({y[0][0], x[0][0]}));
  EXPECT_GT(max_abs_difference(one_order, other_order), 1e-3);
}

TEST(DistanceKernel, SplitFirstLayerEqualsConcatenatedLayer) {
  torch::manual_seed(7);
  const int64_t phi = 40;
  DistanceKernel kernel(phi, std::vector<int64_t>{32, 16});
  const torch::Tensor x = torch::randn({2, 17, phi});
  const torch::Tensor y = torch::randn({2, 19, phi});
  EXPECT_LT(max_abs_difference(kernel->forward(x, y), kernel->forward_concatenated(x, y)), 1e-5);
}

TEST(DroMatrix, BlockedEqualsUnblocked) {
  torch::manual_seed(8);
  const int64_t phi = 40;
  DistanceKernel kernel(phi, std::vector<int64_t>{32, 16});
  for (const auto& [rows, cols] : {std::pair<int64_t, int64_t>{64, 64}, {50, 37}}) {
    const torch::Tensor robot = torch::randn({2, rows, phi});
    const torch::Tensor object = torch::randn({2, cols, phi});
    const torch::Tensor whole = kernel->forward(robot, object);
    for (int64_t blocks : {1, 3, 4, 100}) {
      const torch::Tensor blocked = dro_matrix(kernel, robot, object, blocks);
      ASSERT_EQ(blocked.sizes(), whole.sizes()) << blocks;
      EXPECT_LT(max_abs_difference(blocked, whole), 1e-5) << rows << " x " << cols << ", blocks " << blocks;
    }
  }
  EXPECT_THROW(dro_matrix(kernel, torch::randn({1, 4, phi}), torch::randn({1, 4, phi}), 0), InputError);
}

TEST(DroNet, OutputShapesWithAndWithoutTarget) {
  torch::manual_seed(9);
  const DroNetConfig config = DroNetConfig::small();
  DroNet net(config);
  net->eval();
  const torch::Tensor robot = random_cloud(2, kPoints, 10);
  const torch::Tensor object = random_cloud(2, kPoints - 16, 11);  // N_O != N_R
  const DroNetOutput inference = net->forward(robot, object);
  EXPECT_EQ(inference.matrix.sizes(), (std::vector<int64_t>{2, kPoints, kPoints - 16}));
  EXPECT_EQ(inference.latent.sizes(), (std::vector<int64_t>{2, config.latent}));
  EXPECT_FALSE(inference.mu.defined());
  EXPECT_FALSE(inference.logvar.defined());
  EXPECT_GT(inference.matrix.min().item<double>(), 0.0);

  const DroNetOutput training = net->forward(robot, object, robot + 0.01);
  EXPECT_EQ(training.matrix.sizes(), inference.matrix.sizes());
  EXPECT_EQ(training.mu.sizes(), (std::vector<int64_t>{2, config.latent}));
  EXPECT_EQ(training.logvar.sizes(), (std::vector<int64_t>{2, config.latent}));

  const Eigen::MatrixXd first = to_eigen_matrix(inference.matrix[0]);
  ASSERT_EQ(first.rows(), kPoints);
  ASSERT_EQ(first.cols(), kPoints - 16);
  const auto matrix = inference.matrix.accessor<float, 3>();
  for (int64_t i = 0; i < kPoints; i += 7)
    for (int64_t j = 0; j < kPoints - 16; j += 5)
      EXPECT_EQ(first(i, j), static_cast<double>(matrix[0][i][j]));

  EXPECT_THROW(net->forward(robot, random_cloud(2, config.neighbours - 1, 12)), InputError);  // fewer than k
  EXPECT_THROW(net->forward(robot, random_cloud(3, kPoints, 12)), InputError);                // batch differs
  EXPECT_THROW(net->forward(robot, object, random_cloud(2, kPoints - 1, 12)), InputError);    // target size
}

TEST(DroNet, OneAdamStepLowersTheL1Loss) {
  torch::manual_seed(13);
  DroNet net(DroNetConfig::small());
  net->train();
  const torch::Tensor robot = random_cloud(2, kPoints, 14);
  const torch::Tensor object = random_cloud(2, kPoints, 15);
  const torch::Tensor target_robot = robot + 0.02;
  const torch::Tensor target_matrix = torch::cdist(target_robot, object);  // the grasp's true distances
  const auto loss_now = [&] {
    torch::manual_seed(16);  // the same reparameterisation noise each time
    return torch::l1_loss(net->forward(robot, object, target_robot).matrix, target_matrix);
  };
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-3));
  adam.zero_grad();
  const torch::Tensor before = loss_now();
  before.backward();
  // Every parameter takes part: a finite, non-zero gradient on each.
  for (const auto& item : net->named_parameters()) {
    const std::string& name = item.key();
    const torch::Tensor& parameter = item.value();
    ASSERT_TRUE(parameter.grad().defined()) << name;
    EXPECT_TRUE(torch::isfinite(parameter.grad()).all().item<bool>()) << name;
    EXPECT_GT(parameter.grad().abs().sum().item<double>(), 0.0) << name;
  }
  adam.step();
  const double after = loss_now().item<double>();
  EXPECT_LT(after, before.item<double>());
  std::cout << "L1 loss " << before.item<double>() << " -> " << after << " after one Adam step\n";
}

TEST(DroNet, SameSeedSameNetworkAndLatentSeedSameSample) {
  const DroNetConfig config = DroNetConfig::small();
  const torch::Tensor robot = random_cloud(1, kPoints, 17);
  const torch::Tensor object = random_cloud(1, kPoints, 18);
  const auto build = [&](uint64_t seed) {
    torch::manual_seed(seed);
    DroNet net(config);
    net->eval();
    return net;
  };
  DroNet first = build(19), second = build(19), other = build(20);
  const torch::Tensor a = first->forward(robot, object, {}, 5).matrix;
  EXPECT_TRUE(torch::equal(a, second->forward(robot, object, {}, 5).matrix));
  EXPECT_GT(max_abs_difference(a, other->forward(robot, object, {}, 5).matrix), 1e-6);
  // The latent comes from latent_seed alone, not from torch's global generator.
  torch::manual_seed(99);
  EXPECT_TRUE(torch::equal(a, first->forward(robot, object, {}, 5).matrix));
  EXPECT_GT(max_abs_difference(a, first->forward(robot, object, {}, 6).matrix), 1e-6);
  EXPECT_TRUE(
      torch::equal(sample_prior_latent(3, 8, 42, torch::kCPU), sample_prior_latent(3, 8, 42, torch::kCPU)));
}

}  // namespace
}  // namespace dexsynth::learning
