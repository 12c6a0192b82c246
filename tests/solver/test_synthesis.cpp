// Synthesis end to end on analytic objects: grasps touch without penetrating, the palm cone holds, the
// output does not depend on the thread count, bad options are refused.

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <mutex>

#include <gtest/gtest.h>

#include "dexsynth/core/error.h"
#include "dexsynth/energies/hand_collision.h"
#include "dexsynth/energies/object_model_field.h"
#include "dexsynth/energies/terms.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dexsynth/solver/synthesis.h"
#include "test_support.h"

namespace dexsynth {
namespace {

SurfaceSamples sphere_surface(const Eigen::Vector3d& centre, double radius, int count) {
  Random random(99);
  SurfaceSamples samples = sample_surface(Shape::sphere(radius), count, random);
  samples.points.rowwise() += centre.transpose();
  return samples;
}

// The 4 cm sphere at the origin: its exact field and 2048 surface samples.
struct CentredSphere {
  SphereField field{Eigen::Vector3d::Zero(), 0.04};
  SynthesisObject object{field, sphere_surface(Eigen::Vector3d::Zero(), 0.04, 2048)};
};

// The ContactDB apple with its cached distance grid and 2048 surface samples.
struct ContactDbApple {
  ObjectModel model =
      ObjectModel::from_mesh_file(testing::shared_assets() / "objects/contactdb/apple/apple.stl");
  ObjectModelField field{model, DistanceMode::kCached};
  SynthesisObject object{field, [this] {
                           Random random(1);
                           return model.sample_surface(2048, random);
                         }()};
};

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

TEST(Synthesis, AllegroGraspsTouchTheSphereWithoutPenetrating) {
  const HandModel hand = HandModel::from_urdf(testing::shared_hand_urdfs()[0].second);
  const CentredSphere sphere;
  const SynthesisObject& object = sphere.object;
  SynthesisOptions options;
  options.num_grasps = 12;
  options.seed = 3;
  const SynthesisResult result = synthesize(hand, object, options);
  ASSERT_EQ(result.grasps.size(), 12u);
  std::vector<double> distances, penetrations;
  for (const SynthesizedGrasp& grasp : result.grasps) {
    distances.push_back(grasp.max_contact_distance);
    penetrations.push_back(grasp.max_penetration);
    EXPECT_EQ(grasp.q_full.size(), 22);
  }
  std::cout << "median max contact distance " << median(distances) << " m, median max penetration "
            << median(penetrations) << " m, " << result.seconds << " s for 12 grasps\n";
  EXPECT_LT(median(distances), 0.002);
  EXPECT_LT(median(penetrations), 0.002);
}

// Ipopt's stagnation stop ends the polish of explored grasps early; what it gives up is measured against
// the same grasps polished without it until the iteration limit.
TEST(Synthesis, IpoptStagnationStopKeepsTheEnergyOfALongPolish) {
  const HandModel hand = HandModel::from_urdf(testing::shared_hand_urdfs()[0].second);
  const CentredSphere sphere;
  const SynthesisObject& object = sphere.object;
  SynthesisOptions options;
  options.num_grasps = 8;
  options.seed = 5;
  options.solver = RefinementSolver::kIpopt;
  // The 5 % bound was measured on the contact energies alone; the link-penetration terms' kinks leave the
  // stopped polish 9 % above a 300-iteration one (docs/SYNTHESIS.md).
  options.link_penetration = false;
  // Likewise the wrench term: its Gauss-Newton matrix at fixed forces takes Ipopt longer to settle on the
  // sphere (median 35 -> 55 iterations, a few grasps at the limit; docs/SYNTHESIS.md).
  options.weights.wrench_resistance = 0.0;
  const SynthesisResult stopped = synthesize(hand, object, options);
  options.ipopt.stagnation_tolerance = 0.0;
  options.ipopt.max_iterations = 300;
  const SynthesisResult long_polish = synthesize(hand, object, options);
  std::vector<double> energy_stopped, energy_long, iterations_stopped, iterations_long;
  for (size_t i = 0; i < stopped.grasps.size(); ++i) {
    energy_stopped.push_back(stopped.grasps[i].energy);
    energy_long.push_back(long_polish.grasps[i].energy);
    iterations_stopped.push_back(stopped.grasps[i].summary.iterations);
    iterations_long.push_back(long_polish.grasps[i].summary.iterations);
    EXPECT_EQ(stopped.grasps[i].summary.status, "solved_to_acceptable_level");
  }
  std::cout << "stagnation stop: median energy " << median(energy_stopped) << " after "
            << median(iterations_stopped) << " iterations (" << stopped.seconds
            << " s); without: " << median(energy_long) << " after " << median(iterations_long) << " ("
            << long_polish.seconds << " s)\n";
  EXPECT_LT(median(iterations_stopped), median(iterations_long));
  EXPECT_LE(median(energy_stopped), 1.05 * median(energy_long));
}

/// Deepest point of 48 per link spread over the links' collision surfaces inside the hulls of the links it
/// is checked against, at the grasp and its pre-grasp (m).
double deepest_crossing(const HandModel& hand, const ObjectField& field, const SynthesizedGrasp& grasp) {
  std::vector<LinkPoint> probes;
  Random random(0);
  for (int link = 0; link < hand.num_links(); ++link)
    if (!hand.link(link).collisions.empty())
      for (const LinkPoint& point : link_surface_points(hand, link, 48, random)) probes.push_back(point);
  const SelfPenetrationTerm term(*HandCollisionModel::shared(hand), probes);
  double deepest = 0.0;
  for (const Eigen::VectorXd& q_full : {grasp.q_full, grasp.q_pregrasp}) {
    HandData data(hand);
    forward_kinematics(hand, data, q_full);
    const Eigen::VectorXd q = hand.independent_from_full(q_full);
    Eigen::VectorXd r(term.num_residuals(hand, 0));
    term.evaluate(TermInput{hand, data, q, field, {}}, r, nullptr);
    deepest = std::max(deepest, r.maxCoeff());
  }
  return deepest;
}

// The grasps of `retried` (made with retries) against `once` (the same seeds, one attempt): a grasp kept at
// its first attempt is the same bits and within `limit` by `measure`; a grasp made again was beyond it at
// its first attempt, and is within it now or made every attempt, and is no worse than its first. Returns
// how many were made again.
int expect_made_again_only_beyond_the_limit(const SynthesisResult& once, const SynthesisResult& retried,
                                            int max_attempts, double limit,
                                            const std::function<double(const SynthesizedGrasp&)>& measure) {
  int made_again = 0;
  for (size_t i = 0; i < once.grasps.size(); ++i) {
    const SynthesizedGrasp& first = once.grasps[i];
    const SynthesizedGrasp& kept = retried.grasps[i];
    EXPECT_EQ(first.attempts, 1);
    EXPECT_EQ(kept.seed, first.seed);
    const double first_value = measure(first);
    if (kept.attempts == 1) {
      EXPECT_EQ(kept.q_full, first.q_full) << "grasp " << i;
      EXPECT_LE(first_value, limit) << "grasp " << i;
      continue;
    }
    ++made_again;
    EXPECT_GT(first_value, limit) << "grasp " << i << " was made again within the limit";
    const double kept_value = measure(kept);
    EXPECT_TRUE(kept_value <= limit || kept.attempts == max_attempts) << "grasp " << i;
    EXPECT_LE(kept_value, first_value) << "grasp " << i;
    EXPECT_EQ(kept.attempt == 0, kept.q_full == first.q_full) << "grasp " << i;
  }
  EXPECT_GT(made_again, 0) << "no grasp of this set needed another attempt: the test tests nothing";
  return made_again;
}

// A grasp that ends with crossed fingers is made again from a fresh start: the grasps made at the first
// attempt are those of a run without retries, bit for bit, and every retried grasp was crossed at its first
// attempt and is uncrossed now, or is the least crossed of all its attempts (LEAP on the ContactDB apple,
// crossed meaning 2 mm here).
TEST(Synthesis, GraspsWithCrossedFingersAreMadeAgain) {
  const HandModel hand = HandModel::from_urdf(testing::shared_hand_urdfs()[5].second);
  const ContactDbApple apple;
  SynthesisOptions options;
  options.num_grasps = 12;
  options.retry.max_attempts = 1;
  const SynthesisResult once = synthesize(hand, apple.object, options);
  options.retry.max_attempts = 3;
  options.retry.max_self_penetration = 0.002;  // below the default 5 mm, so that a dozen grasps retry some
  options.retry.max_wrench_resistance = 0.0;   // the crossing alone decides
  const SynthesisResult retried = synthesize(hand, apple.object, options);
  expect_made_again_only_beyond_the_limit(
      once, retried, options.retry.max_attempts, options.retry.max_self_penetration,
      [&](const SynthesizedGrasp& grasp) { return deepest_crossing(hand, apple.field, grasp); });
  options.retry.max_attempts = 0;
  EXPECT_THROW(synthesize(hand, apple.object, options), InputError);
}

/// The wrench-resistance energy (unweighted) of a grasp, from a term of its own at the grasp's contacts.
double wrench_energy(const HandModel& hand, const ObjectField& field, const ContactCandidates& candidates,
                     const SynthesizedGrasp& grasp) {
  const WrenchResistanceTerm term;
  const std::vector<LinkPoint> contacts = candidates.select(grasp.contacts);
  HandData data(hand);
  forward_kinematics(hand, data, grasp.q_full);
  Eigen::VectorXd r(term.num_residuals(hand, static_cast<int>(contacts.size())));
  term.evaluate(TermInput{hand, data, hand.independent_from_full(grasp.q_full), field, contacts}, r, nullptr);
  return r.squaredNorm();
}

// A grasp whose contacts resist pushes only with large forces (its wrench-resistance energy above the
// limit) is made again: grasps kept at the first attempt are within the limit and the same bits as a run
// without retries; every retried grasp was above it at its first attempt, and is within it now or the
// lowest of its attempts (Allegro on the ContactDB apple, energies from a term of the test's own).
TEST(Synthesis, GraspsThatResistPushesOnlyWithLargeForcesAreMadeAgain) {
  const HandModel hand = HandModel::from_urdf(testing::shared_hand_urdfs()[0].second);
  const ContactDbApple apple;
  SynthesisOptions options;
  options.num_grasps = 12;
  options.retry.max_attempts = 1;
  const SynthesisResult once = synthesize(hand, apple.object, options);
  options.retry.max_attempts = 3;
  options.retry.max_self_penetration = 1.0;  // the wrench term alone decides
  options.retry.max_wrench_resistance = 1.0;
  const SynthesisResult retried = synthesize(hand, apple.object, options);
  const ContactCandidates candidates = synthesis_contact_candidates(hand, options);
  const int made_again = expect_made_again_only_beyond_the_limit(
      once, retried, options.retry.max_attempts, options.retry.max_wrench_resistance,
      [&](const SynthesizedGrasp& grasp) { return wrench_energy(hand, apple.field, candidates, grasp); });
  EXPECT_LT(made_again, options.num_grasps) << "every grasp was made again: the limit tests nothing";
  // Without the term in the energy there is nothing to check.
  options.weights.wrench_resistance = 0.0;
  for (const SynthesizedGrasp& grasp : synthesize(hand, apple.object, options).grasps)
    EXPECT_EQ(grasp.attempts, 1);
  options.retry.max_wrench_resistance = -1.0;
  EXPECT_THROW(check_synthesis_options(options), InputError);
}

// The simulator's convex pieces, where the energy does not see them: a 1 m cube around the sphere holds
// every pre-grasp metres deep, so every grasp is made again up to the limit; a cube far away holds none, and
// the grasps are those of a run without pieces, bit for bit (Allegro, the 4 cm sphere).
TEST(Synthesis, GraspsSunkIntoTheSimulatedPiecesAreMadeAgain) {
  const HandModel hand = HandModel::from_urdf(testing::shared_hand_urdfs()[0].second);
  const CentredSphere sphere;
  SynthesisOptions options;
  options.num_grasps = 6;
  options.link_penetration = false;  // the pieces alone decide
  options.retry.max_wrench_resistance = 0.0;
  const SynthesisResult plain = synthesize(hand, sphere.object, options);
  const std::vector<TriangleMesh> around = {Shape::box(Eigen::Vector3d::Constant(1.0)).tessellate()};
  TriangleMesh far_away = Shape::box(Eigen::Vector3d::Constant(0.01)).tessellate();
  far_away.vertices.col(0).array() += 5.0;
  const SynthesisResult sunk =
      synthesize(hand, SynthesisObject{sphere.field, sphere.object.surface, &around}, options);
  const std::vector<TriangleMesh> far_pieces = {far_away};
  const SynthesisResult clear =
      synthesize(hand, SynthesisObject{sphere.field, sphere.object.surface, &far_pieces}, options);
  for (int i = 0; i < options.num_grasps; ++i) {
    EXPECT_EQ(plain.grasps[i].attempts, 1) << "grasp " << i;
    EXPECT_EQ(sunk.grasps[i].attempts, options.retry.max_attempts) << "grasp " << i;
    EXPECT_EQ(clear.grasps[i].attempts, 1) << "grasp " << i;
    EXPECT_EQ(clear.grasps[i].q_full, plain.grasps[i].q_full) << "grasp " << i;
    EXPECT_EQ(sunk.grasps[i].seed, plain.grasps[i].seed);
  }
  // Without closing poses there is no pre-grasp to check.
  options.closing_poses.pregrasp_distance = 0.0;
  const SynthesisResult no_pregrasp =
      synthesize(hand, SynthesisObject{sphere.field, sphere.object.surface, &around}, options);
  for (const SynthesizedGrasp& grasp : no_pregrasp.grasps) EXPECT_EQ(grasp.attempts, 1);
}

// Options of `num_grasps` grasps whose retries only the depths decide (no wrench limit; a pre-grasp limit of
// 2 mm), and the same with one attempt (a run without retries).
SynthesisOptions depths_decide(int num_grasps) {
  SynthesisOptions options;
  options.num_grasps = num_grasps;
  options.retry.max_wrench_resistance = 0.0;
  options.retry.max_piece_penetration = 0.002;
  return options;
}
SynthesisOptions with_one_attempt(SynthesisOptions options) {
  options.retry.max_attempts = 1;
  return options;
}

// Where the simulator's own depths are given (SynthesisObject::simulated_depths), the retries read them and
// not their probes: depths within the limits keep the grasps of a run without retries bit for bit, even
// inside a 1 m cube piece that the probes would find every pre-grasp deep in; a pre-grasp 3 mm into the
// object (the limit 2 mm), or a hand crossed by 6 mm (limit 5 mm), is made again every attempt. The depths
// are asked at each grasp and its pre-grasp (Allegro, the 4 cm sphere).
TEST(Synthesis, TheSimulatorsDepthsReplaceTheProbes) {
  const HandModel hand = HandModel::from_urdf(testing::shared_hand_urdfs()[0].second);
  const CentredSphere sphere;
  SynthesisOptions options = depths_decide(4);
  const SynthesisResult once = synthesize(hand, sphere.object, with_one_attempt(options));
  const std::vector<TriangleMesh> around = {Shape::box(Eigen::Vector3d::Constant(1.0)).tessellate()};
  std::mutex mutex;
  std::vector<Eigen::VectorXd> asked;
  const auto made_with = [&](SimulatedDepths depths) {
    asked.clear();
    const SynthesisObject object{sphere.field, sphere.object.surface, &around,
                                 [&, depths](const Eigen::VectorXd& q_full) {
                                   const std::lock_guard<std::mutex> lock(mutex);
                                   asked.push_back(q_full);
                                   return depths;
                                 }};
    return synthesize(hand, object, options);
  };
  const SynthesisResult within = made_with({0.0019, 0.0049});
  for (int i = 0; i < options.num_grasps; ++i) {
    const SynthesizedGrasp& grasp = within.grasps[i];
    EXPECT_EQ(grasp.attempts, 1) << "grasp " << i;
    EXPECT_EQ(grasp.q_full, once.grasps[i].q_full) << "grasp " << i;
    for (const Eigen::VectorXd* pose : {&grasp.q_full, &grasp.q_pregrasp})
      EXPECT_TRUE(std::find(asked.begin(), asked.end(), *pose) != asked.end()) << "grasp " << i;
  }
  EXPECT_EQ(asked.size(), 2u * options.num_grasps);
  for (const SimulatedDepths beyond : {SimulatedDepths{0.003, 0.0}, SimulatedDepths{0.0, 0.006}})
    for (const SynthesizedGrasp& grasp : made_with(beyond).grasps)
      EXPECT_EQ(grasp.attempts, options.retry.max_attempts) << beyond.object << " " << beyond.self;
}

// Where the simulator's closing is given (SynthesisObject::simulated_closing), the retries read it at each
// grasp with its own pre-grasp and squeeze: a closing within the limits (1 cm, 10 degrees) keeps the grasps
// of a run without retries bit for bit; one that moves or turns the object beyond them, or fails, makes every
// attempt; and of attempts all beyond, the one whose closing moved the object least is kept (Allegro, the
// 4 cm sphere, one thread so that each grasp's attempts are asked in a row).
TEST(Synthesis, AGraspWhoseSimulatedClosingPushesTheObjectIsMadeAgain) {
  const HandModel hand = HandModel::from_urdf(testing::shared_hand_urdfs()[0].second);
  const CentredSphere sphere;
  SynthesisOptions options = depths_decide(4);
  options.threads = 1;
  const SynthesisResult once = synthesize(hand, sphere.object, with_one_attempt(options));
  struct Asked {
    Eigen::VectorXd q_full, q_pregrasp, q_squeeze;
    double displacement;
  };
  std::vector<Asked> asked;
  const auto made_with = [&](std::function<SimulatedClosing(const Eigen::VectorXd&)> closing) {
    asked.clear();
    SynthesisObject object{sphere.field, sphere.object.surface, nullptr,
                           [](const Eigen::VectorXd&) { return SimulatedDepths{}; }};
    object.simulated_closing = [&, closing](const Eigen::VectorXd& q_full, const Eigen::VectorXd& q_pregrasp,
                                            const Eigen::VectorXd& q_squeeze) {
      const SimulatedClosing c = closing(q_full);
      asked.push_back({q_full, q_pregrasp, q_squeeze, c.displacement});
      return c;
    };
    return synthesize(hand, object, options);
  };
  const double degree = M_PI / 180.0;
  const SynthesisResult within = made_with([&](const Eigen::VectorXd&) {
    return SimulatedClosing{0.0099, 9.9 * degree, false};
  });
  ASSERT_EQ(asked.size(), static_cast<size_t>(options.num_grasps));
  for (int i = 0; i < options.num_grasps; ++i) {
    const SynthesizedGrasp& grasp = within.grasps[i];
    EXPECT_EQ(grasp.attempts, 1) << "grasp " << i;
    EXPECT_EQ(grasp.q_full, once.grasps[i].q_full) << "grasp " << i;
    EXPECT_EQ(asked[i].q_full, grasp.q_full) << "grasp " << i;
    EXPECT_EQ(asked[i].q_pregrasp, grasp.q_pregrasp) << "grasp " << i;
    EXPECT_EQ(asked[i].q_squeeze, grasp.q_squeeze) << "grasp " << i;
  }
  for (const SimulatedClosing beyond :
       {SimulatedClosing{0.0101, 0.0, false}, SimulatedClosing{0.0, 10.1 * degree, false},
        SimulatedClosing{0.0, 0.0, true}})
    for (const SynthesizedGrasp& grasp : made_with([&](const Eigen::VectorXd&) { return beyond; }).grasps)
      EXPECT_EQ(grasp.attempts, options.retry.max_attempts)
          << beyond.displacement << " " << beyond.rotation << " " << beyond.failed;
  // Every attempt beyond, by an amount that depends on its grasp: the least is kept.
  const SynthesisResult least = made_with([](const Eigen::VectorXd& q_full) {
    const double spread = std::abs(std::sin(1e4 * q_full.sum()));
    return SimulatedClosing{0.02 + 0.01 * spread, 0.0, false};
  });
  ASSERT_EQ(asked.size(), static_cast<size_t>(options.num_grasps * options.retry.max_attempts));
  for (const SynthesizedGrasp& grasp : least.grasps) {
    const auto kept =
        std::find_if(asked.begin(), asked.end(), [&](const Asked& a) { return a.q_full == grasp.q_full; });
    ASSERT_NE(kept, asked.end());
    const auto first =
        asked.begin() + (kept - asked.begin()) / options.retry.max_attempts * options.retry.max_attempts;
    for (auto a = first; a != first + options.retry.max_attempts; ++a)
      EXPECT_LE(kept->displacement, a->displacement);
  }
}

// A pre-grasp beyond the limits first opens further (RetryOptions::max_pregrasp_distance): with a simulator
// whose object is the energy's 4 cm sphere grown by 8 mm (depths of the hand's point cloud in it), a 5 mm
// pre-grasp still sits inside; opened in 5 mm steps up to 2 cm, each grasp whose pre-grasp comes clear is
// kept at its first attempt with the bits of a run without retries, and without the opening the same
// grasps are made again (Allegro).
TEST(Synthesis, APreGraspInsideTheSimulatorsObjectOpensFurtherBeforeTheGraspIsMadeAgain) {
  const HandModel hand = HandModel::from_urdf(testing::shared_hand_urdfs()[0].second);
  const CentredSphere sphere;
  const double grown = 0.04 + 0.008;
  const auto depth_in_grown_sphere = [&](const Eigen::VectorXd& q_full) {
    HandData data(hand);
    forward_kinematics(hand, data, q_full);
    const HandPointCloud& cloud = hand.point_cloud();
    double deepest = 0.0;
    for (int k = 0; k < cloud.size(); ++k)
      deepest = std::max(deepest, grown - (data.X_WL[cloud.link[k]] * cloud.p_L.row(k).transpose()).norm());
    return deepest;
  };
  const SynthesisObject object{sphere.field, sphere.object.surface, nullptr,
                               [&](const Eigen::VectorXd& q_full) {
                                 return SimulatedDepths{depth_in_grown_sphere(q_full), 0.0};
                               }};
  SynthesisOptions options = depths_decide(8);
  const SynthesisResult once = synthesize(hand, sphere.object, with_one_attempt(options));
  options.retry.max_pregrasp_distance = 0.02;
  const SynthesisResult opened = synthesize(hand, object, options);
  options.retry.max_pregrasp_distance = 0.0;
  const SynthesisResult not_opened = synthesize(hand, object, options);
  int cleared = 0;
  for (int i = 0; i < options.num_grasps; ++i) {
    const SynthesizedGrasp& first = once.grasps[i];
    const SynthesizedGrasp& kept = opened.grasps[i];
    const double first_depth = depth_in_grown_sphere(first.q_pregrasp);
    if (kept.attempts != 1) continue;
    EXPECT_EQ(kept.q_full, first.q_full) << "grasp " << i;
    EXPECT_EQ(kept.q_squeeze, first.q_squeeze) << "grasp " << i;
    EXPECT_LE(depth_in_grown_sphere(kept.q_pregrasp), options.retry.max_piece_penetration) << "grasp " << i;
    if (first_depth > options.retry.max_piece_penetration) {
      ++cleared;
      EXPECT_NE(kept.q_pregrasp, first.q_pregrasp) << "grasp " << i;
      EXPECT_GT(not_opened.grasps[i].attempts, 1)
          << "grasp " << i << ": made again only with the opening off";
    } else {
      EXPECT_EQ(kept.q_pregrasp, first.q_pregrasp) << "grasp " << i;
    }
  }
  EXPECT_GT(cleared, 0) << "no pre-grasp was opened clear: the test tests nothing";
  options.retry.max_pregrasp_distance = -0.01;
  EXPECT_THROW(check_synthesis_options(options), InputError);
}

// A grasp given its start (initial_q_full) that breaks the retry limits is made again from the initialiser,
// not from the same start, where the optimiser would make the same grasp again: a box piece around the given
// start's hand, far from the sphere, sinks attempt 0 and no other (Allegro, the 4 cm sphere; no exploration
// or refinement, so each grasp stays where it starts).
TEST(Synthesis, AGivenStartThatBreaksTheRetryLimitsIsMadeAgainFromTheInitialiser) {
  const HandModel hand = HandModel::from_urdf(testing::shared_hand_urdfs()[0].second);
  const CentredSphere sphere;
  SynthesisOptions options;
  options.num_grasps = 3;
  options.link_penetration = false;           // the pieces alone decide
  options.retry.max_wrench_resistance = 0.0;  // until the last part
  options.explorer.steps = 0;
  options.solver = RefinementSolver::kExploreOnly;
  Eigen::VectorXd start = hand.canonical_full_configuration();
  start[0] = 0.8;  // the base 0.8 m along x
  options.initial_q_full = {start};
  TriangleMesh box = Shape::box(Eigen::Vector3d::Constant(0.6)).tessellate();
  box.vertices.col(0).array() += 0.8;
  const std::vector<TriangleMesh> pieces = {box};
  const SynthesisObject object{sphere.field, sphere.object.surface, &pieces};
  const SynthesisResult retried = synthesize(hand, object, options);
  options.retry.max_attempts = 1;
  const SynthesisResult kept = synthesize(hand, object, options);
  for (int i = 0; i < options.num_grasps; ++i) {
    EXPECT_EQ(retried.grasps[i].attempts, 2) << "grasp " << i;
    EXPECT_EQ(retried.grasps[i].attempt, 1) << "grasp " << i;
    EXPECT_LT(retried.grasps[i].q_full.head<3>().norm(), 0.4) << "grasp " << i << ": not around the sphere";
    // With one attempt, each grasp stays on its given start.
    EXPECT_EQ(kept.grasps[i].attempts, 1);
    EXPECT_LT((kept.grasps[i].q_full - start).cwiseAbs().maxCoeff(), 1e-12) << "grasp " << i;
  }
  // A wrench limit no attempt meets: every grasp uses all three attempts, and the sunk start is not the one
  // kept.
  options.retry.max_attempts = 3;
  options.retry.max_wrench_resistance = 1e-6;
  options.num_grasps = 8;
  const SynthesisResult weak = synthesize(hand, object, options);
  for (int i = 0; i < options.num_grasps; ++i) {
    EXPECT_EQ(weak.grasps[i].attempts, 3) << "grasp " << i;
    EXPECT_NE(weak.grasps[i].attempt, 0) << "grasp " << i << ": the sunk start was kept";
  }
}

// Attempts rank first by the limits the strict test fails at once, then by how far they break the rest: a
// crossed or sunk attempt comes after every clear one, however weak, and an earlier rule (the largest
// ratio of all) kept a grasp crossed by 6 mm (ratio 1.2) before a clear one of wrench energy 1.5 times its
// limit.
TEST(Synthesis, AttemptsBeyondTheStrictTestsImmediateLimitsRankLast) {
  const RetryScore clear_weak{false, 1.5}, crossed{true, 1.2}, deeper{true, 3.0}, firm{false, 0.7};
  EXPECT_LT(clear_weak, crossed);
  EXPECT_FALSE(crossed < clear_weak);
  EXPECT_LT(crossed, deeper);
  EXPECT_LT(firm, clear_weak);
  EXPECT_TRUE(firm.within());
  EXPECT_FALSE(clear_weak.within());
  EXPECT_FALSE((RetryScore{true, 0.5}.within()));
}

// The optional DFC rank term enters the energy only with a positive weight, and the energy recorded for it
// is the term evaluated afresh at the grasp (Barrett on the ContactDB apple: three contacts, where about a
// third of the grasps end with the term active).
TEST(Synthesis, RankTermJoinsTheEnergyWithItsWeight) {
  const HandModel hand = HandModel::from_urdf(testing::shared_hand_urdfs()[2].second);
  const ContactDbApple apple;
  SynthesisOptions options;
  options.num_grasps = 16;
  options.seed = 11;
  // Without the wrench term, as DexGraspNet: with it every final contact set here is of full rank, and the
  // rank term is zero at every grasp (measured: 0 of 16), which would leave the comparison below empty.
  options.weights.wrench_resistance = 0.0;
  const SynthesisResult without = synthesize(hand, apple.object, options);
  EXPECT_EQ(std::count(without.term_names.begin(), without.term_names.end(), "force_closure_rank"), 0);
  options.weights.force_closure_rank = 1e3;
  const SynthesisResult with = synthesize(hand, apple.object, options);
  const auto found = std::find(with.term_names.begin(), with.term_names.end(), "force_closure_rank");
  ASSERT_NE(found, with.term_names.end());
  const size_t column = found - with.term_names.begin();
  const ContactCandidates candidates = synthesis_contact_candidates(hand, options);
  int active = 0;
  for (const SynthesizedGrasp& grasp : with.grasps) {
    HandData data(hand);
    const Eigen::VectorXd q = hand.independent_from_full(grasp.q_full);
    forward_kinematics(hand, data, grasp.q_full);
    const std::vector<LinkPoint> contacts = candidates.select(grasp.contacts);
    Eigen::VectorXd r(6);
    ForceClosureRankTerm().evaluate(TermInput{hand, data, q, apple.field, contacts}, r, nullptr);
    active += r.squaredNorm() > 0.0;
    EXPECT_NEAR(grasp.terms[column], 1e3 * r.squaredNorm(), 1e-9 * std::max(1.0, grasp.terms[column]));
  }
  std::cout << "rank term active at " << active << " of " << with.grasps.size() << " grasps\n";
  EXPECT_GT(active, 0);  // else the comparison above says nothing
}

// Contacts on the phalanges: the links before each fingertip link, as Barrett's URDF chains them (read off
// the file: base_link -> finger_N_prox_link -> finger_N_med_link -> finger_N_dist_link for fingers 1 and 2;
// finger 3 has no proximal link of its own), never the base that all fingers share. The fingertips' lists
// stay those of one link per finger.
TEST(Synthesis, ContactLinksFollowEachFingerTowardsThePalm) {
  const HandModel hand =
      HandModel::from_urdf(testing::shared_assets() / "hands/barrett_hand/bhand_model.urdf");
  const ContactCandidates tips = ContactCandidates::from_hand(hand, 8, 3);
  const auto link_names = [&](const ContactCandidates& candidates) {
    std::vector<std::string> names;
    for (const auto& finger : candidates.per_finger) {
      for (const LinkPoint& point : finger) EXPECT_EQ(point.link, finger.front().link);
      names.push_back(hand.link(finger.front().link).name);
    }
    return names;
  };
  const std::vector<std::string> tip_links = {"finger_1_dist_link", "finger_2_dist_link",
                                              "finger_3_dist_link"};
  EXPECT_EQ(link_names(tips), tip_links);
  std::vector<std::string> two = tip_links;
  for (const char* name : {"finger_1_med_liink", "finger_2_med_link", "finger_3_med_link"})
    two.push_back(name);
  EXPECT_EQ(link_names(ContactCandidates::from_hand(hand, 8, 3, 2)), two);
  const std::vector<std::string> three = {"finger_1_dist_link", "finger_2_dist_link", "finger_3_dist_link",
                                          "finger_1_med_liink", "finger_1_prox_link", "finger_2_med_link",
                                          "finger_2_prox_link", "finger_3_med_link"};
  const ContactCandidates wrapped = ContactCandidates::from_hand(hand, 8, 3, 3);
  EXPECT_EQ(link_names(wrapped), three);
  for (int f = 0; f < tips.num_fingers(); ++f)
    for (int i = 0; i < 8; ++i) EXPECT_EQ(wrapped.per_finger[f][i].p_L, tips.per_finger[f][i].p_L);

  // Synthesis with them: each grasp has a contact per list, and the phalanges end nearer the surface than
  // in fingertip grasps of the same seeds (there: their nearest candidate; the field's distance at the
  // points, from forward kinematics).
  const ContactDbApple apple;
  SynthesisOptions options;
  options.num_grasps = 6;
  options.retry.max_attempts = 1;  // the same starts for both: the retries keep other attempts for each
  options.contact_links_per_finger = 1;
  const SynthesisResult fingertip_grasps = synthesize(hand, apple.object, options);
  options.contact_links_per_finger = 2;
  const SynthesisResult phalanx_grasps = synthesize(hand, apple.object, options);
  const ContactCandidates used = synthesis_contact_candidates(hand, options);
  HandData data(hand);
  const auto phalanx_gaps = [&](const SynthesisResult& result, bool chosen) {
    std::vector<double> gaps;
    for (const SynthesizedGrasp& grasp : result.grasps) {
      forward_kinematics(hand, data, grasp.q_full);
      const std::vector<int> nearest = used.nearest_to_surface(data, apple.field);
      for (int f = 3; f < used.num_fingers(); ++f) {
        const LinkPoint& point = used.per_finger[f][chosen ? grasp.contacts.at(f) : nearest[f]];
        gaps.push_back(
            std::abs(apple.field.signed_distance(data.X_WL[point.link] * point.p_L, nullptr, nullptr)));
      }
    }
    return median(gaps);
  };
  for (const SynthesizedGrasp& grasp : phalanx_grasps.grasps) EXPECT_EQ(grasp.contacts.size(), 6u);
  const double fingertip_only = phalanx_gaps(fingertip_grasps, false),
               with_phalanges = phalanx_gaps(phalanx_grasps, true);
  std::cout << "median phalanx gap " << 1000 * fingertip_only << " mm in fingertip grasps, "
            << 1000 * with_phalanges << " mm with phalanx contacts\n";
  EXPECT_LT(with_phalanges, 0.5 * fingertip_only);
  SynthesisOptions bad;
  bad.contact_links_per_finger = 4;
  EXPECT_THROW(check_synthesis_options(bad), InputError);
}

// A per-hand contact file replaces the automatic candidates: the grasps touch the sphere at its points
// (checked with forward kinematics and the sphere's closed-form distance), and bad files name the entry.
TEST(Synthesis, ContactOverrideFileGivesTheContactPoints) {
  const HandModel hand = HandModel::from_urdf(testing::shared_hand_urdfs()[0].second);
  const ContactCandidates automatic = ContactCandidates::from_hand(hand, 8, 1);
  const std::filesystem::path file = std::filesystem::temp_directory_path() / "dexsynth_test_contacts.json";
  {
    std::ofstream out(file);
    out << "{\"fingers\": [";
    for (int f = 0; f < automatic.num_fingers(); ++f) {
      out << (f ? "," : "") << "{\"link\": \"" << hand.link(automatic.per_finger[f][0].link).name
          << "\", \"points\": [";
      for (int i = 0; i < 2; ++i) {
        const Eigen::Vector3d& p = automatic.per_finger[f][i].p_L;
        out << (i ? "," : "") << "[" << p.x() << "," << p.y() << "," << p.z() << "]";
      }
      out << "]}";
    }
    out << "]}";
  }
  const ContactCandidates loaded = ContactCandidates::from_file(hand, file);
  ASSERT_EQ(loaded.num_fingers(), automatic.num_fingers());
  EXPECT_LT((loaded.per_finger[1][1].p_L - automatic.per_finger[1][1].p_L).norm(), 1e-5);

  const CentredSphere sphere;
  const SynthesisObject& object = sphere.object;
  SynthesisOptions options;
  options.num_grasps = 8;
  options.seed = 5;
  options.contact_file = file;
  options.link_penetration = false;  // the 2 mm gap bound is the contact terms' (the link terms widen it)
  const SynthesisResult result = synthesize(hand, object, options);
  HandData data(hand);
  std::vector<double> gaps;
  for (const SynthesizedGrasp& grasp : result.grasps) {
    forward_kinematics(hand, data, grasp.q_full);
    double worst = 0.0;
    for (int f = 0; f < loaded.num_fingers(); ++f) {
      ASSERT_LT(grasp.contacts[f], 2);
      const LinkPoint& point = loaded.per_finger[f][grasp.contacts[f]];
      worst = std::max(worst, std::abs((data.X_WL[point.link] * point.p_L).norm() - 0.04));
    }
    EXPECT_NEAR(worst, grasp.max_contact_distance, 1e-9);
    gaps.push_back(worst);
  }
  EXPECT_LT(median(gaps), 2e-3);

  std::ofstream(file) << "{\"fingers\": [{\"link\": \"no_such_link\", \"points\": [[0, 0, 0]]}]}";
  try {
    ContactCandidates::from_file(hand, file);
    FAIL() << "expected an error";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("fingers[0]: hand"), std::string::npos) << error.what();
  }
  std::ofstream(file) << "{\"fingers\": [{\"link\": \"" << hand.link(automatic.per_finger[0][0].link).name
                      << "\", \"points\": [[0, 0]]}]}";
  EXPECT_THROW(ContactCandidates::from_file(hand, file), InputError);
  std::filesystem::remove(file);
}

TEST(Synthesis, SameSeedSameGraspsWhateverTheThreadCount) {
  const HandModel hand = HandModel::from_urdf(testing::demo_hand_urdf());
  const SphereField field(Eigen::Vector3d(0.0, 0.0, 0.0), 0.03);
  const SynthesisObject object{field, sphere_surface(Eigen::Vector3d::Zero(), 0.03, 1024)};
  SynthesisOptions options;
  options.num_grasps = 6;
  options.seed = 11;
  options.threads = 1;
  const SynthesisResult one = synthesize(hand, object, options);
  options.threads = 2;
  const SynthesisResult two = synthesize(hand, object, options);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(one.grasps[i].q_full, two.grasps[i].q_full) << i;
    EXPECT_EQ(one.grasps[i].terms, two.grasps[i].terms) << i;
  }
  options.seed = 12;
  EXPECT_NE(synthesize(hand, object, options).grasps[0].q_full, one.grasps[0].q_full);
}

