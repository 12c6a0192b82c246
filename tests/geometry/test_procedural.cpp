// Procedural solids: analytic distance and gradients, tessellated distance within the stated tessellation
// bound, and mass properties against closed forms.

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "dexsynth/core/derivative_check.h"
#include "dexsynth/core/error.h"
#include "dexsynth/geometry/mesh_repair.h"
#include "dexsynth/geometry/object_model.h"
#include "dexsynth/geometry/procedural.h"

namespace dexsynth {
namespace {

constexpr double kPi = std::numbers::pi;

std::vector<ProceduralShape> exact_shapes() {
  return {ProceduralShape::sphere(0.04),
          ProceduralShape::box({0.08, 0.05, 0.03}),
          ProceduralShape::cylinder(0.03, 0.1),
          ProceduralShape::capsule(0.02, 0.06),
          ProceduralShape::ellipsoid({0.05, 0.03, 0.02}),
          ProceduralShape::torus(0.04, 0.012)};
}

Eigen::Vector3d random_point(const ProceduralShape& shape, Random& random, double margin) {
  const Eigen::Vector3d h = shape.half_bounds() + Eigen::Vector3d::Constant(margin);
  return Eigen::Vector3d(random.uniform(-h.x(), h.x()), random.uniform(-h.y(), h.y()),
                         random.uniform(-h.z(), h.z()));
}

TEST(Procedural, AnalyticGradientMatchesFiniteDifferencesAndIsUnit) {
  Random random(11);
  std::vector<ProceduralShape> shapes = exact_shapes();
  shapes.push_back(ProceduralShape::superquadric({0.05, 0.04, 0.03}, 0.5, 0.7));
  for (const ProceduralShape& shape : shapes) {
    for (int i = 0; i < 300; ++i) {
      const Eigen::Vector3d p = random_point(shape, random, 0.02);
      Eigen::Vector3d gradient;
      shape.signed_distance(p, &gradient);
      const auto value = [&](const Eigen::VectorXd& x) {
        return Eigen::VectorXd::Constant(1, shape.signed_distance(Eigen::Vector3d(x)));
      };
      const DerivativeCheckResult check = check_derivatives(value, p, gradient.transpose(), 1e-7);
      EXPECT_LT(check.worst_relative_error, 1e-5)
          << shape.describe() << " at " << p.transpose() << ": " << check.describe();
      if (shape.distance_is_exact()) EXPECT_NEAR(gradient.norm(), 1.0, 1e-9) << shape.describe();
    }
  }
}

TEST(Procedural, EllipsoidClosestPointIsOnTheSurfaceAndNormal) {
  const ProceduralShape shape = ProceduralShape::ellipsoid({0.05, 0.03, 0.02});
  const Eigen::Vector3d axes = shape.half_extents;
  Random random(3);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p = random_point(shape, random, 0.03);
    Eigen::Vector3d gradient;
    const double d = shape.signed_distance(p, &gradient);
    const Eigen::Vector3d x = p - d * gradient;  // the closest point
    EXPECT_NEAR(x.cwiseQuotient(axes).squaredNorm(), 1.0, 1e-9);
    const Eigen::Vector3d normal = x.cwiseQuotient(axes.cwiseProduct(axes)).normalized();
    EXPECT_NEAR(std::abs(normal.dot(gradient)), 1.0, 1e-7) << p.transpose();
    // No surface point is closer (dense check on a fine tessellation, whose vertices lie on the surface).
    static const TriangleMesh fine = shape.tessellate(256);
    double nearest = INFINITY;
    for (int v = 0; v < fine.num_vertices(); ++v)
      nearest = std::min(nearest, (fine.vertices.row(v).transpose() - p).norm());
    EXPECT_LE(std::abs(d), nearest + 1e-12);
    EXPECT_GE(std::abs(d), nearest - 1e-3);  // the fine mesh's vertex spacing (1.2 mm) bounds the gap
  }
}

TEST(Procedural, TessellatedSignedDistanceWithinTessellationBound) {
  constexpr int kSegments = 48;
  ObjectOptions options;
  options.build_grid = false;
  for (const ProceduralShape& shape : exact_shapes()) {
    const ObjectModel model = ObjectModel::procedural(shape, kSegments, options);
    ASSERT_EQ(model.sign_rule(), SignRule::kPseudoNormal)
        << shape.describe() << ": " << model.sign_rule_reason();
    const double bound = *shape.tessellation_bound(kSegments);
    const bool convex = shape.type != ProceduralType::kTorus;
    Random random(5);
    const SurfaceSamples near = model.sample_surface(400, random);
    int inside = 0, outside = 0;
    double worst = 0.0;
    for (int i = 0; i < 1200; ++i) {
      // A third each: uniform in the padded box (mostly outside), inside by rejection, near the surface.
      Eigen::Vector3d p;
      if (i % 3 == 0) {
        p = random_point(shape, random, 0.02);
      } else if (i % 3 == 1) {
        do p = random_point(shape, random, 0.0);
        while (shape.signed_distance(p) > 0);
      } else {
        p = near.points.row(i / 3).transpose() +
            random.uniform(-0.002, 0.002) * near.normals.row(i / 3).transpose();
      }
      const double exact = shape.signed_distance(p), mesh = model.signed_distance(p);
      (exact < 0 ? inside : outside)++;
      worst = std::max(worst, std::abs(mesh - exact));
      EXPECT_LE(std::abs(mesh - exact), bound + 1e-12) << shape.describe() << " at " << p.transpose();
      // An inscribed convex polytope: the mesh's distance is never below the true one.
      if (convex) EXPECT_GE(mesh, exact - 1e-12) << shape.describe();
    }
    EXPECT_GT(inside, 300);
    EXPECT_GT(outside, 300);
    RecordProperty(to_string(shape.type), std::to_string(worst) + " <= " + std::to_string(bound));
  }
}

TEST(Procedural, MeshGradientMatchesFiniteDifferences) {
  ObjectOptions options;
  options.build_grid = false;
  for (const ProceduralShape& shape : exact_shapes()) {
    const ObjectModel model = ObjectModel::procedural(shape, 32, options);
    Random random(9);
    int checked = 0;
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d p = random_point(shape, random, 0.02);
      Eigen::Vector3d gradient;
      const double d = model.signed_distance(p, &gradient);
      if (std::abs(d) < 1e-4) continue;
      const auto value = [&](const Eigen::VectorXd& x) {
        return Eigen::VectorXd::Constant(1, model.signed_distance(Eigen::Vector3d(x)));
      };
      const DerivativeCheckResult check = check_derivatives(value, p, gradient.transpose(), 1e-7);
      // The mesh distance is smooth except on its medial set, which random points avoid almost surely.
      EXPECT_LT(check.worst_relative_error, 1e-4)
          << shape.describe() << " at " << p.transpose() << ": " << check.describe();
      ++checked;
    }
    EXPECT_GT(checked, 150);
  }
}

