#include "dexsynth/geometry/triangle_mesh.h"

#include <Eigen/Geometry>

#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <unordered_map>

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include "dexsynth/core/error.h"
#include "mesh_file_detail.h"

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

namespace detail {

constexpr double kMaxCoordinate = 1e6;

bool is_usable_vertex(const Eigen::Vector3d& vertex) {
  return vertex.allFinite() && vertex.cwiseAbs().maxCoeff() <= kMaxCoordinate;
}

void throw_unusable_vertex(const Eigen::Vector3d& vertex, const std::string& what) {
  require_input(vertex.allFinite(), what + " is not finite (NaN or infinity)");
  std::ostringstream text;
  text << what << " at (" << vertex.x() << ", " << vertex.y() << ", " << vertex.z() << ") is beyond +-"
       << kMaxCoordinate << " (a corrupt file, or wrong units)";
  throw InputError(text.str());
}

}  // namespace detail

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
      detail::require_usable_vertex(piece.vertices.row(v).transpose(), [&] {
        return "mesh '" + file + "': vertex " + std::to_string(v) + " of piece '" + source.mName.C_Str() +
               "'";
      });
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

/// A small OBJ reader for files assimp refuses, such as the YCB meshes whose faces name texture coordinates
/// (f v/vt/vn) after the vt lines were stripped: reads `v` and `f` (vertex indices only, polygons as fans),
/// and starts a piece at every `o` or `g`.
std::vector<TriangleMesh> read_obj_vertices_and_faces(const std::filesystem::path& path,
                                                      const Eigen::Vector3d& scale) {
  const std::string file = path.string();
  std::ifstream in(path);
  require_input(in.good(), "mesh '" + file + "': cannot open the file");
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::vector<std::array<int, 3>>> piece_faces(1);
  std::vector<std::string> piece_names(1, "default");
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    std::istringstream fields(line);
    std::string tag;
    if (!(fields >> tag)) continue;
    const std::string where = "mesh '" + file + "': line " + std::to_string(line_number);
    if (tag == "v") {
      Eigen::Vector3d p;
      require_input(static_cast<bool>(fields >> p.x() >> p.y() >> p.z()),
                    where + ": 'v' needs three numbers");
      p = p.cwiseProduct(scale);
      detail::require_usable_vertex(p, [&] { return where + ": vertex " + std::to_string(vertices.size()); });
      vertices.push_back(p);
    } else if (tag == "o" || tag == "g") {
      if (!piece_faces.back().empty()) piece_faces.emplace_back(), piece_names.emplace_back();
      std::getline(fields, piece_names.back());
    } else if (tag == "f") {
      std::vector<int> polygon;
      for (std::string corner; fields >> corner;) {
        long index = 0;
        try {
          index = std::stol(corner.substr(0, corner.find('/')));
        } catch (const std::exception&) {
          throw InputError(where + ": face corner '" + corner + "' is not a vertex index");
        }
        const long count = static_cast<long>(vertices.size());
        const long resolved = index > 0 ? index - 1 : count + index;
        require_input(index != 0 && resolved >= 0 && resolved < count,
                      where + ": face refers to vertex " + std::to_string(index) + " but " +
                          std::to_string(count) + " vertices are defined so far");
        polygon.push_back(static_cast<int>(resolved));
      }
      for (size_t k = 1; k + 1 < polygon.size(); ++k)
        piece_faces.back().push_back({polygon[0], polygon[k], polygon[k + 1]});
    }
  }
  std::vector<TriangleMesh> pieces;
  for (const auto& faces : piece_faces) {
    if (faces.empty()) continue;
    std::unordered_map<int, int> local;
    TriangleMesh piece;
    piece.faces.resize(static_cast<Eigen::Index>(faces.size()), 3);
    std::vector<int> order;
    for (size_t f = 0; f < faces.size(); ++f)
      for (int k = 0; k < 3; ++k) {
        auto [it, inserted] = local.emplace(faces[f][k], static_cast<int>(order.size()));
        if (inserted) order.push_back(faces[f][k]);
        piece.faces(static_cast<Eigen::Index>(f), k) = it->second;
      }
    piece.vertices.resize(static_cast<Eigen::Index>(order.size()), 3);
    for (size_t v = 0; v < order.size(); ++v)
      piece.vertices.row(static_cast<Eigen::Index>(v)) = vertices[order[v]];
    pieces.push_back(std::move(piece));
  }
  return pieces;
}

}  // namespace

