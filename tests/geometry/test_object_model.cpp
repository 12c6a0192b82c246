// ObjectModel on the real shared meshes: inside/outside against an independent ray-parity oracle,
// non-watertight meshes, the cached grid and its file, sampling, partial views, convex pieces, centring.

#include <algorithm>
#include <cmath>
#include <fstream>

#include <unistd.h>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "dexsynth/core/error.h"
#include "dexsynth/geometry/object_model.h"
#include "dexsynth/geometry/winding_number.h"
#include "test_support.h"

namespace dexsynth {
namespace {

std::vector<std::filesystem::path> shared_object_meshes() {
  std::vector<std::filesystem::path> meshes;
  const std::filesystem::path objects = testing::shared_assets() / "objects";
  for (const char* set : {"contactdb", "ycb"}) {
    if (!std::filesystem::is_directory(objects / set)) continue;
    for (const auto& entry : std::filesystem::directory_iterator(objects / set)) {
      if (!entry.is_directory()) continue;
      const std::string name = entry.path().filename().string();
      for (const char* extension : {".stl", ".obj"})
        if (std::filesystem::exists(entry.path() / (name + extension)))
          meshes.push_back(entry.path() / (name + extension));
    }
  }
  std::sort(meshes.begin(), meshes.end());
  return meshes;
}

/// Number of faces a ray from p along d crosses (Moller-Trumbore, brute force).
int crossings(const TriangleMesh& mesh, const Eigen::Vector3d& p, const Eigen::Vector3d& d) {
  int count = 0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)), b = mesh.vertices.row(mesh.faces(f, 1)),
                          c = mesh.vertices.row(mesh.faces(f, 2));
    const Eigen::Vector3d e1 = b - a, e2 = c - a, h = d.cross(e2);
    const double det = e1.dot(h);
    if (std::abs(det) < 1e-18) continue;
    const Eigen::Vector3d s = p - a;
    const double u = s.dot(h) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) / det;
    if (v < 0 || u + v > 1) continue;
    if (e2.dot(q) / det > 0) ++count;
  }
  return count;
}

/// Independent inside/outside oracle: parity of ray crossings in 9 random directions. Returns +1 (inside),
/// -1 (outside) when at least 8 of the 9 rays agree, 0 when undecided (rays through holes or edges).
int ray_oracle(const TriangleMesh& mesh, const Eigen::Vector3d& p, Random& random) {
  int inside = 0;
  for (int r = 0; r < 9; ++r) inside += crossings(mesh, p, random.unit_vector()) % 2;
  return inside >= 8 ? 1 : (inside <= 1 ? -1 : 0);
}

class SharedObject : public ::testing::TestWithParam<std::filesystem::path> {};

