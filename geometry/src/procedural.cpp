#include "dexsynth/geometry/procedural.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <sstream>
#include <vector>

#include <Eigen/Geometry>

#include "dexsynth/core/error.h"
#include "dexsynth/geometry/mesh_repair.h"

namespace dexsynth {
namespace {

constexpr double kPi = std::numbers::pi;

bool positive(double value) { return std::isfinite(value) && value > 0.0; }

double robust_length(double a, double b) { return std::hypot(a, b); }
double robust_length(double a, double b, double c) { return std::sqrt(a * a + b * b + c * c); }

// Closest point on an ellipse / ellipsoid, after D. Eberly, "Distance from a point to an ellipse, an
// ellipsoid, or a hyperellipsoid" (2013): axes sorted e0 >= e1 (>= e2), query in the first octant,
// bisection on the root of the tangency condition.
double ellipse_root(double r0, double z0, double z1, double g) {
  const double n0 = r0 * z0;
  double s0 = z1 - 1.0, s1 = g < 0.0 ? 0.0 : robust_length(n0, z1) - 1.0, s = 0.0;
  for (int i = 0; i < 200; ++i) {
    s = 0.5 * (s0 + s1);
    if (s == s0 || s == s1) break;
    const double ratio0 = n0 / (s + r0), ratio1 = z1 / (s + 1.0);
    g = ratio0 * ratio0 + ratio1 * ratio1 - 1.0;
    if (g > 0.0)
      s0 = s;
    else if (g < 0.0)
      s1 = s;
    else
      break;
  }
  return s;
}

void closest_on_ellipse(double e0, double e1, double y0, double y1, double& x0, double& x1) {
  if (y1 > 0.0) {
    if (y0 > 0.0) {
      const double z0 = y0 / e0, z1 = y1 / e1, g = z0 * z0 + z1 * z1 - 1.0;
      if (g != 0.0) {
        const double r0 = (e0 / e1) * (e0 / e1);
        const double s = ellipse_root(r0, z0, z1, g);
        x0 = r0 * y0 / (s + r0);
        x1 = y1 / (s + 1.0);
      } else {
        x0 = y0, x1 = y1;
      }
    } else {
      x0 = 0.0, x1 = e1;
    }
  } else {
    const double numerator = e0 * y0, denominator = e0 * e0 - e1 * e1;
    if (numerator < denominator) {
      const double ratio = numerator / denominator;
      x0 = e0 * ratio;
      x1 = e1 * std::sqrt(std::max(0.0, 1.0 - ratio * ratio));
    } else {
      x0 = e0, x1 = 0.0;
    }
  }
}

double ellipsoid_root(double r0, double r1, double z0, double z1, double z2, double g) {
  const double n0 = r0 * z0, n1 = r1 * z1;
  double s0 = z2 - 1.0, s1 = g < 0.0 ? 0.0 : robust_length(n0, n1, z2) - 1.0, s = 0.0;
  for (int i = 0; i < 200; ++i) {
    s = 0.5 * (s0 + s1);
    if (s == s0 || s == s1) break;
    const double ratio0 = n0 / (s + r0), ratio1 = n1 / (s + r1), ratio2 = z2 / (s + 1.0);
    g = ratio0 * ratio0 + ratio1 * ratio1 + ratio2 * ratio2 - 1.0;
    if (g > 0.0)
      s0 = s;
    else if (g < 0.0)
      s1 = s;
    else
      break;
  }
  return s;
}

/// e0 >= e1 >= e2 > 0, y >= 0 componentwise.
Eigen::Vector3d closest_on_sorted_ellipsoid(const Eigen::Vector3d& e, const Eigen::Vector3d& y) {
  Eigen::Vector3d x;
  if (y[2] > 0.0) {
    if (y[1] > 0.0) {
      if (y[0] > 0.0) {
        const Eigen::Vector3d z = y.cwiseQuotient(e);
        const double g = z.squaredNorm() - 1.0;
        if (g != 0.0) {
          const double r0 = (e[0] / e[2]) * (e[0] / e[2]), r1 = (e[1] / e[2]) * (e[1] / e[2]);
          const double s = ellipsoid_root(r0, r1, z[0], z[1], z[2], g);
          x = Eigen::Vector3d(r0 * y[0] / (s + r0), r1 * y[1] / (s + r1), y[2] / (s + 1.0));
        } else {
          x = y;
        }
      } else {
        x[0] = 0.0;
        closest_on_ellipse(e[1], e[2], y[1], y[2], x[1], x[2]);
      }
    } else {
      x[1] = 0.0;
      if (y[0] > 0.0)
        closest_on_ellipse(e[0], e[2], y[0], y[2], x[0], x[2]);
      else
        x[0] = 0.0, x[2] = e[2];
    }
  } else {
    const double denominator0 = e[0] * e[0] - e[2] * e[2], denominator1 = e[1] * e[1] - e[2] * e[2];
    const double numerator0 = e[0] * y[0], numerator1 = e[1] * y[1];
    bool computed = false;
    if (numerator0 < denominator0 && numerator1 < denominator1) {
      const double xde0 = numerator0 / denominator0, xde1 = numerator1 / denominator1;
      const double discriminant = 1.0 - xde0 * xde0 - xde1 * xde1;
      if (discriminant > 0.0) {
        x = Eigen::Vector3d(e[0] * xde0, e[1] * xde1, e[2] * std::sqrt(discriminant));
        computed = true;
      }
    }
    if (!computed) {
      x[2] = 0.0;
      closest_on_ellipse(e[0], e[1], y[0], y[1], x[0], x[1]);
    }
  }
  return x;
}

double ellipsoid_distance(const Eigen::Vector3d& semi_axes, const Eigen::Vector3d& p,
                          Eigen::Vector3d* gradient) {
  std::array<int, 3> order{0, 1, 2};
  std::sort(order.begin(), order.end(), [&](int a, int b) { return semi_axes[a] > semi_axes[b]; });
  Eigen::Vector3d e, y;
  for (int k = 0; k < 3; ++k) e[k] = semi_axes[order[k]], y[k] = std::abs(p[order[k]]);
  const Eigen::Vector3d x_sorted = closest_on_sorted_ellipsoid(e, y);
  Eigen::Vector3d x;
  for (int k = 0; k < 3; ++k) x[order[k]] = std::copysign(x_sorted[k], p[order[k]]);
  const bool inside = p.cwiseQuotient(semi_axes).squaredNorm() < 1.0;
  const Eigen::Vector3d offset = p - x;
  const double distance = offset.norm();
  if (gradient) {
    if (distance > 1e-12 * semi_axes.maxCoeff())
      *gradient = (inside ? -1.0 : 1.0) * offset / distance;
    else
      *gradient = x.cwiseQuotient(semi_axes.cwiseProduct(semi_axes)).normalized();
  }
  return inside ? -distance : distance;
}

/// Surface of revolution about z from a profile (rho, z) running from the top pole (rho = 0) to the bottom
/// pole, `segments` around.
TriangleMesh revolve(const std::vector<Eigen::Vector2d>& profile, int segments) {
  const int rings = static_cast<int>(profile.size()) - 2;
  TriangleMesh mesh;
  mesh.vertices.resize(2 + rings * segments, 3);
  mesh.vertices.row(0) = Eigen::Vector3d(0, 0, profile.front().y());
  mesh.vertices.row(1) = Eigen::Vector3d(0, 0, profile.back().y());
  auto ring_vertex = [&](int r, int s) { return 2 + r * segments + (s % segments); };
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const double phi = 2.0 * kPi * s / segments;
      const Eigen::Vector2d& q = profile[r + 1];
      mesh.vertices.row(ring_vertex(r, s)) =
          Eigen::Vector3d(q.x() * std::cos(phi), q.x() * std::sin(phi), q.y());
    }
  mesh.faces.resize(2 * segments * rings, 3);
  int f = 0;
  for (int s = 0; s < segments; ++s) {
    mesh.faces.row(f++) << 0, ring_vertex(0, s), ring_vertex(0, s + 1);
    mesh.faces.row(f++) << 1, ring_vertex(rings - 1, s + 1), ring_vertex(rings - 1, s);
  }
  for (int r = 0; r + 1 < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      mesh.faces.row(f++) << ring_vertex(r, s), ring_vertex(r + 1, s), ring_vertex(r + 1, s + 1);
      mesh.faces.row(f++) << ring_vertex(r, s), ring_vertex(r + 1, s + 1), ring_vertex(r, s + 1);
    }
  if (signed_mesh_volume(mesh) < 0.0)
    for (int i = 0; i < mesh.num_faces(); ++i) std::swap(mesh.faces(i, 1), mesh.faces(i, 2));
  return mesh;
}

std::vector<Eigen::Vector2d> arc(double radius, double z_centre, double from, double to, int steps) {
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i <= steps; ++i) {
    const double theta = from + (to - from) * i / steps;  // polar angle from +z
    points.emplace_back(radius * std::sin(theta), z_centre + radius * std::cos(theta));
  }
  return points;
}

