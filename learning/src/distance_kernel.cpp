#include <algorithm>
#include <string>

#include "dexsynth/core/error.h"
#include "dexsynth/learning/dro_net.h"

namespace dexsynth::learning {

namespace nn = torch::nn;

DistanceKernelImpl::DistanceKernelImpl(int64_t phi_size, const std::vector<int64_t>& hidden)
    : phi_size_(phi_size) {
  first_layer = register_module("first_layer", nn::Linear(2 * phi_size, hidden.front()));
  rest_ = nn::Sequential();
  for (size_t i = 0; i < hidden.size(); ++i) {
    rest_->push_back(nn::ReLU());
    rest_->push_back(nn::Linear(hidden[i], i + 1 < hidden.size() ? hidden[i + 1] : 1));
  }
  register_module("rest", rest_);
}

KernelProjections DistanceKernelImpl::project(const torch::Tensor& phi_a, const torch::Tensor& phi_b) {
  // W (H_1, 2P) = [W_a | W_b]; the bias is added once per pair in pairwise.
  const torch::Tensor w_a = first_layer->weight.narrow(1, 0, phi_size_);
  const torch::Tensor w_b = first_layer->weight.narrow(1, phi_size_, phi_size_);
  return {torch::matmul(phi_a, w_a.t()), torch::matmul(phi_a, w_b.t()), torch::matmul(phi_b, w_a.t()),
          torch::matmul(phi_b, w_b.t())};
}

torch::Tensor DistanceKernelImpl::pairwise(const KernelProjections& p) {
  const torch::Tensor& bias = first_layer->bias;
  // (B, n_a, 1, H_1) + (B, 1, n_b, H_1): the first layer on [Phi_a(i), Phi_b(j)] and on [Phi_b(j), Phi_a(i)].
  const torch::Tensor a_then_b = p.a_first.unsqueeze(2) + p.b_second.unsqueeze(1) + bias;
  const torch::Tensor b_then_a = p.b_first.unsqueeze(1) + p.a_second.unsqueeze(2) + bias;
  const torch::Tensor mean = (rest_->forward(a_then_b) + rest_->forward(b_then_a)) * 0.5;  // (B, n_a, n_b, 1)
  return torch::softplus(mean.squeeze(-1));
}

torch::Tensor DistanceKernelImpl::forward(const torch::Tensor& phi_a, const torch::Tensor& phi_b) {
  return pairwise(project(phi_a, phi_b));
}

torch::Tensor DistanceKernelImpl::forward_concatenated(const torch::Tensor& phi_a,
                                                       const torch::Tensor& phi_b) {
  const int64_t batch = phi_a.size(0), rows = phi_a.size(1), cols = phi_b.size(1);
  const torch::Tensor a = phi_a.unsqueeze(2).expand({batch, rows, cols, phi_size_});  // (B, N_a, N_b, P)
  const torch::Tensor b = phi_b.unsqueeze(1).expand({batch, rows, cols, phi_size_});
  const auto mlp = [&](const torch::Tensor& pairs) { return rest_->forward(first_layer->forward(pairs)); };
  const torch::Tensor mean = (mlp(torch::cat({a, b}, -1)) + mlp(torch::cat({b, a}, -1))) * 0.5;
  return torch::softplus(mean.squeeze(-1));
}

torch::Tensor dro_matrix(DistanceKernel& kernel, const torch::Tensor& phi_robot,
                         const torch::Tensor& phi_object, int64_t blocks) {
  require_input(blocks >= 1, "dro_matrix: blocks = " + std::to_string(blocks) + ": must be >= 1");
  const KernelProjections whole = kernel->project(phi_robot, phi_object);
  const int64_t rows = phi_robot.size(1), cols = phi_object.size(1);
  const int64_t row_step = (rows + blocks - 1) / blocks, col_step = (cols + blocks - 1) / blocks;
  std::vector<torch::Tensor> row_blocks;
  for (int64_t r0 = 0; r0 < rows; r0 += row_step) {
    const int64_t nr = std::min(row_step, rows - r0);
    std::vector<torch::Tensor> tiles;  // (B, nr, nc) each
    for (int64_t c0 = 0; c0 < cols; c0 += col_step) {
      const int64_t nc = std::min(col_step, cols - c0);
      tiles.push_back(kernel->pairwise({whole.a_first.narrow(1, r0, nr), whole.a_second.narrow(1, r0, nr),
                                        whole.b_first.narrow(1, c0, nc), whole.b_second.narrow(1, c0, nc)}));
    }
    row_blocks.push_back(torch::cat(tiles, 2));
  }
  return torch::cat(row_blocks, 1);  // (B, N_R, N_O)
}

}  // namespace dexsynth::learning