TEST_P(SharedObject, InsideOutsideAgreesWithRayParity) {
  ObjectOptions options;
  options.build_grid = false;
  const ObjectModel model = ObjectModel::from_mesh_file(GetParam(), options);
  const TriangleMesh& mesh = model.mesh();
  Random random(17);
  // Points known to be inside: centroids of the convex pieces and piece vertices shrunk halfway towards
  // them, kept where the ray oracle is decisive and the point is not within 1 mm of the surface.
  std::vector<Eigen::Vector3d> candidates;
  for (const TriangleMesh& piece : model.convex_pieces().pieces) {
    const Eigen::Vector3d centroid = piece.vertices.colwise().mean();
    candidates.push_back(centroid);
    for (int k = 0; k < 4; ++k)
      candidates.push_back(
          0.5 * (centroid + Eigen::Vector3d(piece.vertices.row(random.index(piece.vertices.rows())))));
  }
  // And uniform points in the bounding box.
  const Eigen::Vector3d lo = model.min_corner(), hi = model.max_corner();
  for (int i = 0; i < 60; ++i)
    candidates.emplace_back(random.uniform(lo.x(), hi.x()), random.uniform(lo.y(), hi.y()),
                            random.uniform(lo.z(), hi.z()));
  int inside = 0, outside = 0, undecided = 0;
  for (const Eigen::Vector3d& p : candidates) {
    const double d = model.signed_distance(p);
    if (std::abs(d) < 1e-3) continue;
    const int oracle = ray_oracle(mesh, p, random);
    if (oracle == 0) {
      ++undecided;
      continue;
    }
    (oracle > 0 ? inside : outside)++;
    EXPECT_EQ(d<0, oracle> 0) << GetParam().string() << " at " << p.transpose() << ": distance " << d
                              << ", winding number " << winding_number(mesh, p) << " ("
                              << to_string(model.sign_rule()) << ")";
  }
  EXPECT_GT(inside, 0) << GetParam().string() << ": no point was known to be inside";
  EXPECT_LT(undecided, static_cast<int>(candidates.size()) / 4);
  // Far outside: on a sphere around the bounding box.
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  const double radius = (hi - lo).norm();
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d p = centre + radius * random.unit_vector();
    EXPECT_GT(model.signed_distance(p), 0.4 * radius) << GetParam().string();
  }
  // The hierarchical winding number agrees with the exact sum to the accuracy documented (0.15), which
  // the sign rule's fallback to the exact sum (within 0.3 of 1/2) relies on.
  for (int i = 0; i < 10; ++i) {
    const Eigen::Vector3d& p = candidates[random.index(candidates.size())];
    EXPECT_NEAR(model.winding_number(p), winding_number(mesh, p), 0.15) << GetParam().string();
  }
}

INSTANTIATE_TEST_SUITE_P(AllSharedObjects, SharedObject, ::testing::ValuesIn(shared_object_meshes()),
                         [](const ::testing::TestParamInfo<std::filesystem::path>& info) {
                           return info.param.parent_path().parent_path().filename().string() + "_" +
                                  info.param.stem().string();
                         });

TEST(ObjectModel, EveryObjectIsFound) { EXPECT_EQ(shared_object_meshes().size(), 54u); }

TEST(ObjectModel, NonWatertightMeshesAreDiagnosedAndUseTheWindingNumber) {
  ObjectOptions options;
  options.build_grid = false;
  const std::filesystem::path contactdb = testing::shared_assets() / "objects/contactdb";
  for (const char* name : {"bowl", "camera", "phone"}) {
    const std::filesystem::path path = contactdb / name / (std::string(name) + ".stl");
    const ObjectModel model = ObjectModel::from_mesh_file(path, options);
    EXPECT_GT(model.report().boundary_edges, 0) << name;
    EXPECT_FALSE(model.report().watertight()) << name;
    EXPECT_EQ(model.sign_rule(), SignRule::kWindingNumber) << name;
    EXPECT_EQ(model.mass_source(), MassSource::kConvexPieces) << name;
    // Refusal names the file and the defect.
    ObjectOptions strict = options;
    strict.open_mesh = OpenMeshPolicy::kRefuse;
    try {
      ObjectModel::from_mesh_file(path, strict);
      ADD_FAILURE() << name << ": not refused";
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(path.string()), std::string::npos) << error.what();
      EXPECT_NE(std::string(error.what()).find("boundary edges"), std::string::npos) << error.what();
    }
  }
  // The fourth mesh the asset notes name, waterbottle, is closed once bit-identical vertices are merged;
  // whichever rule it gets, its sign is checked by SharedObject.InsideOutsideAgreesWithRayParity.
  const ObjectModel bottle = ObjectModel::from_mesh_file(contactdb / "waterbottle/waterbottle.stl", options);
  EXPECT_TRUE(bottle.report().closed());
}