double signed_power(double value, double exponent) {
  return std::copysign(std::pow(std::abs(value), exponent), value);
}

/// Largest sagitta of the mesh's faces seen as chords of spheres of radius `radius` (vertices on them).
double sphere_chord_bound(const TriangleMesh& mesh, double radius, double z_min = -INFINITY,
                          double z_max = INFINITY) {
  double bound = 0.0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0));
    const Eigen::Vector3d b = mesh.vertices.row(mesh.faces(f, 1));
    const Eigen::Vector3d c = mesh.vertices.row(mesh.faces(f, 2));
    if (std::min({a.z(), b.z(), c.z()}) < z_min || std::max({a.z(), b.z(), c.z()}) > z_max) continue;
    const double la = (b - c).norm(), lb = (c - a).norm(), lc = (a - b).norm();
    const double area2 = (b - a).cross(c - a).norm();  // twice the area
    const double circumradius = la * lb * lc / (2.0 * area2);
    bound = std::max(bound, circumradius >= radius
                                ? radius
                                : radius - std::sqrt(radius * radius - circumradius * circumradius));
  }
  return bound;
}

}  // namespace

const char* to_string(ProceduralType type) {
  switch (type) {
    case ProceduralType::kSphere:
      return "sphere";
    case ProceduralType::kBox:
      return "box";
    case ProceduralType::kCylinder:
      return "cylinder";
    case ProceduralType::kCapsule:
      return "capsule";
    case ProceduralType::kEllipsoid:
      return "ellipsoid";
    case ProceduralType::kTorus:
      return "torus";
    case ProceduralType::kSuperquadric:
      return "superquadric";
  }
  return "unknown";
}

