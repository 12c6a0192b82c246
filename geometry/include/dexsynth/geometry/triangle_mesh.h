#pragma once
// Triangle meshes and their loading from OBJ, binary/ASCII STL (assimp, and anything else it reads) and PLY
// (dexsynth's own reader).

#include <filesystem>
#include <vector>

#include <Eigen/Core>

namespace dexsynth {

using Points3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Triangles = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;

/// An indexed triangle soup in metres. Faces are counter-clockwise seen from outside when the mesh is
/// oriented; nothing here assumes it is closed.
struct TriangleMesh {
  Points3 vertices;  ///< V x 3
  Triangles faces;   ///< F x 3, indices into `vertices`

  int num_vertices() const { return static_cast<int>(vertices.rows()); }
  int num_faces() const { return static_cast<int>(faces.rows()); }
  double surface_area() const;
  /// Unnormalised normal (twice the area) of face `face`.
  Eigen::Vector3d face_area_vector(int face) const;
  /// Axis-aligned bounds; both zero for an empty mesh.
  Eigen::Vector3d min_corner() const;
  Eigen::Vector3d max_corner() const;
};

/// Concatenates meshes into one.
TriangleMesh merge_meshes(const std::vector<TriangleMesh>& meshes);

/// Loads every mesh of a file as a separate piece (OBJ `o`/`g` groups become pieces), with the file's node
/// transforms applied and each coordinate multiplied by `scale`. Throws InputError naming the file when it
/// is missing, empty, of an unknown format, holds no triangles, has a non-finite vertex or a face index
/// out of range.
std::vector<TriangleMesh> load_mesh_pieces(const std::filesystem::path& path,
                                           const Eigen::Vector3d& scale = Eigen::Vector3d::Ones());

/// Loads a file as one mesh (all pieces merged). Same errors as load_mesh_pieces.
TriangleMesh load_mesh(const std::filesystem::path& path,
                       const Eigen::Vector3d& scale = Eigen::Vector3d::Ones());

/// Writes `mesh` as a binary STL (little-endian float32, face normals from the winding). Throws
/// std::system_error with errno's reason when the file cannot be written.
void write_binary_stl(const TriangleMesh& mesh, const std::filesystem::path& path);

}  // namespace dexsynth