TEST(ObjectModel, OpenMeshSignNearItsHoles) {
  // A bowl's holes: points straddling the open rim are classified by the winding number, which tends to
  // 1/2 at the hole; away from the rim the answer is the ray-parity one (checked above). Here: the region
  // just inside the bowl's wall is inside, the cavity above the floor is outside.
  ObjectOptions options;
  options.build_grid = false;
  const ObjectModel bowl =
      ObjectModel::from_mesh_file(testing::shared_assets() / "objects/contactdb/bowl/bowl.stl", options);
  Random random(4);
  const SurfaceSamples samples = bowl.sample_surface(400, random);
  int agree = 0, total = 0;
  for (int i = 0; i < 400; ++i) {
    const Eigen::Vector3d p = samples.points.row(i).transpose() - 0.0005 * samples.normals.row(i).transpose();
    const Eigen::Vector3d q = samples.points.row(i).transpose() + 0.0005 * samples.normals.row(i).transpose();
    ++total;
    agree += bowl.signed_distance(p) < 0 && bowl.signed_distance(q) > 0;
  }
  // Half a millimetre in and out along the normal flips the sign except at a few points near the holes.
  EXPECT_GT(agree, 0.97 * total);
}

TEST(ObjectModel, CachedGridErrorNearTheSurface) {
  // Default resolution on two shared objects (the table for every object is in docs/GEOMETRY.md).
  for (const char* relative :
       {"objects/contactdb/knife/knife.stl", "objects/contactdb/spheresmall/spheresmall.stl"}) {
    const ObjectModel model = ObjectModel::from_mesh_file(testing::shared_assets() / relative);
    const GridErrorStats stats = measure_grid_error(model, 3000, 0.005, 1);
    EXPECT_GT(stats.points, 2500);
    EXPECT_LT(stats.median_error, 0.5e-3) << relative;
    EXPECT_LT(stats.max_error, 2e-3) << relative;
    EXPECT_LT(stats.median_gradient_degrees, 5.0) << relative;
  }
}

// The solid united with its pieces: for a torus the one piece is its convex hull, which contains the torus,
// so the union's signed distance is the hull's own, computed independently by a model of the hull mesh
// (the mesh query, not the pieces' planes and trees). The hole, outside the torus, is inside the union.
TEST(ObjectModel, SolidWithPiecesIsTheUnionOfMeshAndPieces) {
  ObjectOptions options;
  options.build_grid = false;
  const ProceduralShape torus = ProceduralShape::torus(0.04, 0.012);
  const ObjectModel plain = ObjectModel::procedural(torus, 48, options);
  options.solid_with_pieces = true;
  const ObjectModel united = ObjectModel::procedural(torus, 48, options);
  ASSERT_EQ(united.convex_pieces().pieces.size(), 1u);
  ObjectOptions hull_options;
  hull_options.build_grid = false;
  hull_options.find_shipped_pieces = false;
  const ObjectModel hull = ObjectModel::from_mesh(united.convex_pieces().pieces[0], "hull", hull_options);
  EXPECT_NE(plain.content_hash(), united.content_hash());
  EXPECT_GT(plain.signed_distance(Eigen::Vector3d::Zero()), 0.02);
  EXPECT_LT(united.signed_distance(Eigen::Vector3d::Zero()), -0.005);
  Random random(5);
  double worst = 0.0, worst_gradient = 0.0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3d p(random.uniform(-0.07, 0.07), random.uniform(-0.07, 0.07),
                            random.uniform(-0.03, 0.03));
    Eigen::Vector3d g_united, g_hull;
    const double d_united = united.signed_distance(p, &g_united), d_hull = hull.signed_distance(p, &g_hull);
    worst = std::max(worst, std::abs(d_united - d_hull));
    if (std::abs(d_hull) > 1e-3) worst_gradient = std::max(worst_gradient, (g_united - g_hull).norm());
    // Never outside what either solid says is inside.
    EXPECT_LE(d_united, plain.signed_distance(p) + 1e-12);
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(worst_gradient, 1e-6);
}