ProceduralShape ProceduralShape::sphere(double radius) {
  require_input(positive(radius), "procedural sphere: radius must be positive");
  ProceduralShape shape;
  shape.type = ProceduralType::kSphere;
  shape.radius = radius;
  return shape;
}

ProceduralShape ProceduralShape::box(const Eigen::Vector3d& size) {
  require_input(size.allFinite() && (size.array() > 0).all(),
                "procedural box: every edge length must be positive");
  ProceduralShape shape;
  shape.type = ProceduralType::kBox;
  shape.half_extents = 0.5 * size;
  return shape;
}

ProceduralShape ProceduralShape::cylinder(double radius, double length) {
  require_input(positive(radius) && positive(length),
                "procedural cylinder: radius and length must be positive");
  ProceduralShape shape;
  shape.type = ProceduralType::kCylinder;
  shape.radius = radius;
  shape.length = length;
  return shape;
}

ProceduralShape ProceduralShape::capsule(double radius, double length) {
  require_input(positive(radius) && std::isfinite(length) && length >= 0,
                "procedural capsule: radius must be positive and length non-negative");
  ProceduralShape shape;
  shape.type = ProceduralType::kCapsule;
  shape.radius = radius;
  shape.length = length;
  return shape;
}

ProceduralShape ProceduralShape::ellipsoid(const Eigen::Vector3d& semi_axes) {
  require_input(semi_axes.allFinite() && (semi_axes.array() > 0).all(),
                "procedural ellipsoid: every semi-axis must be positive");
  ProceduralShape shape;
  shape.type = ProceduralType::kEllipsoid;
  shape.half_extents = semi_axes;
  return shape;
}

