#pragma once
// Seeded random numbers whose streams are the same on every platform and standard library: std::
// distributions are implementation-defined, so only the raw mt19937_64 engine is used.

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

#include <Eigen/Core>

namespace dexsynth {

class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}

  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  /// Uniform in [low, high).
  double uniform(double low, double high) { return low + (high - low) * uniform(); }
  /// Uniform integer in [0, count). `count` must be positive.
  std::uint64_t index(std::uint64_t count) {
    // Rejection keeps the draw unbiased for counts that do not divide 2^64.
    const std::uint64_t limit = UINT64_MAX - UINT64_MAX % count;
    std::uint64_t draw;
    do draw = engine_();
    while (draw >= limit);
    return draw % count;
  }
  /// Standard normal (Box-Muller, one value per call).
  double normal() {
    double u1;
    do u1 = uniform();
    while (u1 <= 0.0);
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  double normal(double mean, double sigma) { return mean + sigma * normal(); }
  /// Uniform on the unit sphere.
  Eigen::Vector3d unit_vector() {
    Eigen::Vector3d v;
    do v = Eigen::Vector3d(normal(), normal(), normal());
    while (v.squaredNorm() < 1e-12);
    return v.normalized();
  }

 private:
  std::mt19937_64 engine_;
};

}  // namespace dexsynth
