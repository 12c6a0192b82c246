#include <string>

#include "dexsynth/core/error.h"
#include "dexsynth/learning/dro_net.h"

namespace dexsynth::learning {

DroNetImpl::DroNetImpl(const DroNetConfig& config) : config_(config) {
  config_.validate();
  robot_encoder = register_module("robot_encoder", DgcnnEncoder(config_));
  object_encoder = register_module("object_encoder", DgcnnEncoder(config_));
  robot_attention = register_module(
      "robot_attention", CrossAttentionBlock(config_.embedding, config_.heads, config_.feedforward));
  object_attention = register_module(
      "object_attention", CrossAttentionBlock(config_.embedding, config_.heads, config_.feedforward));
  cvae_encoder = register_module("cvae_encoder", CvaeEncoder(config_));
  kernel =
      register_module("kernel", DistanceKernel(config_.embedding + config_.latent, config_.kernel_hidden));
}

namespace {
void require_cloud(const torch::Tensor& cloud, int64_t batch, int64_t min_points, const std::string& name) {
  require_input(cloud.dim() == 3 && cloud.size(2) == 3, "DroNet::forward: " + name + " must be (B, N, 3)");
  require_input(cloud.size(0) == batch, "DroNet::forward: " + name + " has batch " +
                                            std::to_string(cloud.size(0)) + ", the robot cloud " +
                                            std::to_string(batch));
  require_input(cloud.size(1) >= min_points, "DroNet::forward: " + name + " has " +
                                                 std::to_string(cloud.size(1)) +
                                                 " points, fewer than k = " + std::to_string(min_points));
}
}  // namespace

DroNetOutput DroNetImpl::forward(const torch::Tensor& robot, const torch::Tensor& object,
                                 const torch::Tensor& target_robot, uint64_t latent_seed) {
  require_input(robot.defined() && object.defined(), "DroNet::forward: robot and object clouds are needed");
  const int64_t batch = robot.size(0);
  require_cloud(robot, batch, config_.neighbours, "robot");
  require_cloud(object, batch, config_.neighbours, "object");
  if (target_robot.defined()) {
    require_cloud(target_robot, batch, config_.neighbours, "target_robot");
    require_input(target_robot.size(1) == robot.size(1),
                  "DroNet::forward: target_robot has " + std::to_string(target_robot.size(1)) +
                      " points, the robot cloud " + std::to_string(robot.size(1)));
  }
  // Centred: the robot's embedding should not depend on where its pose puts it.
  const torch::Tensor robot_input = config_.center_robot ? robot - robot.mean(1, /*keepdim=*/true) : robot;
  const torch::Tensor robot_embedding = robot_encoder->forward(robot_input);  // (B, N_R, E)
  const torch::Tensor object_embedding = object_encoder->forward(object);     // (B, N_O, E)
  const torch::Tensor robot_attended = robot_attention->forward(robot_embedding, object_embedding);
  const torch::Tensor object_attended = object_attention->forward(object_embedding, robot_embedding);

  DroNetOutput output;
  if (target_robot.defined()) {
    const LatentGaussian posterior =
        cvae_encoder->forward(target_robot, object, robot_attended, object_attended);
    output.mu = posterior.mu;
    output.logvar = posterior.logvar;
    output.latent = reparameterise(posterior.mu, posterior.logvar);
  } else {
    output.latent = sample_prior_latent(batch, config_.latent, latent_seed, robot.device());
  }
  // Phi = [embedding, z]: (B, N, E + L)
  const auto with_latent = [&](const torch::Tensor& embedding) {
    return torch::cat(
        {embedding, output.latent.unsqueeze(1).expand({batch, embedding.size(1), config_.latent})}, -1);
  };
  output.matrix =
      dro_matrix(kernel, with_latent(robot_attended), with_latent(object_attended), config_.blocks);
  return output;
}

}  // namespace dexsynth::learning
