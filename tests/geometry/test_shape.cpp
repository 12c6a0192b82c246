// Primitive shapes, mesh loading and sampling against closed forms.

#include <cmath>
#include <fstream>
#include <numbers>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "dexsynth/core/error.h"
#include "dexsynth/geometry/shape.h"
#include "test_support.h"

namespace dexsynth {
namespace {

/// Volume by the divergence theorem: positive only when every face is wound outwards.
double signed_volume(const TriangleMesh& mesh) {
  double volume = 0.0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0));
    const Eigen::Vector3d b = mesh.vertices.row(mesh.faces(f, 1));
    const Eigen::Vector3d c = mesh.vertices.row(mesh.faces(f, 2));
    volume += a.dot(b.cross(c)) / 6.0;
  }
  return volume;
}

std::filesystem::path write_temp_file(const std::string& name, const std::string& contents) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / ("dexsynth_test_" + name);
  std::ofstream(path, std::ios::binary) << contents;
  return path;
}

TEST(Shape, TessellationsAreClosedOutwardAndConverge) {
  constexpr double pi = std::numbers::pi;
  EXPECT_NEAR(signed_volume(Shape::box({0.1, 0.2, 0.3}).tessellate()), 0.006, 1e-15);
  // Inscribed polygons: the volume error shrinks like 1/segments^2.
  const double sphere = 4.0 / 3.0 * pi * std::pow(0.05, 3);
  const double cylinder = pi * 0.02 * 0.02 * 0.1;
  EXPECT_NEAR(signed_volume(Shape::sphere(0.05).tessellate(128)) / sphere, 1.0, 2e-3);
  EXPECT_NEAR(signed_volume(Shape::cylinder(0.02, 0.1).tessellate(128)) / cylinder, 1.0, 1e-3);
  EXPECT_GT(signed_volume(Shape::sphere(0.05).tessellate(8)), 0.0);
}

TEST(Shape, SurfaceAreaClosedForms) {
  constexpr double pi = std::numbers::pi;
  EXPECT_DOUBLE_EQ(Shape::box({1, 2, 3}).surface_area(), 22.0);
  EXPECT_DOUBLE_EQ(Shape::sphere(2).surface_area(), 16 * pi);
  EXPECT_DOUBLE_EQ(Shape::cylinder(1, 2).surface_area(), 6 * pi);
  EXPECT_NEAR(Shape::box({1, 2, 3}).tessellate().surface_area(), 22.0, 1e-12);
}

TEST(Shape, SamplesLieOnTheSurfaceWithOutwardNormals) {
  Random random(7);
  const Shape shapes[] = {Shape::box({0.1, 0.04, 0.02}), Shape::sphere(0.03), Shape::cylinder(0.01, 0.05)};
  for (const Shape& shape : shapes) {
    const SurfaceSamples samples = sample_surface(shape, 2000, random);
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector3d p = samples.points.row(i), n = samples.normals.row(i);
      EXPECT_NEAR(n.norm(), 1.0, 1e-12);
      if (shape.type == ShapeType::kSphere) {
        EXPECT_NEAR(p.norm(), 0.03, 1e-12);
        EXPECT_NEAR(n.dot(p.normalized()), 1.0, 1e-12);
      } else if (shape.type == ShapeType::kBox) {
        // On exactly one face (up to edges), and the normal points out of it.
        const Eigen::Vector3d scaled = p.cwiseQuotient(0.5 * shape.box_size).cwiseAbs();
        EXPECT_NEAR(scaled.maxCoeff(), 1.0, 1e-12);
        EXPECT_NEAR(n.dot(p.cwiseQuotient(0.5 * shape.box_size)), 1.0, 1e-12);
      } else {
        const double radial = std::hypot(p.x(), p.y());
        const bool on_side = std::abs(radial - 0.01) < 1e-12 && std::abs(p.z()) <= 0.025 + 1e-12;
        const bool on_cap = std::abs(std::abs(p.z()) - 0.025) < 1e-12 && radial <= 0.01 + 1e-12;
        EXPECT_TRUE(on_side || on_cap) << p.transpose();
      }
    }
  }
}

// Area-weighting: the share of samples on each face of a box follows the face areas (chi-square test with
// 5 degrees of freedom at a false-alarm rate of 1e-4, so a wrong weighting fails it reliably).
TEST(Shape, BoxSamplesAreAreaWeighted) {
  Random random(11);
  const Eigen::Vector3d size(0.1, 0.03, 0.01);
  const int n = 60000;
  for (const bool through_mesh : {false, true}) {
    const Shape box = Shape::box(size);
    const SurfaceSamples samples =
        through_mesh ? sample_surface(box.tessellate(), n, random) : sample_surface(box, n, random);
    double counts[6] = {0};
    for (int i = 0; i < n; ++i) {
      Eigen::Index axis;
      const Eigen::Vector3d normal = samples.normals.row(i);
      normal.cwiseAbs().maxCoeff(&axis);
      counts[2 * axis + (normal[axis] > 0)] += 1;
    }
    const double areas[3] = {size.y() * size.z(), size.z() * size.x(), size.x() * size.y()};
    const double total = 2 * (areas[0] + areas[1] + areas[2]);
    double chi_square = 0;
    for (int k = 0; k < 6; ++k) {
      const double expected = n * areas[k / 2] / total;
      chi_square += std::pow(counts[k] - expected, 2) / expected;
    }
    EXPECT_LT(chi_square, 25.7) << (through_mesh ? "mesh" : "analytic");
  }
}

