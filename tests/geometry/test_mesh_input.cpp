// Mesh files in every supported format, bad input with clear errors, and the clean-up steps.

#include <cstring>
#include <fstream>
#include <iterator>
#include <system_error>

#include <gtest/gtest.h>

#include "dexsynth/core/error.h"
#include "dexsynth/geometry/mesh_repair.h"
#include "dexsynth/geometry/object_model.h"
#include "dexsynth/geometry/procedural.h"

namespace dexsynth {
namespace {

std::filesystem::path write_file(const std::string& name, const std::string& contents) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / ("dexsynth_geometry_" + name);
  std::ofstream(path, std::ios::binary) << contents;
  return path;
}

// A tetrahedron with outward faces: volume 1/6 of the unit corner.
const char* kTetraObj =
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
    "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

std::string binary_stl(const TriangleMesh& mesh) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / "dexsynth_geometry_written.stl";
  write_binary_stl(mesh, path);
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string ascii_stl(const TriangleMesh& mesh) {
  std::string out = "solid tetra\n";
  for (int f = 0; f < mesh.num_faces(); ++f) {
    out += " facet normal 0 0 0\n  outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d v = mesh.vertices.row(mesh.faces(f, k));
      out += "   vertex " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " +
             std::to_string(v.z()) + "\n";
    }
    out += "  endloop\n endfacet\n";
  }
  return out + "endsolid tetra\n";
}

std::string ascii_ply(const TriangleMesh& mesh) {
  std::string out = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(mesh.num_vertices()) +
                    "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                    std::to_string(mesh.num_faces()) +
                    "\nproperty list uchar int vertex_indices\nend_header\n";
  for (int v = 0; v < mesh.num_vertices(); ++v)
    out += std::to_string(mesh.vertices(v, 0)) + " " + std::to_string(mesh.vertices(v, 1)) + " " +
           std::to_string(mesh.vertices(v, 2)) + "\n";
  for (int f = 0; f < mesh.num_faces(); ++f)
    out += "3 " + std::to_string(mesh.faces(f, 0)) + " " + std::to_string(mesh.faces(f, 1)) + " " +
           std::to_string(mesh.faces(f, 2)) + "\n";
  return out;
}

ObjectOptions quick() {
  ObjectOptions options;
  options.build_grid = false;
  return options;
}

/// The message of the InputError `load` throws (fails the test when it throws nothing).
std::string error_of(const std::function<void()>& load) {
  try {
    load();
  } catch (const InputError& error) {
    return error.what();
  }
  ADD_FAILURE() << "no InputError";
  return {};
}

TEST(MeshInput, EveryFormatGivesTheSameSolid) {
  const TriangleMesh tetra = load_mesh(write_file("tetra.obj", kTetraObj));
  for (const auto& [name, contents] :
       std::vector<std::pair<std::string, std::string>>{{"tetra.obj", kTetraObj},
                                                        {"tetra_binary.stl", binary_stl(tetra)},
                                                        {"tetra_ascii.stl", ascii_stl(tetra)},
                                                        {"tetra.ply", ascii_ply(tetra)}}) {
    const ObjectModel model = ObjectModel::from_mesh_file(write_file(name, contents), quick());
    EXPECT_EQ(model.mesh().num_faces(), 4) << name;
    EXPECT_EQ(model.mesh().num_vertices(), 4) << name;  // STL repeats vertices: merged
    EXPECT_TRUE(model.report().watertight()) << name;
    EXPECT_NEAR(model.mass_properties().volume, 1.0 / 6.0, 1e-6) << name;
    EXPECT_NEAR(model.signed_distance(Eigen::Vector3d(0.1, 0.1, 0.1)), -0.1, 1e-6) << name;
    EXPECT_NEAR(model.signed_distance(Eigen::Vector3d(-1, 0.2, 0.2)), 1.0, 1e-6) << name;
  }
  // Scale in metres: a file in millimetres.
  ObjectOptions millimetres = quick();
  millimetres.scale.setConstant(0.001);
  EXPECT_NEAR(ObjectModel::from_mesh_file(write_file("tetra_mm.obj", kTetraObj), millimetres)
                  .mass_properties()
                  .volume,
              1e-9 / 6.0, 1e-18);
}

