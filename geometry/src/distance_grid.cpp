#include "dexsynth/geometry/distance_grid.h"

#include <unistd.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include "dexsynth/core/error.h"
#include "dexsynth/core/hash.h"
#include "dexsynth/core/parallel.h"

namespace dexsynth {
namespace {

constexpr char kMagic[8] = {'D', 'X', 'S', 'D', 'F', 'G', 'R', 'D'};
constexpr std::uint32_t kVersion = 1;

struct Header {
  char magic[8];
  std::uint32_t version;
  std::uint32_t channels;
  std::uint64_t content_hash;
  double cell_size;
  double padding;
  std::int32_t size[3];
  std::int32_t reserved;
  double origin[3];
  std::uint64_t payload_bytes;
  std::uint64_t checksum;
};

std::string hex(std::uint64_t value) {
  std::ostringstream out;
  out << std::hex << value;
  return out.str();
}

}  // namespace

void DistanceGrid::finish_layout() {
  inverse_cell_ = 1.0 / cell_size_;
  max_cell_ = (size_ - Eigen::Vector3i::Ones()).cast<double>().array();
  stride_y_ = 4 * static_cast<std::ptrdiff_t>(size_.x());
  stride_z_ = 4 * static_cast<std::ptrdiff_t>(size_.x()) * size_.y();
}

DistanceGrid DistanceGrid::build(const Eigen::Vector3d& lower, const Eigen::Vector3d& upper,
                                 const GridOptions& options, const ExactQuery& exact,
                                 std::uint64_t content_hash) {
  require_input(std::isfinite(options.cell_size) && options.cell_size > 0,
                "grid options: cell_size must be positive (got " + std::to_string(options.cell_size) + ")");
  require_input(std::isfinite(options.padding) && options.padding >= 0,
                "grid options: padding must be non-negative (got " + std::to_string(options.padding) + ")");
  DistanceGrid grid;
  grid.cell_size_ = options.cell_size;
  grid.padding_ = options.padding;
  grid.content_hash_ = content_hash;
  const Eigen::Vector3d extent = upper - lower + Eigen::Vector3d::Constant(2 * options.padding);
  std::int64_t nodes = 1;
  for (int a = 0; a < 3; ++a) {
    grid.size_[a] = static_cast<int>(std::ceil(extent[a] / options.cell_size)) + 1;
    grid.size_[a] = std::max(grid.size_[a], 2);
    nodes *= grid.size_[a];
  }
  require_input(nodes <= options.max_nodes, "grid options: cell size " + std::to_string(options.cell_size) +
                                                " m needs " + std::to_string(nodes) +
                                                " nodes, more than max_nodes " +
                                                std::to_string(options.max_nodes));
  // Centre the node lattice on the padded box.
  const Eigen::Vector3d covered = options.cell_size * (grid.size_ - Eigen::Vector3i::Ones()).cast<double>();
  grid.origin_ = 0.5 * (lower + upper) - 0.5 * covered;
  grid.finish_layout();
  grid.data_.resize(4 * static_cast<std::size_t>(nodes));
  const int nx = grid.size_.x(), ny = grid.size_.y();
  parallel_for_each_index(0, grid.size_.z() * ny, [&](int row) {
    const int j = row % ny, k = row / ny;
    for (int i = 0; i < nx; ++i) {
      const Eigen::Vector3d p = grid.origin_ + options.cell_size * Eigen::Vector3d(i, j, k);
      Eigen::Vector3d gradient;
      const double d = exact(p, gradient);
      float* node = &grid.data_[4 * grid.index(i, j, k)];
      node[0] = static_cast<float>(d);
      for (int a = 0; a < 3; ++a) node[1 + a] = static_cast<float>(gradient[a]);
    }
  });
  return grid;
}

void DistanceGrid::save(const std::filesystem::path& path) const {
  require_input(!empty(), "distance grid '" + path.string() + "': nothing to save (the grid is empty)");
  Header header{};
  std::memcpy(header.magic, kMagic, sizeof kMagic);
  header.version = kVersion;
  header.channels = 4;
  header.content_hash = content_hash_;
  header.cell_size = cell_size_;
  header.padding = padding_;
  for (int a = 0; a < 3; ++a) header.size[a] = size_[a], header.origin[a] = origin_[a];
  header.payload_bytes = data_.size() * sizeof(float);
  header.checksum = fnv1a(data_.data(), header.payload_bytes);
  std::filesystem::path temporary = path;
  // The process id too: two processes caching the same mesh at once write their own temporaries.
  temporary += ".tmp" +
               std::to_string(static_cast<unsigned long long>(fnv1a(&header, sizeof header) & 0xffffff)) +
               "-" + std::to_string(::getpid());
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    require_input(out.good(),
                  "distance grid '" + path.string() + "': cannot write '" + temporary.string() + "'");
    out.write(reinterpret_cast<const char*>(&header), sizeof header);
    out.write(reinterpret_cast<const char*>(data_.data()),
              static_cast<std::streamsize>(header.payload_bytes));
    require_input(out.good(), "distance grid '" + path.string() + "': write failed");
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  require_input(!error, "distance grid '" + path.string() + "': cannot rename the temporary file (" +
                            error.message() + ")");
}

DistanceGrid DistanceGrid::load(const std::filesystem::path& path, std::uint64_t expected_hash,
                                const GridOptions& expected) {
  const std::string file = "distance grid '" + path.string() + "'";
  std::ifstream in(path, std::ios::binary);
  require_input(in.good(), file + ": cannot open the file");
  Header header{};
  in.read(reinterpret_cast<char*>(&header), sizeof header);
  require_input(in.gcount() == sizeof header, file + ": truncated header (not a dexsynth grid file)");
  require_input(std::memcmp(header.magic, kMagic, sizeof kMagic) == 0,
                file + ": field 'magic' is wrong (not a dexsynth grid file)");
  require_input(header.version == kVersion, file + ": field 'version' is " + std::to_string(header.version) +
                                                ", this build reads version " + std::to_string(kVersion));
  require_input(header.channels == 4, file + ": field 'channels' must be 4");
  require_input(header.content_hash == expected_hash,
                file + ": field 'content hash' is " + hex(header.content_hash) +
                    " but the mesh (with its sign rule) "
                    "hashes to " +
                    hex(expected_hash) + ": the grid was built for another mesh; delete the file");
  require_input(header.cell_size == expected.cell_size,
                file + ": field 'cell size' is " + std::to_string(header.cell_size) +
                    " m, the options ask for " + std::to_string(expected.cell_size) +
                    " m; delete the file to rebuild");
  require_input(header.padding == expected.padding,
                file + ": field 'padding' is " + std::to_string(header.padding) + " m, the options ask for " +
                    std::to_string(expected.padding) + " m; delete the file to rebuild");
  std::uint64_t nodes = 1;
  for (int a = 0; a < 3; ++a) {
    require_input(header.size[a] >= 2 && header.size[a] < (1 << 16), file + ": field 'size' is out of range");
    nodes *= static_cast<std::uint64_t>(header.size[a]);
  }
  require_input(header.payload_bytes == 4 * nodes * sizeof(float),
                file + ": field 'payload bytes' disagrees with the size");
  DistanceGrid grid;
  grid.content_hash_ = header.content_hash;
  grid.cell_size_ = header.cell_size;
  grid.padding_ = header.padding;
  for (int a = 0; a < 3; ++a) grid.size_[a] = header.size[a], grid.origin_[a] = header.origin[a];
  grid.finish_layout();
  grid.data_.resize(4 * nodes);
  in.read(reinterpret_cast<char*>(grid.data_.data()), static_cast<std::streamsize>(header.payload_bytes));
  require_input(static_cast<std::uint64_t>(in.gcount()) == header.payload_bytes,
                file + ": truncated node data");
  require_input(fnv1a(grid.data_.data(), header.payload_bytes) == header.checksum,
                file + ": field 'checksum' does not match the node data (corrupt file)");
  return grid;
}

}  // namespace dexsynth