// Ipopt polishes run in parallel with the dense solver: the grasps are the same bits on 1 and 2 threads.
TEST(Synthesis, IpoptGraspsAreTheSameWhateverTheThreadCount) {
  const HandModel hand = HandModel::from_urdf(testing::shared_hand_urdfs()[0].second);
  const CentredSphere sphere;
  SynthesisOptions options;
  options.num_grasps = 8;
  options.seed = 5;
  options.solver = RefinementSolver::kIpopt;
  options.threads = 1;
  const SynthesisResult one = synthesize(hand, sphere.object, options);
  options.threads = 2;
  const SynthesisResult two = synthesize(hand, sphere.object, options);
  for (int i = 0; i < options.num_grasps; ++i) {
    EXPECT_EQ(one.grasps[i].q_full, two.grasps[i].q_full) << i;
    EXPECT_EQ(one.grasps[i].terms, two.grasps[i].terms) << i;
    EXPECT_EQ(one.grasps[i].summary.iterations, two.grasps[i].summary.iterations) << i;
  }
}

TEST(Synthesis, PalmConeHolds) {
  const HandModel hand = HandModel::from_urdf(testing::shared_hand_urdfs()[0].second);
  const CentredSphere sphere;
  const SynthesisObject& object = sphere.object;
  SynthesisOptions options;
  options.num_grasps = 6;
  options.palm = PalmConstraint{Eigen::Vector3d(0, 0, -1), 20.0};
  const SynthesisResult result = synthesize(hand, object, options);
  const PalmFrame palm = estimate_palm_frame(hand);
  HandData data(hand);
  for (const SynthesizedGrasp& grasp : result.grasps) {
    forward_kinematics(hand, data, grasp.q_full);
    const Eigen::Vector3d a_W = data.X_WL[palm.link].linear() * palm.approach_P;
    EXPECT_GT(a_W.dot(Eigen::Vector3d(0, 0, -1)), std::cos(22.0 * M_PI / 180)) << a_W.transpose();
  }
}