ProceduralShape ProceduralShape::torus(double major_radius, double minor_radius) {
  require_input(positive(minor_radius) && positive(major_radius) && major_radius > minor_radius,
                "procedural torus: radii must be positive with major radius > minor radius");
  ProceduralShape shape;
  shape.type = ProceduralType::kTorus;
  shape.major_radius = major_radius;
  shape.radius = minor_radius;
  return shape;
}

ProceduralShape ProceduralShape::superquadric(const Eigen::Vector3d& semi_axes, double e1, double e2) {
  require_input(semi_axes.allFinite() && (semi_axes.array() > 0).all(),
                "procedural superquadric: every semi-axis must be positive");
  require_input(positive(e1) && positive(e2) && e1 <= 2.0 && e2 <= 2.0 && e1 >= 0.1 && e2 >= 0.1,
                "procedural superquadric: exponents e1, e2 must lie in [0.1, 2] (convex shapes)");
  ProceduralShape shape;
  shape.type = ProceduralType::kSuperquadric;
  shape.half_extents = semi_axes;
  shape.e1 = e1;
  shape.e2 = e2;
  return shape;
}

ProceduralShape ProceduralShape::parse(const std::string& spec) {
  const size_t colon = spec.find(':');
  require_input(
      colon != std::string::npos,
      "procedural object '" + spec + "': expected NAME:VALUES, e.g. sphere:0.05 or box:0.1,0.05,0.02");
  const std::string name = spec.substr(0, colon);
  std::vector<double> values;
  std::stringstream stream(spec.substr(colon + 1));
  for (std::string item; std::getline(stream, item, ',');) {
    size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    require_input(used == item.size() && used > 0 && std::isfinite(value),
                  "procedural object '" + spec + "': '" + item + "' is not a finite number");
    values.push_back(value);
  }
  auto expect = [&](size_t count, const char* form) {
    require_input(values.size() == count, "procedural object '" + spec + "': " + name + " takes " +
                                              std::to_string(count) + " values (" + form + ")");
  };
  // The shapes' own checks ("radius must be positive") name the spec they came from.
  auto named = [&](auto make) {
    try {
      return make();
    } catch (const InputError& error) {
      throw InputError("procedural object '" + spec + "': " + error.what());
    }
  };
  if (name == "sphere") return expect(1, "radius"), named([&] { return sphere(values[0]); });
  if (name == "box")
    return expect(3, "x,y,z edge lengths"),
           named([&] { return box(Eigen::Vector3d(values[0], values[1], values[2])); });
  if (name == "cylinder")
    return expect(2, "radius,length"), named([&] { return cylinder(values[0], values[1]); });
  if (name == "capsule")
    return expect(2, "radius,length"), named([&] { return capsule(values[0], values[1]); });
  if (name == "ellipsoid")
    return expect(3, "semi-axes a,b,c"),
           named([&] { return ellipsoid(Eigen::Vector3d(values[0], values[1], values[2])); });
  if (name == "torus")
    return expect(2, "major radius,minor radius"), named([&] { return torus(values[0], values[1]); });
  if (name == "superquadric")
    return expect(5, "a,b,c,e1,e2"), named([&] {
             return superquadric(Eigen::Vector3d(values[0], values[1], values[2]), values[3], values[4]);
           });
  throw InputError("procedural object '" + spec + "': unknown shape '" + name +
                   "' (sphere, box, cylinder, capsule, ellipsoid, torus, superquadric)");
}