TEST(Procedural, SuperquadricSignMatchesItsImplicitFunction) {
  const ProceduralShape shape = ProceduralShape::superquadric({0.05, 0.04, 0.03}, 0.6, 0.8);
  ObjectOptions options;
  options.build_grid = false;
  const ObjectModel model = ObjectModel::procedural(shape, 96, options);
  Random random(2);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p = random_point(shape, random, 0.01);
    const double radial = shape.signed_distance(p);
    if (std::abs(radial) < 0.002) continue;  // within the tessellation error of the surface
    EXPECT_EQ(model.signed_distance(p) < 0, radial < 0) << p.transpose();
    // The radial distance is a path to a surface point: no shorter than the true distance.
    EXPECT_LE(std::abs(model.signed_distance(p)), std::abs(radial) + 0.002);
  }
}

TEST(Procedural, MassPropertiesOfMeshesMatchClosedForms) {
  // Box: exact. Sphere and cylinder: inscribed meshes, errors of order (pi / segments)^2.
  const ProceduralShape box = ProceduralShape::box({0.1, 0.06, 0.04});
  const MassProperties box_mesh = mesh_mass_properties(box.tessellate());
  const MassProperties box_exact = *box.mass_properties();
  EXPECT_NEAR(box_mesh.volume, 0.1 * 0.06 * 0.04, 1e-15);
  EXPECT_LT((box_mesh.unit_inertia - box_exact.unit_inertia).norm(), 1e-15);
  EXPECT_LT(box_mesh.center_of_mass.norm(), 1e-15);
  const double m = 500 * 0.1 * 0.06 * 0.04;
  EXPECT_NEAR(box_exact.inertia(500)(0, 0), m / 12 * (0.06 * 0.06 + 0.04 * 0.04), 1e-15);

  for (const ProceduralShape& shape :
       {ProceduralShape::sphere(0.05), ProceduralShape::cylinder(0.03, 0.12),
        ProceduralShape::capsule(0.02, 0.05), ProceduralShape::ellipsoid({0.05, 0.03, 0.02}),
        ProceduralShape::torus(0.05, 0.015)}) {
    const MassProperties mesh = mesh_mass_properties(shape.tessellate(256));
    const MassProperties exact = *shape.mass_properties();
    const double tolerance = 3.0 * std::pow(kPi / 256, 2) * 2;  // relative, second order in the segment angle
    EXPECT_NEAR(mesh.volume / exact.volume, 1.0, tolerance) << shape.describe();
    EXPECT_LT(mesh.center_of_mass.norm(), 1e-12) << shape.describe();
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(mesh.unit_inertia(a, a) / exact.unit_inertia(a, a), 1.0, 2 * tolerance) << shape.describe();
    EXPECT_LT((mesh.unit_inertia - Eigen::Matrix3d(mesh.unit_inertia.diagonal().asDiagonal())).norm(),
              1e-9 * exact.unit_inertia.norm());
  }
  // Closed forms checked by hand: sphere I = 2/5 m r^2, cylinder I_zz = m r^2 / 2, I_xx = m (3 r^2 + L^2)
  // / 12.
  const MassProperties sphere = *ProceduralShape::sphere(0.05).mass_properties();
  EXPECT_NEAR(sphere.mass(500), 500 * 4.0 / 3.0 * kPi * std::pow(0.05, 3), 1e-15);
  EXPECT_NEAR(sphere.inertia(500)(1, 1), 0.4 * sphere.mass(500) * 0.05 * 0.05, 1e-15);
  const MassProperties cylinder = *ProceduralShape::cylinder(0.03, 0.12).mass_properties();
  const double mc = cylinder.mass(500);
  EXPECT_NEAR(cylinder.inertia(500)(2, 2), 0.5 * mc * 0.03 * 0.03, 1e-15);
  EXPECT_NEAR(cylinder.inertia(500)(0, 0), mc * (3 * 0.03 * 0.03 + 0.12 * 0.12) / 12, 1e-15);
}

