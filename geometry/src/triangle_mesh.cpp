#include "dexsynth/geometry/triangle_mesh.h"

#include <Eigen/Geometry>

#include <cmath>
#include <string>

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include "dexsynth/core/error.h"

namespace dexsynth {

double TriangleMesh::surface_area() const {
  double area = 0.0;
  for (int f = 0; f < num_faces(); ++f) area += 0.5 * face_area_vector(f).norm();
  return area;
}

Eigen::Vector3d TriangleMesh::face_area_vector(int face) const {
  const Eigen::Vector3d a = vertices.row(faces(face, 0));
  const Eigen::Vector3d b = vertices.row(faces(face, 1));
  const Eigen::Vector3d c = vertices.row(faces(face, 2));
  return (b - a).cross(c - a);
}

Eigen::Vector3d TriangleMesh::min_corner() const {
  return num_vertices() == 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(vertices.colwise().minCoeff());
}

Eigen::Vector3d TriangleMesh::max_corner() const {
  return num_vertices() == 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(vertices.colwise().maxCoeff());
}

TriangleMesh merge_meshes(const std::vector<TriangleMesh>& meshes) {
  TriangleMesh merged;
  Eigen::Index num_vertices = 0, num_faces = 0;
  for (const TriangleMesh& mesh : meshes) {
    num_vertices += mesh.vertices.rows();
    num_faces += mesh.faces.rows();
  }
  merged.vertices.resize(num_vertices, 3);
  merged.faces.resize(num_faces, 3);
  Eigen::Index vertex_offset = 0, face_offset = 0;
  for (const TriangleMesh& mesh : meshes) {
    merged.vertices.middleRows(vertex_offset, mesh.vertices.rows()) = mesh.vertices;
    merged.faces.middleRows(face_offset, mesh.faces.rows()) =
        mesh.faces.array() + static_cast<int>(vertex_offset);
    vertex_offset += mesh.vertices.rows();
    face_offset += mesh.faces.rows();
  }
  return merged;
}

namespace {

void collect_pieces(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent_transform,
                    const Eigen::Vector3d& scale, const std::string& file,
                    std::vector<TriangleMesh>& pieces) {
  const aiMatrix4x4 transform = parent_transform * node.mTransformation;
  for (unsigned m = 0; m < node.mNumMeshes; ++m) {
    const aiMesh& source = *scene.mMeshes[node.mMeshes[m]];
    TriangleMesh piece;
    piece.vertices.resize(source.mNumVertices, 3);
    for (unsigned v = 0; v < source.mNumVertices; ++v) {
      const aiVector3D p = transform * source.mVertices[v];
      piece.vertices.row(v) = Eigen::Vector3d(p.x * scale.x(), p.y * scale.y(), p.z * scale.z());
      require_input(piece.vertices.row(v).allFinite(),
                    "mesh '" + file + "': vertex " + std::to_string(v) + " of piece '" + source.mName.C_Str() +
                        "' is not finite (NaN or infinity)");
    }
    int num_triangles = 0;
    for (unsigned f = 0; f < source.mNumFaces; ++f) num_triangles += source.mFaces[f].mNumIndices == 3;
    piece.faces.resize(num_triangles, 3);
    int row = 0;
    for (unsigned f = 0; f < source.mNumFaces; ++f) {
      const aiFace& face = source.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no surface
      for (int k = 0; k < 3; ++k) {
        require_input(face.mIndices[k] < source.mNumVertices,
                      "mesh '" + file + "': face " + std::to_string(f) + " refers to vertex " +
                          std::to_string(face.mIndices[k]) + " but the piece has " +
                          std::to_string(source.mNumVertices) + " vertices");
        piece.faces(row, k) = static_cast<int>(face.mIndices[k]);
      }
      ++row;
    }
    if (piece.num_faces() > 0) pieces.push_back(std::move(piece));
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c)
    collect_pieces(scene, *node.mChildren[c], transform, scale, file, pieces);
}

}  // namespace

std::vector<TriangleMesh> load_mesh_pieces(const std::filesystem::path& path, const Eigen::Vector3d& scale) {
  const std::string file = path.string();
  std::error_code error;
  require_input(std::filesystem::is_regular_file(path, error), "mesh '" + file + "': file not found");
  require_input(std::filesystem::file_size(path, error) > 0, "mesh '" + file + "': file is empty");
  require_input(scale.allFinite() && (scale.array() != 0.0).all(),
                "mesh '" + file + "': scale must be finite and non-zero in every axis");

  Assimp::Importer importer;
  // No vertex joining here: assimp's version also splits on normals and UVs, and it would reorder
  // vertices relative to the file; cleaning is the ObjectModel's job.
  const aiScene* scene = importer.ReadFile(file, aiProcess_Triangulate | aiProcess_ValidateDataStructure);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw InputError("mesh '" + file + "': cannot be read (" + importer.GetErrorString() + ")");
  }
  std::vector<TriangleMesh> pieces;
  aiMatrix4x4 identity;
  collect_pieces(*scene, *scene->mRootNode, identity, scale, file, pieces);
  require_input(!pieces.empty(), "mesh '" + file + "': contains no triangles");
  return pieces;
}

TriangleMesh load_mesh(const std::filesystem::path& path, const Eigen::Vector3d& scale) {
  return merge_meshes(load_mesh_pieces(path, scale));
}

}  // namespace dexsynth
