#include <dlfcn.h>

#include <algorithm>
#include <string>

#include "dexsynth/core/error.h"
#include "dexsynth/learning/dro_net.h"

namespace dexsynth::learning {

DroNetConfig DroNetConfig::paper() { return DroNetConfig{}; }

DroNetConfig DroNetConfig::small() {
  DroNetConfig config;
  // Sized for 2 CPU cores (docs/LEARNING.md): half the points and k, channels halved (quartered for the
  // last), E a quarter; the kernel, which dominates the cost (N_R x N_O pairs), about a fifth as wide.
  config.points = 256;
  config.neighbours = 16;
  config.edge_channels = {32, 32, 64, 128, 128};
  config.embedding = 128;
  config.feedforward = 256;
  config.latent = 32;
  config.cvae_hidden = 128;
  config.kernel_hidden = {64, 32};
  return config;
}

namespace {
void require_positive(int64_t value, const std::string& field) {
  require_input(value > 0, "DroNetConfig." + field + " = " + std::to_string(value) + ": must be > 0");
}
}  // namespace

void DroNetConfig::validate() const {
  require_positive(points, "points");
  require_positive(neighbours, "neighbours");
  require_positive(embedding, "embedding");
  require_positive(heads, "heads");
  require_positive(feedforward, "feedforward");
  require_positive(latent, "latent");
  require_positive(cvae_hidden, "cvae_hidden");
  require_positive(blocks, "blocks");
  require_input(neighbours <= points, "DroNetConfig.neighbours = " + std::to_string(neighbours) +
                                          ": must be <= points (" + std::to_string(points) + ")");
  require_input(edge_channels.size() == 5, "DroNetConfig.edge_channels has " +
                                               std::to_string(edge_channels.size()) +
                                               " entries: the encoder has five convolutions");
  for (size_t i = 0; i < edge_channels.size(); ++i)
    require_positive(edge_channels[i], "edge_channels[" + std::to_string(i) + "]");
  require_input(embedding % heads == 0, "DroNetConfig.embedding = " + std::to_string(embedding) +
                                            ": must be a multiple of heads (" + std::to_string(heads) + ")");
  require_input(!kernel_hidden.empty(),
                "DroNetConfig.kernel_hidden is empty: the kernel needs a hidden layer");
  for (size_t i = 0; i < kernel_hidden.size(); ++i)
    require_positive(kernel_hidden[i], "kernel_hidden[" + std::to_string(i) + "]");
}

int64_t parameter_count(const torch::nn::Module& module) {
  int64_t count = 0;
  for (const auto& parameter : module.parameters(/*recurse=*/true)) count += parameter.numel();
  return count;
}

Eigen::MatrixXd to_eigen_matrix(const torch::Tensor& matrix) {
  require_input(matrix.dim() == 2, "to_eigen_matrix: a (N_R, N_O) tensor is needed, got " +
                                       std::to_string(matrix.dim()) + " dimensions");
  // Row-major contiguous float64 on the CPU, then copied into Eigen's column-major storage.
  const torch::Tensor host = matrix.detach().to(torch::kCPU, torch::kFloat64).contiguous();
  const Eigen::Index rows = host.size(0), cols = host.size(1);
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  return Eigen::Map<const RowMajor>(host.data_ptr<double>(), rows, cols);
}

bool set_compute_threads(int threads, int blas_threads) {
  torch::set_num_threads(std::max(1, threads));
  // Looked up rather than linked: Debian's libtorch reaches OpenBLAS through the libblas.so.3
  // alternative, which may be another BLAS.
  using SetThreads = void (*)(int);
  if (auto set = reinterpret_cast<SetThreads>(::dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) {
    set(std::max(1, blas_threads));
    return true;
  }
  return false;
}

}  // namespace dexsynth::learning