// A real concave object: points in the mug's cavity are outside its mesh and inside its shipped pieces.
TEST(ObjectModel, SolidWithPiecesFillsTheMugsCavity) {
  const std::filesystem::path mug = testing::shared_assets() / "objects/contactdb/mug/mug.stl";
  ObjectOptions options;
  options.build_grid = false;
  const ObjectModel plain = ObjectModel::from_mesh_file(mug, options);
  options.solid_with_pieces = true;
  const ObjectModel united = ObjectModel::from_mesh_file(mug, options);
  ASSERT_GT(united.convex_pieces().pieces.size(), 1u);
  Random random(3);
  int cavity = 0, checked = 0;
  for (int i = 0; i < 4000; ++i) {
    const Eigen::Vector3d p =
        plain.min_corner() +
        (plain.max_corner() - plain.min_corner())
            .cwiseProduct(Eigen::Vector3d(random.uniform(), random.uniform(), random.uniform()));
    const double d_plain = plain.signed_distance(p), d_united = united.signed_distance(p);
    EXPECT_LE(d_united, d_plain + 1e-12);
    // Inside a piece (by its planes, an independent test): inside the union.
    bool in_piece = false;
    for (const TriangleMesh& piece : united.convex_pieces().pieces) {
      bool inside = true;
      for (int f = 0; f < piece.num_faces() && inside; ++f) {
        const Eigen::Vector3d a = piece.vertices.row(piece.faces(f, 0)),
                              b = piece.vertices.row(piece.faces(f, 1)),
                              c = piece.vertices.row(piece.faces(f, 2));
        const Eigen::Vector3d n = (b - a).cross(c - a);
        inside = n.norm() < 1e-18 || n.dot(p - a) <= 0.0;
      }
      in_piece = in_piece || inside;
    }
    if (in_piece) {
      ++checked;
      EXPECT_LE(d_united, 1e-12);
      cavity += d_plain > 0.002;
    }
  }
  EXPECT_GT(checked, 100);
  EXPECT_GT(cavity, 20);  // the pieces fill space the mesh leaves open
}

TEST(ObjectModel, CachedGridOnProceduralSphere) {
  ObjectOptions options;
  options.grid.cell_size = 0.004;
  const ProceduralShape sphere = ProceduralShape::sphere(0.05);
  const ObjectModel model = ObjectModel::procedural(sphere, 64, options);
  Random random(8);
  std::vector<double> errors;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d p = 0.09 * random.unit_vector() * random.uniform();
    Eigen::Vector3d cached_gradient, exact_gradient;
    const double cached = model.cached_signed_distance(p, &cached_gradient);
    const double exact = model.signed_distance(p, &exact_gradient);
    EXPECT_NEAR(cached_gradient.norm(), 1.0, 1e-6);
    if (p.norm() < 0.03) continue;  // the tessellated sphere's distance has its medial kinks near the centre
    errors.push_back(std::abs(cached - exact));
    EXPECT_GT(cached_gradient.dot(exact_gradient), 0.98);
  }
  // Trilinear error of a smooth field is h^2 / 8 times its curvature; next to the mesh's edges the
  // curvature of the outside distance is 1 / distance, so the worst case is a fraction of h.
  std::sort(errors.begin(), errors.end());
  EXPECT_LT(errors[errors.size() / 2], 0.004 * 0.004 / (8 * 0.03));
  EXPECT_LT(errors.back(), 0.25 * 0.004);
  // Outside the grid the fallback is continuous and never below the true distance.
  const Eigen::Vector3d far(0.5, 0.1, -0.2);
  const double expected = model.signed_distance(far);
  EXPECT_GE(model.cached_signed_distance(far) + 1e-6, expected);
  EXPECT_LT(model.cached_signed_distance(far), 1.02 * expected);
}