// write_binary_stl read back by assimp (not by dexsynth's code): the same triangles at float precision, in
// the same winding (face normals point out: the enclosed volume stays positive), and a clear error when
// the file cannot be written.
TEST(MeshInput, WrittenBinaryStlReadsBackThroughAssimp) {
  const TriangleMesh torus =
      ObjectModel::procedural(ProceduralShape::parse("torus:0.05,0.015"), 24, quick()).mesh();
  const std::filesystem::path path = std::filesystem::temp_directory_path() / "dexsynth_geometry_torus.stl";
  write_binary_stl(torus, path);
  EXPECT_EQ(std::filesystem::file_size(path), 84u + 50u * torus.num_faces());
  const TriangleMesh back = load_mesh(path);
  ASSERT_EQ(back.num_faces(), torus.num_faces());
  double max_error = 0.0;
  for (int f = 0; f < torus.num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      max_error =
          std::max(max_error, (back.vertices.row(back.faces(f, k)) - torus.vertices.row(torus.faces(f, k)))
                                  .cwiseAbs()
                                  .maxCoeff());
  EXPECT_LT(max_error, 1e-8);  // float32 of values under 0.07 m
  EXPECT_NEAR(back.surface_area(), torus.surface_area(), 1e-6 * torus.surface_area());
  EXPECT_NEAR(ObjectModel::from_mesh(back, "torus back", quick()).mass_properties().volume,
              ObjectModel::from_mesh(torus, "torus", quick()).mass_properties().volume, 1e-9);
  EXPECT_THROW(write_binary_stl(torus, "/nonexistent-folder/torus.stl"), std::system_error);
}

TEST(MeshInput, ObjGroupsArePieces) {
  const std::string two =
      std::string("o first\n") + kTetraObj +
      "o second\nv 2 0 0\nv 3 0 0\nv 2 1 0\nv 2 0 1\nf 5 7 6\nf 5 6 8\nf 5 8 7\nf 6 7 8\n";
  const std::filesystem::path path = write_file("two.obj", two);
  EXPECT_EQ(load_mesh_pieces(path).size(), 2u);
  const ObjectModel model = ObjectModel::from_mesh_file(path, quick());
  EXPECT_EQ(model.num_file_pieces(), 2);
  EXPECT_EQ(model.report().components, 2);
  EXPECT_NEAR(model.mass_properties().volume, 2.0 / 6.0, 1e-12);
}

TEST(MeshInput, ObjWithDanglingTextureIndicesLoads) {
  // As in the YCB meshes: faces name texture coordinates and normals that the file does not define.
  const std::filesystem::path path =
      write_file("dangling.obj",
                 "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1/1/1 3/3/3 2/2/2\nf 1/1/1 2/2/2 4/4/4\n"
                 "f 1/1/1 4/4/4 3/3/3\nf 2/2/2 3/3/3 4/4/4\n");
  EXPECT_NEAR(ObjectModel::from_mesh_file(path, quick()).mass_properties().volume, 1.0 / 6.0, 1e-12);
}

TEST(MeshInput, BadInputGivesClearErrors) {
  const std::filesystem::path missing = std::filesystem::temp_directory_path() / "dexsynth_no_such_mesh.obj";
  std::string message = error_of([&] { ObjectModel::from_mesh_file(missing); });
  EXPECT_NE(message.find(missing.string()), std::string::npos) << message;
  EXPECT_NE(message.find("not found"), std::string::npos) << message;

  const std::filesystem::path empty = write_file("empty.stl", "");
  message = error_of([&] { ObjectModel::from_mesh_file(empty); });
  EXPECT_NE(message.find(empty.string()), std::string::npos) << message;
  EXPECT_NE(message.find("empty"), std::string::npos) << message;

  const std::filesystem::path unknown =
      write_file("mesh.xyz", "this is not a mesh format anyone knows\n1 2 3\n");
  message = error_of([&] { ObjectModel::from_mesh_file(unknown); });
  EXPECT_NE(message.find(unknown.string()), std::string::npos) << message;
  EXPECT_NE(message.find("cannot be read"), std::string::npos) << message;

  const std::filesystem::path nan_vertex = write_file("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  message = error_of([&] { ObjectModel::from_mesh_file(nan_vertex); });
  EXPECT_NE(message.find(nan_vertex.string()), std::string::npos) << message;
  EXPECT_NE(message.find("not finite"), std::string::npos) << message;

  const std::filesystem::path out_of_range = write_file("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  message = error_of([&] { ObjectModel::from_mesh_file(out_of_range); });
  EXPECT_NE(message.find(out_of_range.string()), std::string::npos) << message;
  EXPECT_NE(message.find("vertex 9"), std::string::npos) << message;

  const std::filesystem::path flat =
      write_file("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3\nf 2 3 4\n");
  message = error_of([&] { ObjectModel::from_mesh_file(flat); });
  EXPECT_NE(message.find(flat.string()), std::string::npos) << message;
  EXPECT_NE(message.find("degenerate"), std::string::npos) << message;

  const std::filesystem::path no_faces = write_file("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  message = error_of([&] { ObjectModel::from_mesh_file(no_faces); });
  EXPECT_NE(message.find(no_faces.string()), std::string::npos) << message;

  // In memory: the same rules, named after the mesh.
  TriangleMesh bad = load_mesh(write_file("tetra2.obj", kTetraObj));
  bad.vertices(2, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(error_of([&] { ObjectModel::from_mesh(bad, "my mesh"); }).find("my mesh"), std::string::npos);
  bad = load_mesh(write_file("tetra3.obj", kTetraObj));
  bad.faces(1, 2) = 17;
  EXPECT_NE(error_of([&] { ObjectModel::from_mesh(bad, "my mesh"); }).find("vertex 17"), std::string::npos);
}

TriangleMesh tetrahedron() {
  TriangleMesh tetra;
  tetra.vertices.resize(4, 3);
  tetra.vertices << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  tetra.faces.resize(4, 3);
  tetra.faces << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  return tetra;
}

TEST(MeshRepair, WeldsDropsAndOrients) {
  const TriangleMesh tetra = tetrahedron();
  // Unshare every vertex (as STL stores them), flip one face, duplicate one, add a degenerate one.
  TriangleMesh soup;
  soup.vertices.resize(3 * 6, 3);
  soup.faces.resize(6, 3);
  for (int f = 0; f < 4; ++f)
    for (int k = 0; k < 3; ++k) {
      soup.vertices.row(3 * f + k) = tetra.vertices.row(tetra.faces(f, k));
      soup.faces(f, k) = 3 * f + k;
    }
  std::swap(soup.faces(2, 1), soup.faces(2, 2));  // wound the wrong way
  soup.vertices.middleRows(12, 3) = soup.vertices.middleRows(0, 3);
  soup.faces.row(4) << 12, 13, 14;  // a duplicate of face 0
  soup.vertices.row(15) = soup.vertices.row(0);
  soup.vertices.row(16) = soup.vertices.row(0);
  soup.vertices.row(17) = soup.vertices.row(1);
  soup.faces.row(5) << 15, 16, 17;  // degenerate after welding
  MeshReport report;
  const TriangleMesh clean = repair_mesh(soup, RepairOptions{}, report);
  EXPECT_EQ(clean.num_vertices(), 4);
  EXPECT_EQ(clean.num_faces(), 4);
  EXPECT_EQ(report.merged_vertices, 14);
  EXPECT_EQ(report.duplicate_faces, 1);
  EXPECT_EQ(report.degenerate_faces, 1);
  EXPECT_EQ(report.flipped_faces, 1);
  EXPECT_TRUE(report.watertight());
  EXPECT_NEAR(signed_mesh_volume(clean), 1.0 / 6.0, 1e-12);

  // An inside-out closed mesh is turned outwards.
  TriangleMesh inverted = tetra;
  for (int f = 0; f < 4; ++f) std::swap(inverted.faces(f, 1), inverted.faces(f, 2));
  const TriangleMesh outward = repair_mesh(inverted, RepairOptions{}, report);
  EXPECT_EQ(report.flipped_faces, 4);
  EXPECT_NEAR(signed_mesh_volume(outward), 1.0 / 6.0, 1e-12);
  TriangleMesh broken = tetra;
  broken.faces(0, 0) = 9;
  EXPECT_THROW(repair_mesh(broken, RepairOptions{}, report), InputError);

  // Near-miss vertices weld only with a tolerance.
  TriangleMesh cracked = tetra;
  cracked.vertices.conservativeResize(5, 3);
  cracked.vertices.row(4) = cracked.vertices.row(3) + Eigen::RowVector3d(1e-9, 0, 0);
  cracked.faces(3, 2) = 4;
  repair_mesh(cracked, RepairOptions{}, report);
  EXPECT_GT(report.boundary_edges, 0);
  RepairOptions weld;
  weld.weld_tolerance = 1e-8;
  repair_mesh(cracked, weld, report);
  EXPECT_EQ(report.boundary_edges, 0);
  EXPECT_TRUE(report.watertight());

  // A hole: reported, and the model then signs by winding number.
  TriangleMesh open = tetra;
  open.faces.conservativeResize(3, 3);
  ObjectOptions options = quick();
  const ObjectModel model = ObjectModel::from_mesh(open, "open tetra", options);
  EXPECT_EQ(model.report().boundary_edges, 3);
  EXPECT_EQ(model.sign_rule(), SignRule::kWindingNumber);
  EXPECT_LT(model.signed_distance(Eigen::Vector3d(0.1, 0.1, 0.1)), 0.0);  // w = 3/4 of the closed solid's 1
  EXPECT_GT(model.signed_distance(Eigen::Vector3d(1, 1, 1)), 0.0);
  options.open_mesh = OpenMeshPolicy::kRefuse;
  const std::string message = error_of([&] { ObjectModel::from_mesh(open, "open tetra", options); });
  EXPECT_NE(message.find("open tetra"), std::string::npos) << message;
  EXPECT_NE(message.find("3 boundary edges"), std::string::npos) << message;
}

TEST(MeshRepair, SelfIntersectionsAreFoundAndChangeTheSignRule) {
  // Two overlapping tetrahedra in one mesh: closed, but the pseudo-normal sign would be wrong inside the
  // overlap's hidden walls, so the winding number signs it.
  const std::string two =
      std::string(kTetraObj) +
      "v 0.2 0.2 0.2\nv 1.2 0.2 0.2\nv 0.2 1.2 0.2\nv 0.2 0.2 1.2\nf 5 7 6\nf 5 6 8\nf 5 8 7\nf 6 7 8\n";
  const ObjectModel model = ObjectModel::from_mesh_file(write_file("overlap.obj", two), quick());
  EXPECT_GT(model.report().self_intersections, 0);
  EXPECT_TRUE(model.report().closed());
  EXPECT_EQ(model.sign_rule(), SignRule::kWindingNumber);
  // Inside the first tetrahedron, next to a wall of the second that lies inside the first.
  EXPECT_LT(model.signed_distance(Eigen::Vector3d(0.1, 0.1, 0.1)), 0.0);
  EXPECT_LT(model.signed_distance(Eigen::Vector3d(0.25, 0.25, 0.19)), 0.0);
  EXPECT_GT(model.signed_distance(Eigen::Vector3d(1.0, 1.0, 1.0)), 0.0);
}

}  // namespace
}  // namespace dexsynth