std::string ProceduralShape::describe() const {
  std::ostringstream out;
  out << to_string(type) << "(";
  const Eigen::Vector3d& h = half_extents;
  switch (type) {
    case ProceduralType::kSphere:
      out << "r=" << radius;
      break;
    case ProceduralType::kBox:
      out << "size=" << 2 * h.x() << "x" << 2 * h.y() << "x" << 2 * h.z();
      break;
    case ProceduralType::kCylinder:
    case ProceduralType::kCapsule:
      out << "r=" << radius << ", length=" << length;
      break;
    case ProceduralType::kEllipsoid:
      out << "semi-axes=" << h.x() << "," << h.y() << "," << h.z();
      break;
    case ProceduralType::kTorus:
      out << "R=" << major_radius << ", r=" << radius;
      break;
    case ProceduralType::kSuperquadric:
      out << "semi-axes=" << h.x() << "," << h.y() << "," << h.z() << ", e1=" << e1 << ", e2=" << e2;
      break;
  }
  out << ")";
  return out.str();
}

Eigen::Vector3d ProceduralShape::half_bounds() const {
  switch (type) {
    case ProceduralType::kSphere:
      return Eigen::Vector3d::Constant(radius);
    case ProceduralType::kBox:
    case ProceduralType::kEllipsoid:
    case ProceduralType::kSuperquadric:
      return half_extents;
    case ProceduralType::kCylinder:
      return Eigen::Vector3d(radius, radius, 0.5 * length);
    case ProceduralType::kCapsule:
      return Eigen::Vector3d(radius, radius, 0.5 * length + radius);
    case ProceduralType::kTorus:
      return Eigen::Vector3d(major_radius + radius, major_radius + radius, radius);
  }
  return Eigen::Vector3d::Zero();
}