// Uniformity within a face: the sample's mean on a triangle is its centroid, and on a disc cap the radius
// distribution is P(r < s) = s^2.
TEST(Shape, CylinderCapSamplesAreUniformOverTheDisc) {
  Random random(3);
  const Shape cylinder = Shape::cylinder(0.02, 1e-6);  // nearly all area on the caps
  const SurfaceSamples samples = sample_surface(cylinder, 40000, random);
  int inside_half_radius = 0;
  for (int i = 0; i < 40000; ++i)
    inside_half_radius += std::hypot(samples.points(i, 0), samples.points(i, 1)) < 0.01;
  EXPECT_NEAR(inside_half_radius / 40000.0, 0.25, 0.01);  // 4.6 sigma
}

TEST(FarthestPointSampling, MatchesBruteForceDefinition) {
  Random random(5);
  Points3 points(300, 3);
  for (int i = 0; i < 300; ++i) points.row(i) = random.unit_vector().transpose() * random.uniform();
  const std::vector<int> chosen = farthest_point_sampling(points, 40, 17);
  ASSERT_EQ(chosen.size(), 40u);
  EXPECT_EQ(chosen[0], 17);
  for (size_t k = 1; k < chosen.size(); ++k) {
    // The k-th choice maximises the distance to the set chosen before it.
    auto distance_to_set = [&](int i) {
      double best = INFINITY;
      for (size_t j = 0; j < k; ++j) best = std::min(best, (points.row(i) - points.row(chosen[j])).norm());
      return best;
    };
    double best_distance = -1;
    for (int i = 0; i < 300; ++i) best_distance = std::max(best_distance, distance_to_set(i));
    EXPECT_DOUBLE_EQ(distance_to_set(chosen[k]), best_distance);
  }
  EXPECT_EQ(farthest_point_sampling(points, 1000, 0).size(), 300u);
}

TEST(MeshLoading, AsciiAndBinaryStlAgree) {
  const TriangleMesh cube = Shape::box({0.02, 0.04, 0.06}).tessellate();
  std::string ascii = "solid cube\n";
  for (int f = 0; f < cube.num_faces(); ++f) {
    ascii += " facet normal 0 0 0\n  outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d v = cube.vertices.row(cube.faces(f, k));
      ascii += "   vertex " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " +
               std::to_string(v.z()) + "\n";
    }
    ascii += "  endloop\n endfacet\n";
  }
  ascii += "endsolid cube\n";
  const TriangleMesh from_ascii =
      load_mesh(write_temp_file("cube_ascii.stl", ascii), Eigen::Vector3d(2, 2, 2));
  EXPECT_EQ(from_ascii.num_faces(), 12);
  // assimp stores coordinates as float: about 1e-7 relative.
  EXPECT_NEAR(signed_volume(from_ascii), 8 * 0.02 * 0.04 * 0.06, 1e-6 * 8 * 0.02 * 0.04 * 0.06);

  std::string binary(80, '\0');
  const std::uint32_t count = cube.num_faces();
  binary.append(reinterpret_cast<const char*>(&count), 4);
  for (int f = 0; f < cube.num_faces(); ++f) {
    float values[12] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c)
        values[3 + 3 * k + c] = static_cast<float>(cube.vertices(cube.faces(f, k), c));
    binary.append(reinterpret_cast<const char*>(values), sizeof(values));
    binary.append(2, '\0');
  }
  const TriangleMesh from_binary = load_mesh(write_temp_file("cube_binary.stl", binary));
  EXPECT_NEAR(signed_volume(from_binary), 0.02 * 0.04 * 0.06, 1e-9);
}

TEST(MeshLoading, ObjGroupsBecomePiecesAndRealMeshesLoad) {
  const std::string obj =
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
      "o first\nf 1 3 2\nf 1 2 4\n"
      "o second\nf 1 4 3\nf 2 3 4\n";
  EXPECT_EQ(load_mesh_pieces(write_temp_file("groups.obj", obj)).size(), 2u);
  const std::filesystem::path assets = testing::shared_assets();
  const TriangleMesh apple = load_mesh(assets / "objects/contactdb/apple/apple.stl");
  EXPECT_GT(apple.num_faces(), 100);
  const Eigen::Vector3d extent = apple.max_corner() - apple.min_corner();
  EXPECT_GT(extent.minCoeff(), 0.02);  // metres: an apple is centimetres across
  EXPECT_LT(extent.maxCoeff(), 0.3);
  EXPECT_GT(load_mesh_pieces(assets / "objects/ycb/banana/collision/vhacd.obj").size(), 1u);
}

void expect_input_error(const std::filesystem::path& path, const std::string& fragment) {
  try {
    load_mesh(path);
    ADD_FAILURE() << "no error for " << path;
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find(fragment), std::string::npos) << message;
  }
}

TEST(MeshLoading, BadInputNamesTheFileAndTheDefect) {
  expect_input_error("/nonexistent/dir/mesh.obj", "not found");
  expect_input_error(write_temp_file("empty.obj", ""), "empty");
  expect_input_error(write_temp_file("unknown.xyz123", "hello world\n"), "cannot be read");
  expect_input_error(write_temp_file("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"), "not finite");
  expect_input_error(write_temp_file("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"), "");
  expect_input_error(write_temp_file("points.obj", "v 0 0 0\nv 1 0 0\n"), "");
}

}  // namespace
}  // namespace dexsynth