TEST(Procedural, ObjectModelMassAndCentring) {
  ObjectOptions options;
  options.build_grid = false;
  const ObjectModel box = ObjectModel::procedural(ProceduralShape::box({0.1, 0.06, 0.04}), 64, options);
  EXPECT_EQ(box.mass_source(), MassSource::kMesh);
  EXPECT_NEAR(box.mass_properties().mass(500), 500 * 0.1 * 0.06 * 0.04, 1e-14);
  EXPECT_EQ(box.convex_pieces().source, ConvexPieceSource::kConvexHull);
  EXPECT_NEAR(box.pieces_mass_properties().volume, 0.1 * 0.06 * 0.04, 1e-12);
}

TEST(Procedural, ParseAndRejectBadParameters) {
  EXPECT_EQ(ProceduralShape::parse("sphere:0.05").radius, 0.05);
  EXPECT_EQ(ProceduralShape::parse("box:0.1,0.2,0.3").half_extents, Eigen::Vector3d(0.05, 0.1, 0.15));
  EXPECT_EQ(ProceduralShape::parse("torus:0.05,0.01").major_radius, 0.05);
  EXPECT_THROW(ProceduralShape::parse("sphere:-1"), InputError);
  EXPECT_THROW(ProceduralShape::parse("sphere:abc"), InputError);
  EXPECT_THROW(ProceduralShape::parse("box:1,2"), InputError);
  EXPECT_THROW(ProceduralShape::parse("blob:1"), InputError);
  EXPECT_THROW(ProceduralShape::torus(0.01, 0.02), InputError);
  EXPECT_THROW(ProceduralShape::superquadric({1, 1, 1}, 3.0, 1.0), InputError);
}

}  // namespace
}  // namespace dexsynth
