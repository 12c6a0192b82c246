#pragma once
// A cached signed-distance field: a padded dense grid of nodes, each holding the exact signed distance and
// its gradient (4 floats), interpolated trilinearly. Built once from an exact query, storable on disk.

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <vector>

#include <Eigen/Core>

namespace dexsynth {

struct GridOptions {
  /// Node spacing (m). 2 mm keeps the median error near the surface of the shared objects far under 0.5 mm
  /// (docs/GEOMETRY.md has the table).
  double cell_size = 0.002;
  /// Margin (m) between the mesh's bounding box and the grid's on every side. Outside the grid a query
  /// falls back to the distance to the closest point the grid predicts at the box boundary.
  double padding = 0.03;
  /// Refuse to build grids with more nodes than this (16 bytes each).
  std::int64_t max_nodes = 40'000'000;
};

class DistanceGrid {
 public:
  /// Exact signed distance at a point; fills the gradient. Must be thread-safe (nodes are filled in
  /// parallel).
  using ExactQuery = std::function<double(const Eigen::Vector3d&, Eigen::Vector3d&)>;

  DistanceGrid() = default;

  /// Samples `exact` at every node of a grid covering [lower - padding, upper + padding]. `content_hash`
  /// identifies what was sampled (mesh and sign rule) and is stored with the grid.
  static DistanceGrid build(const Eigen::Vector3d& lower, const Eigen::Vector3d& upper,
                            const GridOptions& options, const ExactQuery& exact, std::uint64_t content_hash);

  /// Writes the grid (little-endian binary: magic, version, content hash, cell size, padding, sizes, origin,
  /// checksum, node data) to `path` atomically (temporary file, then rename).
  void save(const std::filesystem::path& path) const;
  /// Reads a grid written by save. Throws InputError naming the file and the field when it is not such a
  /// file, is truncated or corrupt, or when its content hash, cell size or padding differ from the expected
  /// ones (a grid built for another mesh or other options is refused, never used).
  static DistanceGrid load(const std::filesystem::path& path, std::uint64_t expected_hash,
                           const GridOptions& expected);

  bool empty() const { return data_.empty(); }
  const Eigen::Vector3i& size() const { return size_; }  ///< nodes along x, y, z
  const Eigen::Vector3d& origin() const { return origin_; }
  double cell_size() const { return cell_size_; }
  double padding() const { return padding_; }
  std::uint64_t content_hash() const { return content_hash_; }
  Eigen::Vector3d upper_corner() const {
    return origin_ + cell_size_ * (size_ - Eigen::Vector3i::Ones()).cast<double>();
  }
  std::size_t memory_bytes() const { return data_.size() * sizeof(float); }
  /// Node value and gradient (for tests).
  Eigen::Vector4f node(int i, int j, int k) const {
    return Eigen::Map<const Eigen::Vector4f>(&data_[4 * index(i, j, k)]);
  }

  /// Trilinear signed distance at `p_OQ`; `gradient` (nullable) gets the trilinear blend of the nodes' exact
  /// gradients, normalised (a continuous field, not the derivative of the piecewise-trilinear value).
  /// Outside the grid: the distance to the surface point c = q - d(q) g(q) predicted at q, the closest
  /// grid point, which is continuous at the grid's boundary and at least the true distance there.
  double query(const Eigen::Vector3d& p_OQ, Eigen::Vector3d* gradient = nullptr) const {
    const Eigen::Vector3d u = (p_OQ - origin_) * inverse_cell_;
    if ((u.array() >= 0.0).all() && (u.array() < max_cell_).all()) return interpolate(u, gradient);
    const Eigen::Vector3d q = p_OQ.cwiseMax(origin_).cwiseMin(upper_corner());
    Eigen::Vector3d g;
    const double d = interpolate(((q - origin_) * inverse_cell_).array().min(max_cell_ - 1e-9).matrix(), &g);
    const Eigen::Vector3d offset = p_OQ - (q - d * g);
    const double distance = offset.norm();
    if (gradient) *gradient = distance > 0 ? Eigen::Vector3d(offset / distance) : g;
    return distance;
  }

 private:
  std::size_t index(int i, int j, int k) const {
    return static_cast<std::size_t>(i) +
           static_cast<std::size_t>(size_.x()) *
               (static_cast<std::size_t>(j) + static_cast<std::size_t>(size_.y()) * k);
  }
  double interpolate(const Eigen::Vector3d& u, Eigen::Vector3d* gradient) const {
    const int i = static_cast<int>(u.x()), j = static_cast<int>(u.y()), k = static_cast<int>(u.z());
    const float tx = static_cast<float>(u.x() - i), ty = static_cast<float>(u.y() - j),
                tz = static_cast<float>(u.z() - k);
    const float* base = &data_[4 * index(i, j, k)];
    using Node = Eigen::Map<const Eigen::Array4f, Eigen::Aligned16>;
    auto lerp = [](const Eigen::Array4f& a, const Eigen::Array4f& b, float t) { return a + t * (b - a); };
    const Eigen::Array4f c00 = lerp(Node(base), Node(base + 4), tx);
    const Eigen::Array4f c10 = lerp(Node(base + stride_y_), Node(base + stride_y_ + 4), tx);
    const Eigen::Array4f c01 = lerp(Node(base + stride_z_), Node(base + stride_z_ + 4), tx);
    const Eigen::Array4f c11 =
        lerp(Node(base + stride_z_ + stride_y_), Node(base + stride_z_ + stride_y_ + 4), tx);
    const Eigen::Array4f value = lerp(lerp(c00, c10, ty), lerp(c01, c11, ty), tz);
    if (gradient) {
      *gradient = value.tail<3>().cast<double>().matrix();
      const double norm = gradient->norm();
      if (norm > 0) *gradient /= norm;
    }
    return value[0];
  }
  void finish_layout();

  Eigen::Vector3i size_ = Eigen::Vector3i::Zero();
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double cell_size_ = 0.0, inverse_cell_ = 0.0, padding_ = 0.0;
  Eigen::Array3d max_cell_ = Eigen::Array3d::Zero();  ///< cells along each axis: u must stay below it
  std::ptrdiff_t stride_y_ = 0, stride_z_ = 0;        ///< floats between nodes along y and z
  std::uint64_t content_hash_ = 0;
  std::vector<float, Eigen::aligned_allocator<float>> data_;  ///< (d, gx, gy, gz) per node, x fastest
};

}  // namespace dexsynth