// The grid cache folder: the first load builds and saves under the mesh's hash, the next loads that file
// (the same distances), another cell size gets its own file, and a folder that cannot be made is no error.
TEST(ObjectModel, GridCacheFolderBuildsOnceAndLoadsAfter) {
  const std::filesystem::path folder =
      std::filesystem::temp_directory_path() / ("dexsynth_test_grid_cache_" + std::to_string(::getpid()));
  std::filesystem::remove_all(folder);
  ObjectOptions options;
  options.grid.cell_size = 0.005;
  options.grid_cache_directory = folder;
  const ProceduralShape shape = ProceduralShape::capsule(0.02, 0.05);
  const ObjectModel built = ObjectModel::procedural(shape, 32, options);
  EXPECT_FALSE(built.grid_loaded_from_file());
  auto files = [&] {
    int n = 0;
    for (const auto& entry : std::filesystem::directory_iterator(folder))
      n += entry.path().extension() == ".grid";
    return n;
  };
  ASSERT_EQ(files(), 1);
  const ObjectModel loaded = ObjectModel::procedural(shape, 32, options);
  EXPECT_TRUE(loaded.grid_loaded_from_file());
  Random random(2);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d p = 0.06 * random.unit_vector();
    EXPECT_EQ(built.cached_signed_distance(p), loaded.cached_signed_distance(p));
  }
  ObjectOptions finer = options;
  finer.grid.cell_size = 0.004;
  EXPECT_FALSE(ObjectModel::procedural(shape, 32, finer).grid_loaded_from_file());
  EXPECT_EQ(files(), 2);
  ObjectOptions unwritable = options;
  unwritable.grid_cache_directory =
      folder / (std::filesystem::directory_iterator(folder)->path().filename().string()) / "sub";
  EXPECT_FALSE(ObjectModel::procedural(shape, 32, unwritable).grid_loaded_from_file());
  std::filesystem::remove_all(folder);
}

TEST(ObjectModel, GridFileRoundTripAndRefusal) {
  const std::filesystem::path file = std::filesystem::temp_directory_path() / "dexsynth_test_grid.bin";
  std::filesystem::remove(file);
  ObjectOptions options;
  options.grid.cell_size = 0.005;
  options.grid_file = file;
  const ProceduralShape shape = ProceduralShape::capsule(0.02, 0.05);
  const ObjectModel built = ObjectModel::procedural(shape, 32, options);
  EXPECT_FALSE(built.grid_loaded_from_file());
  ASSERT_TRUE(std::filesystem::exists(file));
  const ObjectModel loaded = ObjectModel::procedural(shape, 32, options);
  EXPECT_TRUE(loaded.grid_loaded_from_file());
  Random random(1);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d p = 0.06 * random.unit_vector();
    EXPECT_EQ(built.cached_signed_distance(p), loaded.cached_signed_distance(p));
  }
  // Another mesh, other options, a corrupt or foreign file: refused with the field named.
  auto expect_refusal = [&](const ObjectOptions& o, const ProceduralShape& s, const std::string& field) {
    try {
      ObjectModel::procedural(s, 32, o);
      ADD_FAILURE() << "not refused: " << field;
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(field), std::string::npos) << error.what();
      EXPECT_NE(std::string(error.what()).find(file.string()), std::string::npos) << error.what();
    }
  };
  expect_refusal(options, ProceduralShape::capsule(0.021, 0.05), "content hash");
  ObjectOptions other = options;
  other.grid.cell_size = 0.004;
  expect_refusal(other, shape, "cell size");
  {
    std::fstream corrupt(file, std::ios::in | std::ios::out | std::ios::binary);
    corrupt.seekp(200);
    corrupt.put('\x7f');
  }
  expect_refusal(options, shape, "checksum");
  std::ofstream(file, std::ios::binary | std::ios::trunc) << std::string(300, '#') << "not a grid, just text";
  expect_refusal(options, shape, "magic");
  std::filesystem::remove(file);
}