double ProceduralShape::signed_distance(const Eigen::Vector3d& p, Eigen::Vector3d* gradient) const {
  Eigen::Vector3d g = Eigen::Vector3d::UnitZ();
  double d = 0.0;
  switch (type) {
    case ProceduralType::kSphere: {
      const double n = p.norm();
      d = n - radius;
      if (n > 0) g = p / n;
      break;
    }
    case ProceduralType::kBox: {
      const Eigen::Vector3d q = p.cwiseAbs() - half_extents;
      const Eigen::Vector3d outside = q.cwiseMax(0.0);
      const Eigen::Vector3d sign = p.unaryExpr([](double v) { return v < 0 ? -1.0 : 1.0; });
      if (outside.squaredNorm() > 0) {
        d = outside.norm();
        g = sign.cwiseProduct(outside) / d;
      } else {
        int axis;
        d = q.maxCoeff(&axis);
        g = Eigen::Vector3d::Zero();
        g[axis] = sign[axis];
      }
      break;
    }
    case ProceduralType::kCylinder: {
      const double rho = std::hypot(p.x(), p.y());
      const Eigen::Vector2d radial =
          rho > 0 ? Eigen::Vector2d(p.x() / rho, p.y() / rho) : Eigen::Vector2d(1, 0);
      const double zs = p.z() < 0 ? -1.0 : 1.0;
      const Eigen::Vector2d q(rho - radius, std::abs(p.z()) - 0.5 * length);
      const Eigen::Vector2d outside = q.cwiseMax(0.0);
      Eigen::Vector2d g2;  // in (radial, z)
      if (outside.squaredNorm() > 0) {
        d = outside.norm();
        g2 = outside / d;
      } else if (q.x() > q.y()) {
        d = q.x(), g2 = Eigen::Vector2d(1, 0);
      } else {
        d = q.y(), g2 = Eigen::Vector2d(0, 1);
      }
      g = Eigen::Vector3d(g2.x() * radial.x(), g2.x() * radial.y(), g2.y() * zs);
      break;
    }
    case ProceduralType::kCapsule: {
      const Eigen::Vector3d axis_point(0, 0, std::clamp(p.z(), -0.5 * length, 0.5 * length));
      const Eigen::Vector3d r = p - axis_point;
      const double n = r.norm();
      d = n - radius;
      g = n > 0 ? Eigen::Vector3d(r / n) : Eigen::Vector3d::UnitX();
      break;
    }
    case ProceduralType::kEllipsoid:
      d = ellipsoid_distance(half_extents, p, &g);
      break;
    case ProceduralType::kTorus: {
      const double rho = std::hypot(p.x(), p.y());
      const Eigen::Vector2d radial =
          rho > 0 ? Eigen::Vector2d(p.x() / rho, p.y() / rho) : Eigen::Vector2d(1, 0);
      const Eigen::Vector2d q(rho - major_radius, p.z());
      const double n = q.norm();
      d = n - radius;
      const Eigen::Vector2d g2 = n > 0 ? Eigen::Vector2d(q / n) : Eigen::Vector2d(1, 0);
      g = Eigen::Vector3d(g2.x() * radial.x(), g2.x() * radial.y(), g2.y());
      break;
    }
    case ProceduralType::kSuperquadric: {
      const Eigen::Vector3d& s = half_extents;
      const double ax = std::abs(p.x() / s.x()), ay = std::abs(p.y() / s.y()), az = std::abs(p.z() / s.z());
      const double A = std::pow(ax, 2.0 / e2) + std::pow(ay, 2.0 / e2);
      const double F = std::pow(A, e2 / e1) + std::pow(az, 2.0 / e1);
      const double n = p.norm();
      if (F <= 0.0 || n == 0.0) {
        d = -half_extents.minCoeff();
        g = Eigen::Vector3d::UnitZ();
        break;
      }
      const double Fpow = std::pow(F, -0.5 * e1);
      d = n * (1.0 - Fpow);
      // dF/dx = (2/e1) A^(e2/e1 - 1) |x/a|^(2/e2 - 1) sign(x) / a; dF/dz = (2/e1) |z/c|^(2/e1 - 1) sign(z) /
      // c.
      const double Ap = A > 0 ? std::pow(A, e2 / e1 - 1.0) : 0.0;
      auto power_term = [](double v, double exponent) { return v > 0 ? std::pow(v, exponent) : 0.0; };
      const Eigen::Vector3d dF(
          2.0 / e1 * Ap * power_term(ax, 2.0 / e2 - 1.0) * (p.x() < 0 ? -1.0 : 1.0) / s.x(),
          2.0 / e1 * Ap * power_term(ay, 2.0 / e2 - 1.0) * (p.y() < 0 ? -1.0 : 1.0) / s.y(),
          2.0 / e1 * power_term(az, 2.0 / e1 - 1.0) * (p.z() < 0 ? -1.0 : 1.0) / s.z());
      g = p / n * (1.0 - Fpow) + n * 0.5 * e1 * std::pow(F, -0.5 * e1 - 1.0) * dF;
      break;
    }
  }
  if (gradient) *gradient = g;
  return d;
}

