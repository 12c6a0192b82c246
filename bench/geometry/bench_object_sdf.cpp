// Signed-distance queries per second on shared objects: exact (CGAL AABB tree + sign rule), cached grid,
// and FCL 0.7's distance query (a sphere of radius 0 against the mesh's OBBRSS tree, GST_INDEP) on the same
// mesh and the same points in the same run. FCL gives the unsigned distance only.
//
//   bench_object_sdf --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <string>

#include <benchmark/benchmark.h>
#include <fcl/fcl.h>

#include "bench_support.h"
#include "dexsynth/geometry/object_model.h"

namespace {

using dexsynth::ObjectModel;

constexpr int kPoints = 4096;

struct Fixture {
  std::unique_ptr<ObjectModel> model;
  dexsynth::Points3 points;  // near the surface: samples moved up to 2 cm in or out along the normal
  std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> fcl_mesh;
};

const std::map<std::string, std::string> kObjects = {
    {"apple", "objects/contactdb/apple/apple.stl"},
    {"mug", "objects/contactdb/mug/mug.stl"},
    {"banana_ycb", "objects/ycb/banana/banana.obj"},
    {"bowl_open", "objects/contactdb/bowl/bowl.stl"},
};

double fcl_distance(const fcl::BVHModel<fcl::OBBRSSd>& mesh, const Eigen::Vector3d& p) {
  static thread_local auto point = std::make_shared<fcl::Sphered>(0.0);
  fcl::CollisionObjectd a(point, fcl::Transform3d(Eigen::Translation3d(p)));
  fcl::CollisionObjectd b(
      std::shared_ptr<fcl::CollisionGeometryd>(const_cast<fcl::BVHModel<fcl::OBBRSSd>*>(&mesh), [](auto*) {}),
      fcl::Transform3d::Identity());
  fcl::DistanceRequestd request;
  request.enable_nearest_points = true;
  request.gjk_solver_type = fcl::GST_INDEP;
  fcl::DistanceResultd result;
  fcl::distance(&a, &b, request, result);
  return result.min_distance;
}

Fixture& fixture(const std::string& name) {
  static std::map<std::string, Fixture> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  Fixture& f = cache[name];
  dexsynth::ObjectOptions options;
  f.model = std::make_unique<ObjectModel>(
      ObjectModel::from_mesh_file(dexsynth::bench::shared_assets() / kObjects.at(name), options));
  dexsynth::Random random(7);
  const dexsynth::SurfaceSamples samples = f.model->sample_surface(kPoints, random);
  f.points.resize(kPoints, 3);
  for (int i = 0; i < kPoints; ++i)
    f.points.row(i) = samples.points.row(i) + random.uniform(-0.02, 0.02) * samples.normals.row(i);

  const dexsynth::TriangleMesh& mesh = f.model->mesh();
  f.fcl_mesh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  std::vector<fcl::Vector3d> vertices;
  std::vector<fcl::Triangle> triangles;
  for (int v = 0; v < mesh.num_vertices(); ++v) vertices.emplace_back(mesh.vertices.row(v).transpose());
  for (int t = 0; t < mesh.num_faces(); ++t)
    triangles.emplace_back(mesh.faces(t, 0), mesh.faces(t, 1), mesh.faces(t, 2));
  f.fcl_mesh->beginModel();
  f.fcl_mesh->addSubModel(vertices, triangles);
  f.fcl_mesh->endModel();
  // The baseline must agree with us before its speed means anything (DEPENDENCIES.md: FCL pitfalls).
  double worst = 0.0;
  for (int i = 0; i < 256; ++i) {
    const Eigen::Vector3d p = f.points.row(i).transpose();
    worst = std::max(worst, std::abs(fcl_distance(*f.fcl_mesh, p) - std::abs(f.model->signed_distance(p))));
  }
  if (worst > 1e-6) {
    std::cerr << name << ": FCL and the exact query disagree by " << worst << " m\n";
    std::abort();
  }
  return f;
}

void BM_Exact(benchmark::State& state, const std::string& name) {
  Fixture& f = fixture(name);
  int i = 0;
  for (auto _ : state) {
    Eigen::Vector3d gradient;
    benchmark::DoNotOptimize(f.model->signed_distance(f.points.row(i).transpose(), &gradient));
    benchmark::DoNotOptimize(gradient);
    i = (i + 1) % kPoints;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["faces"] = f.model->mesh().num_faces();
}

void BM_Cached(benchmark::State& state, const std::string& name) {
  Fixture& f = fixture(name);
  int i = 0;
  for (auto _ : state) {
    Eigen::Vector3d gradient;
    benchmark::DoNotOptimize(f.model->cached_signed_distance(f.points.row(i).transpose(), &gradient));
    benchmark::DoNotOptimize(gradient);
    i = (i + 1) % kPoints;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_FCL(benchmark::State& state, const std::string& name) {
  Fixture& f = fixture(name);
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(fcl_distance(*f.fcl_mesh, f.points.row(i).transpose()));
    i = (i + 1) % kPoints;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_WindingNumber(benchmark::State& state, const std::string& name) {
  Fixture& f = fixture(name);
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.model->winding_number(f.points.row(i).transpose()));
    i = (i + 1) % kPoints;
  }
  state.SetItemsProcessed(state.iterations());
}

const bool registered = [] {
  for (const auto& [name, path] : kObjects) {
    benchmark::RegisterBenchmark(("exact/" + name).c_str(), BM_Exact, name);
    benchmark::RegisterBenchmark(("cached/" + name).c_str(), BM_Cached, name);
    benchmark::RegisterBenchmark(("fcl/" + name).c_str(), BM_FCL, name);
    benchmark::RegisterBenchmark(("winding_number/" + name).c_str(), BM_WindingNumber, name);
  }
  return true;
}();

}  // namespace

BENCHMARK_MAIN();