TEST(ObjectModel, SamplingIsUniformOverArea) {
  // A box whose top face is split into many small triangles and its other faces into few large ones:
  // per-face uniform sampling would crowd the top. Chi-square of counts per box face against the area
  // fractions (5 degrees of freedom; 30 is p < 2e-5 for a correct sampler).
  TriangleMesh box = ProceduralShape::box({0.3, 0.2, 0.1}).tessellate();
  std::vector<std::array<int, 3>> faces;
  for (int f = 0; f < box.num_faces(); ++f)
    faces.push_back({box.faces(f, 0), box.faces(f, 1), box.faces(f, 2)});
  for (int round = 0; round < 6; ++round) {  // split every top-face (z = +0.05) triangle at its centroid
    std::vector<std::array<int, 3>> next;
    for (const auto& face : faces) {
      const bool top =
          box.vertices(face[0], 2) > 0 && box.vertices(face[1], 2) > 0 && box.vertices(face[2], 2) > 0;
      if (!top) {
        next.push_back(face);
        continue;
      }
      const Eigen::RowVector3d c =
          (box.vertices.row(face[0]) + box.vertices.row(face[1]) + box.vertices.row(face[2])) / 3.0;
      box.vertices.conservativeResize(box.vertices.rows() + 1, 3);
      box.vertices.row(box.vertices.rows() - 1) = c;
      const int m = static_cast<int>(box.vertices.rows()) - 1;
      next.push_back({face[0], face[1], m});
      next.push_back({face[1], face[2], m});
      next.push_back({face[2], face[0], m});
    }
    faces = next;
  }
  box.faces.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f)
    box.faces.row(static_cast<Eigen::Index>(f)) << faces[f][0], faces[f][1], faces[f][2];
  ObjectOptions options;
  options.build_grid = false;
  const ObjectModel model = ObjectModel::from_mesh(box, "split box", options);
  Random random(12345);
  const int n = 60000;
  const SurfaceSamples samples = model.sample_surface(n, random);
  const Eigen::Vector3d half(0.15, 0.1, 0.05);
  double counts[6] = {0, 0, 0, 0, 0, 0};
  for (int i = 0; i < n; ++i) {
    int axis;
    samples.points.row(i).cwiseAbs().cwiseQuotient(half.transpose()).maxCoeff(&axis);
    counts[2 * axis + (samples.points(i, axis) > 0)] += 1;
    EXPECT_NEAR(samples.normals.row(i).norm(), 1.0, 1e-12);
    EXPECT_GT(samples.normals(i, axis) * samples.points(i, axis), 0.0);  // outward
  }
  const double areas[3] = {0.2 * 0.1, 0.3 * 0.1, 0.3 * 0.2};
  const double total = 2 * (areas[0] + areas[1] + areas[2]);
  double chi_square = 0.0;
  for (int k = 0; k < 6; ++k) {
    const double expected = n * areas[k / 2] / total;
    chi_square += (counts[k] - expected) * (counts[k] - expected) / expected;
  }
  EXPECT_LT(chi_square, 30.0);
  // Same seed, same points.
  Random again(12345);
  EXPECT_EQ(model.sample_surface(n, again).points, samples.points);
}

TEST(ObjectModel, PartialViewAndFarthestPointSubset) {
  ObjectOptions options;
  options.build_grid = false;
  const ObjectModel model =
      ObjectModel::procedural(ProceduralShape::ellipsoid({0.05, 0.03, 0.02}), 48, options);
  Random random(6);
  const SurfaceSamples cloud = model.sample_surface(1024, random);
  Random view_random(99);
  Eigen::Vector3d r;
  const SurfaceSamples view = partial_view(cloud, view_random, &r);
  ASSERT_EQ(view.points.rows(), 512);
  const Eigen::RowVector3d centroid = cloud.points.colwise().mean();
  double lowest_kept = INFINITY;
  for (Eigen::Index i = 0; i < view.points.rows(); ++i)
    lowest_kept = std::min(lowest_kept, (view.points.row(i) - centroid).dot(r.transpose()));
  int above = 0;
  for (Eigen::Index i = 0; i < cloud.points.rows(); ++i)
    above += (cloud.points.row(i) - centroid).dot(r.transpose()) >= lowest_kept;
  EXPECT_EQ(above, 512);  // the kept half is exactly the half with the largest r . d
  Random view_again(99);
  EXPECT_EQ(partial_view(cloud, view_again).points, view.points);

  Random fps_random(3);
  const SurfaceSamples subset = farthest_point_subset(cloud, 64, fps_random);
  ASSERT_EQ(subset.points.rows(), 64);
  double closest_pair = INFINITY;
  for (int i = 0; i < 64; ++i)
    for (int j = i + 1; j < 64; ++j)
      closest_pair = std::min(closest_pair, (subset.points.row(i) - subset.points.row(j)).norm());
  EXPECT_GT(closest_pair, 0.005);  // spread out, unlike 64 random points on this 10 cm ellipsoid
}

