#include "dexsynth/geometry/mass_properties.h"

#include <Eigen/Geometry>

namespace dexsynth {

MassProperties MassProperties::translated(const Eigen::Vector3d& offset) const {
  MassProperties out = *this;
  out.center_of_mass += offset;
  return out;
}

MassProperties mesh_mass_properties(const TriangleMesh& mesh) {
  MassProperties out;
  if (mesh.num_faces() == 0) return out;
  // Tetrahedra from a reference point inside the bounds keep the sums small (less cancellation).
  const Eigen::Vector3d reference = 0.5 * (mesh.min_corner() + mesh.max_corner());
  double volume = 0.0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // integral of x x^T about `reference`
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)).transpose() - reference;
    const Eigen::Vector3d b = mesh.vertices.row(mesh.faces(f, 1)).transpose() - reference;
    const Eigen::Vector3d c = mesh.vertices.row(mesh.faces(f, 2)).transpose() - reference;
    const double v = a.dot(b.cross(c)) / 6.0;
    const Eigen::Vector3d sum = a + b + c;
    volume += v;
    first += v * sum / 4.0;
    second += v / 20.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + sum * sum.transpose());
  }
  out.volume = volume;
  if (volume == 0.0) return out;
  const Eigen::Vector3d com = first / volume;
  const Eigen::Matrix3d central = second - volume * com * com.transpose();
  out.center_of_mass = com + reference;
  out.unit_inertia = central.trace() * Eigen::Matrix3d::Identity() - central;
  return out;
}

MassProperties combine_mass_properties(const std::vector<MassProperties>& pieces) {
  MassProperties out;
  for (const MassProperties& piece : pieces) {
    out.volume += piece.volume;
    out.center_of_mass += piece.volume * piece.center_of_mass;
  }
  if (out.volume == 0.0) return out;
  out.center_of_mass /= out.volume;
  for (const MassProperties& piece : pieces) {
    // Parallel-axis theorem from each piece's centre to the union's.
    const Eigen::Vector3d d = piece.center_of_mass - out.center_of_mass;
    out.unit_inertia += piece.unit_inertia +
                        piece.volume * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
  }
  return out;
}

}  // namespace dexsynth
