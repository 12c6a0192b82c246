// Refinement from exact matrices, target points and rough starts, checked with the object's own field and
// the hand's FK; thread-count independence; the tabletop mode's orientations and table; the matrix files
// against the values written and against hand-written .npy bytes; and file errors.

#include <cmath>
#include <fstream>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "dexsynth/core/error.h"
#include "dexsynth/dro/refine.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dro_test_support.h"

namespace dexsynth::dro {
namespace {

using testing::hand_named;

// The 4 cm sphere of the synthesis tests: exact field, 2048 surface samples.
struct Sphere {
  SphereField field{Eigen::Vector3d::Zero(), 0.04};
  SurfaceSamples surface;
  Sphere() {
    Random random(99);
    surface = sample_surface(Shape::sphere(0.04), 2048, random);
  }
  SynthesisObject view() const { return {field, surface}; }
  Points3 cloud(std::uint64_t seed) const {
    Random random(seed);
    return sample_surface(Shape::sphere(0.04), 512, random).points;
  }
};

const Sphere& sphere() {
  static const Sphere instance;
  return instance;
}

/// Grasps synthesised on the sphere (SLSQP), cached per hand.
const SynthesisResult& sphere_grasps(const HandModel& hand) {
  static std::map<std::string, SynthesisResult> cache;
  auto found = cache.find(hand.name());
  if (found != cache.end()) return found->second;
  SynthesisOptions options;
  options.num_grasps = 4;
  options.seed = 5;
  return cache[hand.name()] = synthesize(hand, sphere().view(), options);
}

double max_contact_gap(const HandModel& hand, const RefinedGrasp& refined, const ObjectField& field) {
  const ContactCandidates candidates = synthesis_contact_candidates(hand, SynthesisOptions{});
  HandData data(hand);
  forward_kinematics(hand, data, refined.grasp.q_full);
  double gap = 0.0;
  for (size_t f = 0; f < refined.grasp.contacts.size(); ++f) {
    const LinkPoint& contact = candidates.per_finger[f][refined.grasp.contacts[f]];
    gap = std::max(gap,
                   std::abs(field.signed_distance(data.X_WL[contact.link] * contact.p_L, nullptr, nullptr)));
  }
  return gap;
}

double deepest(const HandModel& hand, const Eigen::VectorXd& q_full, const ObjectField& field) {
  const Points3 cloud = robot_points(hand, q_full);
  double depth = 0.0;
  for (int k = 0; k < cloud.rows(); ++k)
    depth = std::max(depth, -field.signed_distance(cloud.row(k).transpose(), nullptr, nullptr));
  return depth;
}

TEST(DroRefine, ExactMatricesOfSynthesisedGraspsComeBackAsGrasps) {
  const HandModel& hand = hand_named("allegro_right");
  const SynthesisResult& grasps = sphere_grasps(hand);
  std::vector<RefineInput> inputs;
  const Points3 o = sphere().cloud(7);
  for (const SynthesizedGrasp& grasp : grasps.grasps)
    inputs.push_back(RefineInput::matrix(exact_matrix(hand, grasp.q_full, o), o));
  RefineOptions options;
  options.synthesis.threads = 1;
  const RefineResult result = refine_batch(hand, sphere().view(), inputs, options);
  ASSERT_EQ(result.grasps.size(), grasps.grasps.size());
  for (size_t i = 0; i < result.grasps.size(); ++i) {
    const RefinedGrasp& refined = result.grasps[i];
    const Points3 truth = robot_points(hand, grasps.grasps[i].q_full);
    EXPECT_LT((robot_points(hand, refined.recovery.q_full) - truth).rowwise().norm().maxCoeff(), 1e-3);
    EXPECT_LT((refined.recovery.points_W - truth).rowwise().norm().maxCoeff(), 1e-9);
    // The refined grasp touches and does not dig in (the sphere's own distance, not the energy's).
    EXPECT_LT(max_contact_gap(hand, refined, sphere().field), 0.002);
    EXPECT_LT(deepest(hand, refined.grasp.q_full, sphere().field), 0.002);
    EXPECT_LE(refined.grasp.energy, refined.start_energy + 1e-12);
    EXPECT_EQ(refined.grasp.terms.size(), result.term_names.size());
  }
}

TEST(DroRefine, RoughStartsComeBackToTheSurface) {
  const HandModel& hand = hand_named("allegro_right");
  const SynthesisResult& grasps = sphere_grasps(hand);
  Random random(17);
  int touching = 0;
  for (const SynthesizedGrasp& grasp : grasps.grasps) {
    Eigen::VectorXd q = grasp.q_full;
    q.head<3>() += 0.01 * random.unit_vector();  // 1 cm off
    const RefinedGrasp refined = refine(hand, sphere().view(), RefineInput::configuration(q));
    EXPECT_LT(refined.grasp.energy, refined.start_energy);
    touching += max_contact_gap(hand, refined, sphere().field) < 0.003 &&
                deepest(hand, refined.grasp.q_full, sphere().field) < 0.003;
  }
  EXPECT_GE(touching, 3);
}

TEST(DroRefine, TheTargetTermKeepsTheCloudNearTheTargets) {
  const HandModel& hand = hand_named("allegro_right");
  const SynthesisResult& grasps = sphere_grasps(hand);
  Eigen::VectorXd q = grasps.grasps[0].q_full;
  q.head<3>() += Eigen::Vector3d(0.0, 0.0, 0.02);
  const Points3 targets = robot_points(hand, q);
  RefineOptions options;
  options.target_weight = 1e7;
  const RefinedGrasp held = refine(hand, sphere().view(), RefineInput::points(targets), options);
  options.target_weight = 0.0;
  const RefinedGrasp free = refine(hand, sphere().view(), RefineInput::points(targets), options);
  const double held_rms =
      std::sqrt((robot_points(hand, held.grasp.q_full) - targets).rowwise().squaredNorm().mean());
  const double free_rms =
      std::sqrt((robot_points(hand, free.grasp.q_full) - targets).rowwise().squaredNorm().mean());
  EXPECT_LT(held_rms, 0.002);
  EXPECT_LT(held_rms, free_rms);
  ASSERT_FALSE(held.grasp.terms.empty());
  EXPECT_NEAR(held.grasp.terms.back(), 1e7 * held_rms * held_rms, 1e-9 + 1e-6 * 1e7 * held_rms * held_rms);
}

TEST(DroRefine, TheSameBitsForAnyThreadCount) {
  const HandModel& hand = hand_named("leap_right");
  const SynthesisResult& grasps = sphere_grasps(hand);
  const Points3 o = sphere().cloud(3);
  std::vector<RefineInput> inputs;
  Random random(2);
  for (const SynthesizedGrasp& grasp : grasps.grasps) {
    Eigen::MatrixXd D = exact_matrix(hand, grasp.q_full, o);
    for (Eigen::Index i = 0; i < D.size(); ++i)
      D.data()[i] = std::max(0.0, D.data()[i] + 0.002 * random.normal());
    inputs.push_back(RefineInput::matrix(D, o));
  }
  RefineOptions options;
  options.synthesis.threads = 1;
  const RefineResult one = refine_batch(hand, sphere().view(), inputs, options);
  options.synthesis.threads = 3;
  const RefineResult three = refine_batch(hand, sphere().view(), inputs, options);
  for (size_t i = 0; i < inputs.size(); ++i) {
    EXPECT_EQ(one.grasps[i].grasp.q_full, three.grasps[i].grasp.q_full);
    EXPECT_EQ(one.grasps[i].grasp.energy, three.grasps[i].grasp.energy);
  }
}

TEST(DroTabletop, OrientationsRunTopDownToSideAboveTheTable) {
  const HandModel& hand = hand_named("allegro_right");
  const SynthesisResult& grasps = sphere_grasps(hand);
  TabletopOptions options;
  options.orientations = 6;
  options.top = 3;
  options.refine.synthesis.threads = 1;
  const TabletopResult result =
      tabletop(hand, sphere().view(), {RefineInput::configuration(grasps.grasps[0].q_full)}, options);
  ASSERT_EQ(result.palm_directions_W.size(), 6u);
  EXPECT_LT((result.palm_directions_W.front() - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
  EXPECT_LT((result.palm_directions_W.back() - Eigen::Vector3d(-1, 0, 0)).norm(), 1e-12);
  for (size_t i = 1; i < 6; ++i)  // evenly spaced: 90 / 5 degrees apart
    EXPECT_NEAR(std::acos(result.palm_directions_W[i].dot(result.palm_directions_W[i - 1])), M_PI / 10, 1e-9);
  ASSERT_EQ(result.top.size(), 3u);
  for (size_t k = 1; k < result.top.size(); ++k)
    EXPECT_LE(result.candidates.grasps[result.top[k - 1]].ranking_energy,
              result.candidates.grasps[result.top[k]].ranking_energy);
  // The table is the sphere's lowest sample: no hand point far below it in the best grasps.
  const double table = sphere().surface.points.col(2).minCoeff();
  for (int index : result.top)
    EXPECT_GT(robot_points(hand, result.candidates.grasps[index].grasp.q_full).col(2).minCoeff(),
              table - 0.003);
  // Without an input each orientation is synthesised.
  options.orientations = 2;
  const TabletopResult synthesised = tabletop(hand, sphere().view(), {}, options);
  EXPECT_EQ(synthesised.candidates.grasps.size(), 2u);
  EXPECT_EQ(synthesised.top.size(), 2u);
}

// One input per orientation: each is refined from where it is (not turned) under its own palm direction and
// the table, which is what one `refine` call with that palm constraint and table gives, bit for bit.
TEST(DroTabletop, OneInputPerOrientationEqualsRefineUnderEachDirection) {
  const HandModel& hand = hand_named("allegro_right");
  const SynthesisResult& grasps = sphere_grasps(hand);
  TabletopOptions options;
  options.orientations = 3;
  options.top = 3;
  options.refine.synthesis.threads = 1;
  std::vector<RefineInput> inputs;
  for (int i = 0; i < 3; ++i) inputs.push_back(RefineInput::configuration(grasps.grasps[i].q_full));
  const TabletopResult result = tabletop(hand, sphere().view(), inputs, options);
  ASSERT_EQ(result.candidates.grasps.size(), 3u);
  const double table = sphere().surface.points.col(2).minCoeff();
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(result.candidates.grasps[i].start_q_full, grasps.grasps[i].q_full);
    RefineOptions alone = options.refine;
    alone.synthesis.palm = PalmConstraint{result.palm_directions_W[i], options.palm_cone_degrees};
    alone.synthesis.table = TableConstraint{Eigen::Vector3d::UnitZ(), table};
    const RefinedGrasp expected = refine(hand, sphere().view(), inputs[i], alone);
    EXPECT_EQ(result.candidates.grasps[i].grasp.q_full, expected.grasp.q_full) << "orientation " << i;
    EXPECT_EQ(result.candidates.grasps[i].ranking_energy, expected.ranking_energy);
  }
  inputs.pop_back();  // two inputs for three orientations
  EXPECT_THROW(tabletop(hand, sphere().view(), inputs, options), InputError);
}

// --- files

std::filesystem::path temporary(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("dexsynth_dro_" + std::to_string(::getpid()) + "_" + name);
}

MatrixSet example_set(bool float32) {
  const HandModel& hand = hand_named("allegro_right");
  const SynthesisResult& grasps = sphere_grasps(hand);
  MatrixSet set;
  set.float32 = float32;
  set.object_W.push_back(sphere().cloud(4));
  set.q.resize(2, hand.num_full());
  for (int i = 0; i < 2; ++i) {
    set.distances.push_back(exact_matrix(hand, grasps.grasps[i].q_full, set.object_W[0]));
    set.q.row(i) = grasps.grasps[i].q_full.transpose();
  }
  set.joint_names = hand.full_joint_names();
  set.hand = hand.name();
  set.object = "sphere:0.04";
  return set;
}

TEST(DroFiles, RoundTripsInHdf5AndNpy) {
  for (bool float32 : {false, true})
    for (const std::string extension : {".h5", ".npy"}) {
      const MatrixSet set = example_set(float32);
      const std::filesystem::path path =
          temporary(std::string("round") + (float32 ? "32" : "64") + extension);
      write_matrices(path, set);
      EXPECT_TRUE(is_matrix_file(path));
      const MatrixSet back = read_matrices(path);
      ASSERT_EQ(back.distances.size(), 2u);
      EXPECT_EQ(back.float32, float32);
      const double tolerance = float32 ? 1e-7 : 0.0;  // float32 keeps 24 bits: < 1e-7 relative below 1 m
      for (int i = 0; i < 2; ++i)
        EXPECT_LE((back.distances[i] - set.distances[i]).cwiseAbs().maxCoeff(), tolerance);
      EXPECT_LE((back.object_at(1) - set.object_W[0]).cwiseAbs().maxCoeff(), tolerance);
      if (extension == ".h5") {
        EXPECT_EQ(back.q, set.q);
        EXPECT_EQ(back.joint_names, set.joint_names);
        EXPECT_EQ(back.hand, set.hand);
      }
      std::filesystem::remove(path);
      std::filesystem::remove(npy_object_cloud_path(path));
    }
}

void write_bytes(const std::filesystem::path& path, const std::string& header,
                 const std::vector<double>& values) {
  std::ofstream out(path, std::ios::binary);
  std::string padded = header;
  while ((10 + padded.size() + 1) % 64 != 0) padded += ' ';
  padded += '\n';
  out.write("\x93NUMPY\x01\x00", 8);
  const char length[2] = {static_cast<char>(padded.size()), 0};
  out.write(length, 2);
  out.write(padded.data(), static_cast<std::streamsize>(padded.size()));
  out.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(values.size() * 8));
}

TEST(DroFiles, ReadsNumpyBytesInCAndFortranOrder) {
  // A 2 x 4 matrix and a 4 x 3 cloud written byte by byte as NumPy documents the format.
  const std::filesystem::path matrix = temporary("hand.npy"), cloud = temporary("cloud.npy");
  write_bytes(matrix, "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 4), }",
              {0, 1, 2, 3, 4, 5, 6, 7});
  // Fortran order: column by column; the cloud's rows are (0,1,2), (3,4,5), (6,7,8), (9,10,11).
  write_bytes(cloud, "{'descr': '<f8', 'fortran_order': True, 'shape': (4, 3), }",
              {0, 3, 6, 9, 1, 4, 7, 10, 2, 5, 8, 11});
  const MatrixSet set = read_matrices(matrix, cloud);
  ASSERT_EQ(set.distances.size(), 1u);
  EXPECT_EQ(set.distances[0](1, 2), 6.0);
  EXPECT_EQ(set.distances[0](0, 3), 3.0);
  EXPECT_EQ(set.object_W[0](2, 1), 7.0);
  EXPECT_EQ(set.object_W[0](3, 0), 9.0);
  write_bytes(matrix, "{'descr': '<i8', 'fortran_order': False, 'shape': (2, 4), }",
              {0, 1, 2, 3, 4, 5, 6, 7});
  try {
    read_matrices(matrix, cloud);
    ADD_FAILURE() << "an integer matrix was read";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("<i8"), std::string::npos) << error.what();
  }
  std::filesystem::remove(cloud);
  write_bytes(matrix, "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 4), }",
              {0, 1, 2, 3, 4, 5, 6, 7});
  try {
    read_matrices(matrix);
    ADD_FAILURE() << "a matrix without its cloud was read";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("object cloud"), std::string::npos) << error.what();
  }
  std::filesystem::remove(matrix);
}

TEST(DroFiles, AnUnwritableFolderLeavesNothing) {
  const std::filesystem::path path = temporary("missing_folder") / "m.h5";
  EXPECT_THROW(write_matrices(path, example_set(false)), InputError);
  EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
}  // namespace dexsynth::dro