TEST(ObjectModel, ConvexPiecesShippedOrHull) {
  ObjectOptions options;
  options.build_grid = false;
  const std::filesystem::path objects = testing::shared_assets() / "objects";
  const ObjectModel mug = ObjectModel::from_mesh_file(objects / "contactdb/mug/mug.stl", options);
  EXPECT_EQ(mug.convex_pieces().source, ConvexPieceSource::kShipped);
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(objects / "contactdb/mug/collision"))
    files += entry.path().extension() == ".stl";
  EXPECT_EQ(static_cast<int>(mug.convex_pieces().pieces.size()), files);
  const ObjectModel banana = ObjectModel::from_mesh_file(objects / "ycb/banana/banana.obj", options);
  EXPECT_EQ(banana.convex_pieces().source, ConvexPieceSource::kShipped);
  EXPECT_EQ(banana.convex_pieces().pieces.size(), 6u);  // six o-groups in collision/vhacd.obj
  for (const TriangleMesh& piece : banana.convex_pieces().pieces) EXPECT_GT(signed_mesh_volume(piece), 0.0);
  ObjectOptions no_pieces = options;
  no_pieces.find_shipped_pieces = false;
  const ObjectModel hull = ObjectModel::from_mesh_file(objects / "contactdb/mug/mug.stl", no_pieces);
  EXPECT_EQ(hull.convex_pieces().source, ConvexPieceSource::kConvexHull);
  EXPECT_GE(hull.pieces_mass_properties().volume, hull.mass_properties().volume);
}

TEST(ObjectModel, RecentringAtTheCentreOfMass) {
  ObjectOptions options;
  options.build_grid = false;
  const std::filesystem::path path = testing::shared_assets() / "objects/ycb/scissors/scissors.obj";
  const ObjectModel original = ObjectModel::from_mesh_file(path, options);
  options.recenter_at_center_of_mass = true;
  const ObjectModel centred = ObjectModel::from_mesh_file(path, options);
  EXPECT_GT(original.mass_properties().center_of_mass.z(), 0.08);  // the scissors lie ~9 cm above the origin
  EXPECT_LT(centred.mass_properties().center_of_mass.norm(), 1e-12);
  EXPECT_LT((centred.p_FO() - original.mass_properties().center_of_mass).norm(), 1e-12);
  EXPECT_NEAR(centred.mass_properties().volume, original.mass_properties().volume, 1e-15);
  Random random(2);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d p_OQ = 0.1 * random.unit_vector();
    EXPECT_NEAR(centred.signed_distance(p_OQ), original.signed_distance(p_OQ + centred.p_FO()), 1e-12);
  }
  // The convex pieces moved with it.
  EXPECT_LT(centred.pieces_mass_properties().center_of_mass.norm(), 0.01);
  // Scale: twice the size, eight times the volume.
  ObjectOptions scaled;
  scaled.build_grid = false;
  scaled.scale.setConstant(2.0);
  EXPECT_NEAR(ObjectModel::from_mesh_file(path, scaled).mass_properties().volume,
              8 * original.mass_properties().volume, 1e-12);
}

}  // namespace
}  // namespace dexsynth