TriangleMesh ProceduralShape::tessellate(int segments) const {
  segments = std::max(segments, 8);
  const int half = segments / 2;
  switch (type) {
    case ProceduralType::kSphere:
      return revolve(arc(radius, 0.0, 0.0, kPi, half), segments);
    case ProceduralType::kEllipsoid: {
      TriangleMesh mesh = revolve(arc(1.0, 0.0, 0.0, kPi, half), segments);
      for (int v = 0; v < mesh.num_vertices(); ++v)
        mesh.vertices.row(v) = mesh.vertices.row(v).cwiseProduct(half_extents.transpose());
      return mesh;
    }
    case ProceduralType::kSuperquadric: {
      TriangleMesh mesh = revolve(arc(1.0, 0.0, 0.0, kPi, half), segments);
      for (int v = 0; v < mesh.num_vertices(); ++v) {
        const Eigen::Vector3d u = mesh.vertices.row(v);
        const double eta = std::asin(std::clamp(u.z(), -1.0, 1.0)), omega = std::atan2(u.y(), u.x());
        const double ce = signed_power(std::cos(eta), e1);
        mesh.vertices.row(v) = Eigen::Vector3d(half_extents.x() * ce * signed_power(std::cos(omega), e2),
                                               half_extents.y() * ce * signed_power(std::sin(omega), e2),
                                               half_extents.z() * signed_power(std::sin(eta), e1));
      }
      return mesh;
    }
    case ProceduralType::kCylinder: {
      const double h = 0.5 * length;
      // Caps are fans from the axis; one ring per cap edge so the side is a single band of quads.
      return revolve({{0, h}, {radius, h}, {radius, -h}, {0, -h}}, segments);
    }
    case ProceduralType::kCapsule: {
      const double h = 0.5 * length;
      std::vector<Eigen::Vector2d> profile = arc(radius, h, 0.0, 0.5 * kPi, std::max(half / 2, 2));
      std::vector<Eigen::Vector2d> bottom = arc(radius, -h, 0.5 * kPi, kPi, std::max(half / 2, 2));
      if (length > 0)
        profile.insert(profile.end(), bottom.begin(), bottom.end());
      else
        profile.insert(profile.end(), bottom.begin() + 1, bottom.end());
      return revolve(profile, segments);
    }
    case ProceduralType::kTorus: {
      const int around = segments, tube = std::max(segments / 2, 8);
      TriangleMesh mesh;
      mesh.vertices.resize(around * tube, 3);
      mesh.faces.resize(2 * around * tube, 3);
      auto index = [&](int i, int j) { return (i % around) * tube + (j % tube); };
      for (int i = 0; i < around; ++i)
        for (int j = 0; j < tube; ++j) {
          const double u = 2 * kPi * i / around, v = 2 * kPi * j / tube;
          const double rho = major_radius + radius * std::cos(v);
          mesh.vertices.row(index(i, j)) =
              Eigen::Vector3d(rho * std::cos(u), rho * std::sin(u), radius * std::sin(v));
        }
      int f = 0;
      for (int i = 0; i < around; ++i)
        for (int j = 0; j < tube; ++j) {
          mesh.faces.row(f++) << index(i, j), index(i + 1, j), index(i + 1, j + 1);
          mesh.faces.row(f++) << index(i, j), index(i + 1, j + 1), index(i, j + 1);
        }
      if (signed_mesh_volume(mesh) < 0)
        for (int i = 0; i < mesh.num_faces(); ++i) std::swap(mesh.faces(i, 1), mesh.faces(i, 2));
      return mesh;
    }
    case ProceduralType::kBox: {
      TriangleMesh mesh;
      const Eigen::Vector3d& h = half_extents;
      mesh.vertices.resize(8, 3);
      for (int i = 0; i < 8; ++i)
        mesh.vertices.row(i) =
            Eigen::Vector3d((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z());
      mesh.faces.resize(12, 3);
      mesh.faces << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6,
          1, 3, 5, 3, 7, 5;
      return mesh;
    }
  }
  return {};
}

std::optional<double> ProceduralShape::tessellation_bound(int segments) const {
  segments = std::max(segments, 8);
  const double side_sagitta = radius * (1.0 - std::cos(kPi / segments));
  switch (type) {
    case ProceduralType::kBox:
      return 0.0;
    case ProceduralType::kSphere:
      return sphere_chord_bound(tessellate(segments), radius);
    case ProceduralType::kCylinder:
      return side_sagitta;
    case ProceduralType::kCapsule: {
      const TriangleMesh mesh = tessellate(segments);
      const double h = 0.5 * length, eps = 1e-12;
      TriangleMesh top = mesh, bottom = mesh;
      top.vertices.col(2).array() -= h;
      bottom.vertices.col(2).array() += h;
      return std::max({side_sagitta, sphere_chord_bound(top, radius, -eps, INFINITY),
                       sphere_chord_bound(bottom, radius, -INFINITY, eps)});
    }
    case ProceduralType::kEllipsoid: {
      // Chords of a convex surface whose radii of curvature are at least a_min^2 / a_max sag no more than
      // chords of that sphere.
      const double smallest_radius =
          half_extents.minCoeff() * half_extents.minCoeff() / half_extents.maxCoeff();
      return sphere_chord_bound(tessellate(segments), smallest_radius);
    }
    case ProceduralType::kTorus:
      return sphere_chord_bound(tessellate(segments), radius);
    case ProceduralType::kSuperquadric:
      return std::nullopt;
  }
  return std::nullopt;
}

std::optional<MassProperties> ProceduralShape::mass_properties() const {
  MassProperties out;
  Eigen::Vector3d diagonal = Eigen::Vector3d::Zero();
  switch (type) {
    case ProceduralType::kSphere:
      out.volume = 4.0 / 3.0 * kPi * std::pow(radius, 3);
      diagonal.setConstant(0.4 * out.volume * radius * radius);
      break;
    case ProceduralType::kBox: {
      const Eigen::Vector3d s = 2.0 * half_extents;
      out.volume = s.prod();
      diagonal = out.volume / 12.0 *
                 Eigen::Vector3d(s.y() * s.y() + s.z() * s.z(), s.x() * s.x() + s.z() * s.z(),
                                 s.x() * s.x() + s.y() * s.y());
      break;
    }
    case ProceduralType::kCylinder: {
      out.volume = kPi * radius * radius * length;
      const double lateral = out.volume * (3 * radius * radius + length * length) / 12.0;
      diagonal = Eigen::Vector3d(lateral, lateral, 0.5 * out.volume * radius * radius);
      break;
    }
    case ProceduralType::kCapsule: {
      const double r = radius, L = length;
      const double cylinder = kPi * r * r * L, hemisphere = 2.0 / 3.0 * kPi * r * r * r;
      out.volume = cylinder + 2 * hemisphere;
      const double offset = 0.5 * L + 3.0 * r / 8.0;  // hemisphere centroid from the centre
      const double lateral = cylinder * (3 * r * r + L * L) / 12.0 +
                             2 * (83.0 / 320.0 * hemisphere * r * r + hemisphere * offset * offset);
      diagonal = Eigen::Vector3d(lateral, lateral, 0.5 * cylinder * r * r + 2 * 0.4 * hemisphere * r * r);
      break;
    }
    case ProceduralType::kEllipsoid: {
      const Eigen::Vector3d& a = half_extents;
      out.volume = 4.0 / 3.0 * kPi * a.prod();
      diagonal = out.volume / 5.0 *
                 Eigen::Vector3d(a.y() * a.y() + a.z() * a.z(), a.x() * a.x() + a.z() * a.z(),
                                 a.x() * a.x() + a.y() * a.y());
      break;
    }
    case ProceduralType::kTorus: {
      const double R = major_radius, r = radius;
      out.volume = 2.0 * kPi * kPi * R * r * r;
      const double lateral = out.volume * (0.5 * R * R + 5.0 / 8.0 * r * r);
      diagonal = Eigen::Vector3d(lateral, lateral, out.volume * (R * R + 0.75 * r * r));
      break;
    }
    case ProceduralType::kSuperquadric:
      return std::nullopt;
  }
  out.unit_inertia = diagonal.asDiagonal();
  return out;
}

}  // namespace dexsynth