std::vector<TriangleMesh> load_mesh_pieces(const std::filesystem::path& path, const Eigen::Vector3d& scale) {
  const std::string file = path.string();
  std::error_code error;
  require_input(std::filesystem::is_regular_file(path, error), "mesh '" + file + "': file not found");
  require_input(std::filesystem::file_size(path, error) > 0, "mesh '" + file + "': file is empty");
  require_input(scale.allFinite() && (scale.array() != 0.0).all(),
                "mesh '" + file + "': scale must be finite and non-zero in every axis");

  std::string extension = path.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension == ".ply") {
    std::vector<TriangleMesh> pieces = detail::read_ply(path, scale);
    require_input(!pieces.empty(), "mesh '" + file + "': contains no triangles");
    return pieces;
  }

  Assimp::Importer importer;
  // No vertex joining here: assimp's version also splits on normals and UVs, and it would reorder
  // vertices relative to the file; cleaning is the ObjectModel's job.
  // Validated before it is triangulated: assimp 5.2.5's triangulation aborts the process (ai_assert) on a
  // face without vertices, which a truncated PLY gave (fuzz_mesh_ply). Triangulating after the check
  // gives the same meshes as the two steps asked of ReadFile together.
  const aiScene* scene = importer.ReadFile(file, aiProcess_ValidateDataStructure);
  if (scene != nullptr && scene->mRootNode != nullptr) {
    for (unsigned m = 0; m < scene->mNumMeshes; ++m)
      for (unsigned f = 0; f < scene->mMeshes[m]->mNumFaces; ++f)
        require_input(scene->mMeshes[m]->mFaces[f].mNumIndices > 0 && scene->mMeshes[m]->mFaces[f].mIndices,
                      "mesh '" + file + "': face " + std::to_string(f) + " of piece '" +
                          scene->mMeshes[m]->mName.C_Str() +
                          "' has no vertices (a truncated or corrupt file)");
    scene = importer.ApplyPostProcessing(aiProcess_Triangulate);
  }
  if (scene == nullptr || scene->mRootNode == nullptr) {
    if (extension == ".obj") {
      std::vector<TriangleMesh> pieces = read_obj_vertices_and_faces(path, scale);
      require_input(!pieces.empty(), "mesh '" + file + "': contains no triangles");
      return pieces;
    }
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

void write_binary_stl(const TriangleMesh& mesh, const std::filesystem::path& path) {
  static_assert(sizeof(float) == 4 && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
                "STL stores little-endian float32: written here as the machine holds them");
  std::ofstream out(path, std::ios::binary);
  const auto fail = [&] {
    throw std::system_error(errno != 0 ? errno : EIO, std::generic_category(),
                            "writing '" + path.string() + "'");
  };
  if (!out) fail();
  char header[80] = {};
  std::strncpy(header, "dexsynth binary STL", sizeof header);
  out.write(header, sizeof header);
  const std::uint32_t count = static_cast<std::uint32_t>(mesh.num_faces());
  out.write(reinterpret_cast<const char*>(&count), 4);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d normal = mesh.face_area_vector(f).normalized();
    float record[12];
    for (int k = 0; k < 3; ++k) record[k] = static_cast<float>(std::isfinite(normal[k]) ? normal[k] : 0.0);
    for (int corner = 0; corner < 3; ++corner)
      for (int k = 0; k < 3; ++k)
        record[3 + 3 * corner + k] = static_cast<float>(mesh.vertices(mesh.faces(f, corner), k));
    out.write(reinterpret_cast<const char*>(record), sizeof record);
    const std::uint16_t attributes = 0;
    out.write(reinterpret_cast<const char*>(&attributes), 2);
  }
  out.close();
  if (!out) fail();
}

}  // namespace dexsynth