TEST(Synthesis, BadOptionsAreRefused) {
  const HandModel hand = HandModel::from_urdf(testing::demo_hand_urdf());
  const SphereField field(Eigen::Vector3d::Zero(), 0.03);
  const SynthesisObject object{field, sphere_surface(Eigen::Vector3d::Zero(), 0.03, 256)};
  SynthesisOptions options;
  options.num_grasps = 0;
  EXPECT_THROW(synthesize(hand, object, options), InputError);
  options.num_grasps = 1;
  const SphereField speck(Eigen::Vector3d::Zero(), 0.001);
  EXPECT_THROW(
      synthesize(hand, SynthesisObject{speck, sphere_surface(Eigen::Vector3d::Zero(), 0.001, 64)}, options),
      InputError);
  options.palm = PalmConstraint{Eigen::Vector3d(0, 0, 1), 10.0};
  options.table = TableConstraint{Eigen::Vector3d::UnitZ(), -0.03};
  EXPECT_THROW(synthesize(hand, object, options), InputError);
  options.palm.reset();
  options.table.reset();
  options.nlopt.algorithm = "LD_NOT_AN_ALGORITHM";
  EXPECT_THROW(synthesize(hand, object, options), InputError);
  options.nlopt.algorithm = "LD_SLSQP";
  Eigen::VectorXd q = hand.canonical_full_configuration();
  q[7] = NAN;
  options.initial_q_full = {q};
  EXPECT_THROW(synthesize(hand, object, options), InputError);
}

}  // namespace
}  // namespace dexsynth
