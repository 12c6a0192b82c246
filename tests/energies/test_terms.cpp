// Energy terms: analytic Jacobians against central differences on every shared hand near objects,
// force closure closed forms, the palm frame, ranking.

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <numeric>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "dexsynth/core/derivative_check.h"
#include "dexsynth/core/error.h"
#include "dexsynth/energies/grasp_energy.h"
#include "dexsynth/energies/hand_collision.h"
#include "dexsynth/energies/nonnegative_least_squares.h"
#include "dexsynth/energies/object_model_field.h"
#include "test_support.h"

namespace dexsynth {
namespace {

const HandModel& hand(const std::string& label) {
  static std::map<std::string, HandModel> cache;
  auto found = cache.find(label);
  if (found != cache.end()) return found->second;
  if (label == "demo")
    return cache.emplace(label, HandModel::from_urdf(testing::demo_hand_urdf())).first->second;
  for (const auto& [name, path] : testing::shared_hand_urdfs())
    if (name == label) return cache.emplace(label, HandModel::from_urdf(path)).first->second;
  throw std::runtime_error("unknown hand " + label);
}

/// A random configuration whose fingertips surround `centre`: random joints and orientation, then the
/// base shifted so the tips' centroid lands within 2 cm of the centre.
Eigen::VectorXd configuration_near(const HandModel& model, const Eigen::Vector3d& centre, Random& random) {
  Eigen::VectorXd q(model.num_independent());
  const Eigen::VectorXd lower = model.independent_lower(), upper = model.independent_upper();
  for (int i = 0; i < q.size(); ++i) q[i] = random.uniform(lower[i], upper[i]);
  for (int i = 0; i < 3; ++i) q[i] = 0.0;
  HandData data(model);
  forward_kinematics(model, data, model.full_from_independent(q));
  Eigen::Vector3d tips = Eigen::Vector3d::Zero();
  for (const FingerTip& tip : model.finger_tips()) tips += data.X_WL[tip.tip_link].translation();
  tips /= model.finger_tips().size();
  const Eigen::Vector3d shift = centre - tips + 0.02 * random.unit_vector() * random.uniform();
  q.head<3>() = shift;
  return q;
}

const HandCollisionModel& collision_model(const HandModel& model) {
  static std::map<const HandModel*, std::unique_ptr<HandCollisionModel>> cache;
  auto& entry = cache[&model];
  if (!entry) entry = std::make_unique<HandCollisionModel>(model);
  return *entry;
}

std::vector<std::shared_ptr<const EnergyTerm>> all_terms(const HandModel& model,
                                                         const Eigen::Vector3d& centre) {
  // Object points for the object-in-hand term: any fixed world points near the hand will do.
  Random random(77);
  Points3 object_points(300, 3);
  for (int j = 0; j < 300; ++j)
    object_points.row(j) = (centre + 0.06 * random.uniform() * random.unit_vector()).transpose();
  std::vector<LinkPoint> cloud;
  for (int k = 0; k < model.point_cloud().size(); ++k)
    cloud.push_back({model.point_cloud().link[k], model.point_cloud().p_L.row(k).transpose()});
  std::vector<LinkPoint> probes;
  for (int k = 0; k < model.point_cloud().size(); k += 4)
    probes.push_back({model.point_cloud().link[k], model.point_cloud().p_L.row(k).transpose()});
  const PalmFrame palm = estimate_palm_frame(model);
  return {std::make_shared<ForceClosureTerm>(),
          std::make_shared<ForceClosureRankTerm>(10.0),  // above every eigenvalue here: all six rows active
          std::make_shared<WrenchResistanceTerm>(),
          std::make_shared<ContactDistanceTerm>(),
          std::shared_ptr<const EnergyTerm>(HandPenetrationTerm::from_point_cloud(model, 0.002)),
          std::make_shared<JointLimitTerm>(),
          std::make_shared<PalmOrientationTerm>(palm, Eigen::Vector3d(0, 0, -1), 0.3),
          std::make_shared<TablePlaneTerm>(probes, Eigen::Vector3d(0, 0.3, 1), -0.03),
          std::make_shared<ObjectInHandTerm>(collision_model(model), object_points),
          std::make_shared<SelfPenetrationTerm>(collision_model(model), cloud)};
}

/// Worst relative error of each term's Jacobian over `samples` configurations near the object. The energies
/// are piecewise smooth (hinges, grid cells): where a kink lies inside the difference stencil, differences
/// with two step sizes disagree with each other, and that sample says nothing about the Jacobian; such
/// samples are skipped and counted, and at most a tenth of them may be.
std::map<std::string, double> worst_term_errors(const HandModel& model, const ObjectField& object,
                                                int samples, std::uint64_t seed,
                                                std::map<std::string, std::string>* where) {
  Random random(seed);
  const ContactCandidates candidates = ContactCandidates::from_hand(model, 8, seed);
  std::map<std::string, double> worst;
  HandData data(model);
  for (const auto& term : all_terms(model, object.centre_of_mass())) {
    int skipped = 0;
    for (int s = 0; s < samples; ++s) {
      Eigen::VectorXd q = configuration_near(model, object.centre_of_mass(), random);
      if (term->name() == "joint_limits") q += 0.2 * Eigen::VectorXd::Random(q.size());  // some outside
      std::vector<int> choice;
      for (const auto& finger : candidates.per_finger)
        choice.push_back(static_cast<int>(random.index(finger.size())));
      const std::vector<LinkPoint> contacts = candidates.select(choice);
      const int m = term->num_residuals(model, static_cast<int>(contacts.size()));
      const auto term_residuals = [&](const Eigen::VectorXd& x) {
        HandData probe(model);
        forward_kinematics(model, probe, model.full_from_independent(x));
        Eigen::VectorXd r(m);
        term->evaluate(TermInput{model, probe, x, object, contacts}, r, nullptr);
        return r;
      };
      forward_kinematics(model, data, model.full_from_independent(q));
      Eigen::VectorXd r(m);
      Eigen::MatrixXd J_term(m, model.num_independent());
      Eigen::Ref<Eigen::MatrixXd> J_ref = J_term;
      term->evaluate(TermInput{model, data, q, object, contacts}, r, &J_ref);
      EXPECT_EQ(r, term_residuals(q)) << term->name() << ": residuals differ with and without the Jacobian";
      // A term whose Jacobian rows are not dr/dq promises the gradient 2 J^T r of ||r||^2: check that.
      const bool rows = term->jacobian_rows_exact();
      const std::function<Eigen::VectorXd(const Eigen::VectorXd&)> residuals =
          rows ? std::function<Eigen::VectorXd(const Eigen::VectorXd&)>(term_residuals)
               : [&](const Eigen::VectorXd& x) {
                   return Eigen::VectorXd::Constant(1, term_residuals(x).squaredNorm());
                 };
      const Eigen::MatrixXd J = rows ? J_term : Eigen::MatrixXd(2.0 * r.transpose() * J_term);
      const DerivativeCheckResult check = check_derivatives(residuals, q, J, 1e-7);
      if (check.worst_relative_error > 1e-5) {
        const DerivativeCheckResult finer = check_derivatives(residuals, q, J, 2.5e-8);
        const double scale = std::max(J.cwiseAbs().maxCoeff(), 1e-12);
        if ((finer.numeric - check.numeric).cwiseAbs().maxCoeff() / scale > 1e-4) {
          ++skipped;
          continue;
        }
      }
      if (check.worst_relative_error > worst[term->name()]) {
        worst[term->name()] = check.worst_relative_error;
        if (where) (*where)[term->name()] = check.describe();
      }
    }
    EXPECT_LE(skipped, samples / 10) << term->name() << ": too many samples with a kink in the stencil";
  }
  return worst;
}

TEST(EnergyTerms, JacobiansMatchCentralDifferencesOnEverySharedHand) {
  const SphereField sphere(Eigen::Vector3d(0.01, -0.02, 0.03), 0.04);
  const RoundedBoxField box(Eigen::Vector3d(-0.01, 0.02, 0.0), Eigen::Vector3d(0.03, 0.05, 0.04), 0.008);
  const std::vector<std::string> labels = {"demo",         "allegro_left", "barrett",
                                           "shadow_right", "leap_right",   "inspire_right"};
  for (const std::string& label : labels) {
    for (const ObjectField* object :
         {static_cast<const ObjectField*>(&sphere), static_cast<const ObjectField*>(&box)}) {
      std::map<std::string, std::string> where;
      for (const auto& [term, error] : worst_term_errors(hand(label), *object, 50, 17, &where)) {
        EXPECT_LT(error, 1e-5) << label << " " << term << ": " << where[term];
        std::cout << label << " " << term << " worst relative error " << error << "\n";
      }
    }
  }
}

// 100 configurations per hand near real shared objects (50 each around two objects), cached grid queries.
TEST(EnergyTerms, JacobiansMatchCentralDifferencesNearSharedObjects) {
  const std::filesystem::path objects = testing::shared_assets() / "objects";
  ObjectOptions options;
  options.recenter_at_center_of_mass = true;
  const ObjectModel apple = ObjectModel::from_mesh_file(objects / "contactdb/apple/apple.stl", options);
  const ObjectModel banana = ObjectModel::from_mesh_file(objects / "ycb/banana/banana.obj", options);
  const ObjectModelField apple_field(apple, DistanceMode::kCached),
      banana_field(banana, DistanceMode::kCached);
  const std::vector<std::string> labels = {"allegro_left", "barrett", "shadow_right", "leap_right",
                                           "inspire_right"};
  for (const std::string& label : labels) {
    for (const ObjectField* field :
         {static_cast<const ObjectField*>(&apple_field), static_cast<const ObjectField*>(&banana_field)}) {
      std::map<std::string, std::string> where;
      for (const auto& [term, error] : worst_term_errors(hand(label), *field, 50, 23, &where)) {
        EXPECT_LT(error, 1e-5) << label << " " << term << ": " << where[term];
        std::cout << label << " near a shared object: " << term << " worst relative error " << error << "\n";
      }
    }
  }
}

TEST(ObjectFields, CachedFieldDerivativesAreThoseOfItsInterpolant) {
  ObjectOptions options;
  const ObjectModel mug =
      ObjectModel::from_mesh_file(testing::shared_assets() / "objects/contactdb/mug/mug.stl", options);
  const ObjectModelField cached(mug, DistanceMode::kCached), exact(mug, DistanceMode::kExact);
  Random random(4);
  const SurfaceSamples surface = mug.sample_surface(100, random);
  double worst_value = 0;
  for (int k = 0; k < 100; ++k) {
    // Near the surface, and a few well beyond the grid's padding.
    const double reach = k % 10 == 0 ? 0.08 : 0.004;
    const Eigen::Vector3d p = surface.points.row(k).transpose() + reach * random.unit_vector();
    Eigen::Vector3d gradient;
    Eigen::Matrix3d hessian;
    const double value = cached.signed_distance(p, &gradient, &hessian);
    if (reach < 0.01)
      worst_value = std::max(worst_value, std::abs(value - exact.signed_distance(p, nullptr, nullptr)));
    const auto f = [&](const Eigen::VectorXd& x) {
      return Eigen::VectorXd::Constant(1, cached.signed_distance(x, nullptr, nullptr));
    };
    const auto g = [&](const Eigen::VectorXd& x) {
      Eigen::Vector3d out;
      cached.signed_distance(x, &out, nullptr);
      return Eigen::VectorXd(out);
    };
    EXPECT_LT(check_derivatives(f, p, gradient.transpose(), 1e-9).worst_relative_error, 1e-5);
    const DerivativeCheckResult second = check_derivatives(g, p, hessian, 1e-9, 1.0);
    EXPECT_LT(second.worst_relative_error, 1e-4) << second.describe();
  }
  EXPECT_LT(worst_value, 0.002);  // the grid's error near the surface (docs/GEOMETRY.md has the table)
}

TEST(ObjectFields, GradientsAndHessiansMatchDifferences) {
  const SphereField sphere(Eigen::Vector3d(0.01, -0.02, 0.03), 0.04);
  const RoundedBoxField box(Eigen::Vector3d(-0.01, 0.02, 0.0), Eigen::Vector3d(0.03, 0.05, 0.04), 0.008);
  Random random(2);
  for (const ObjectField* field :
       {static_cast<const ObjectField*>(&sphere), static_cast<const ObjectField*>(&box)}) {
    for (int s = 0; s < 200; ++s) {
      const Eigen::Vector3d p = field->centre_of_mass() + 0.08 * random.unit_vector() * random.uniform();
      Eigen::Vector3d gradient;
      Eigen::Matrix3d hessian;
      field->signed_distance(p, &gradient, &hessian);
      const auto value = [&](const Eigen::VectorXd& x) {
        return Eigen::VectorXd::Constant(1, field->signed_distance(x, nullptr, nullptr));
      };
      const auto grad = [&](const Eigen::VectorXd& x) {
        Eigen::Vector3d g;
        field->signed_distance(x, &g, nullptr);
        return Eigen::VectorXd(g);
      };
      EXPECT_LT(check_derivatives(value, p, gradient.transpose(), 1e-7).worst_relative_error, 1e-6);
      EXPECT_LT(check_derivatives(grad, p, hessian, 1e-7, 1.0).worst_relative_error, 1e-4) << p.transpose();
    }
  }
  // The box's closed form: a point 1 cm outside a face, and the centre 3 cm from the nearest face.
  EXPECT_NEAR(box.signed_distance(Eigen::Vector3d(0.03, 0.02, 0.0), nullptr, nullptr), 0.01, 1e-15);
  EXPECT_NEAR(box.signed_distance(box.centre_of_mass(), nullptr, nullptr), -0.03, 1e-15);
}

/// Contacts placed directly in world: on the demo hand at q = 0 the palm frame is the world frame.
std::vector<LinkPoint> world_contacts(const HandModel& model, const std::vector<Eigen::Vector3d>& points) {
  std::vector<LinkPoint> contacts;
  for (const Eigen::Vector3d& p : points) contacts.push_back({model.base_link(), p});
  return contacts;
}

double force_closure(const HandModel& model, const ObjectField& object,
                     const std::vector<LinkPoint>& contacts) {
  HandData data(model);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(model.num_independent());
  forward_kinematics(model, data, model.full_from_independent(q));
  Eigen::VectorXd r(6);
  ForceClosureTerm().evaluate(TermInput{model, data, q, object, contacts}, r, nullptr);
  return r.squaredNorm();
}

TEST(ForceClosure, ZeroForARegularTetrahedronPositiveForOneSidedAndOriginInvariant) {
  const HandModel& model = hand("demo");
  for (const Eigen::Vector3d& centre : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.3, -0.2, 0.5)}) {
    const SphereField sphere(centre, 0.05);
    std::vector<Eigen::Vector3d> tetrahedron;
    for (const Eigen::Vector3d& v : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, -1, -1),
                                     Eigen::Vector3d(-1, 1, -1), Eigen::Vector3d(-1, -1, 1)})
      tetrahedron.push_back(centre + 0.05 * v.normalized());
    EXPECT_LT(force_closure(model, sphere, world_contacts(model, tetrahedron)), 1e-24);
    const std::vector<Eigen::Vector3d> one_side = {centre + Eigen::Vector3d(0.05, 0, 0),
                                                   centre + 0.05 * Eigen::Vector3d(1, 1, 0).normalized()};
    // Two inward normals on one side: |sum c|^2 = |(-1,0,0) + (-1,-1,0)/sqrt2|^2 = 2 + sqrt2.
    EXPECT_NEAR(force_closure(model, sphere, world_contacts(model, one_side)), 2 + std::sqrt(2.0), 1e-12);
  }
}

Eigen::VectorXd rank_residuals(const HandModel& model, const ObjectField& object,
                               const std::vector<LinkPoint>& contacts) {
  HandData data(model);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(model.num_independent());
  forward_kinematics(model, data, model.full_from_independent(q));
  Eigen::VectorXd r(6);
  ForceClosureRankTerm(0.01).evaluate(TermInput{model, data, q, object, contacts}, r, nullptr);
  return r;
}

// Closed forms: for contacts at a regular tetrahedron's vertices, |a_i| = s about the centre, G G^T =
// diag(4 I, 8 s^2 / 3 I) (sum a_i = 0, sum a_i a_i^T = 4 s^2 / 3 I); collinear contacts leave the rotation
// about their line unresisted (one eigenvalue 0).
TEST(ForceClosureRank, ClosedFormsForTetrahedraAndCollinearContacts) {
  const HandModel& model = hand("demo");
  for (const Eigen::Vector3d& centre : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.3, -0.2, 0.5)}) {
    const SphereField sphere(centre, 0.05);  // length scale = radius
    for (const double s : {1.0, 0.05}) {
      std::vector<Eigen::Vector3d> tetrahedron;
      for (const Eigen::Vector3d& v : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, -1, -1),
                                       Eigen::Vector3d(-1, 1, -1), Eigen::Vector3d(-1, -1, 1)})
        tetrahedron.push_back(centre + s * 0.05 * v.normalized());
      const Eigen::VectorXd r = rank_residuals(model, sphere, world_contacts(model, tetrahedron));
      const double rotational = std::max(0.01 - 8.0 * s * s / 3.0, 0.0);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(r[k], rotational, 1e-12) << "s = " << s;
      for (int k = 3; k < 6; ++k) EXPECT_NEAR(r[k], 0.0, 1e-12) << "s = " << s;
    }
    const std::vector<Eigen::Vector3d> opposite = {centre + Eigen::Vector3d(0.05, 0, 0),
                                                   centre - Eigen::Vector3d(0.05, 0, 0)};
    const Eigen::VectorXd r = rank_residuals(model, sphere, world_contacts(model, opposite));
    EXPECT_NEAR(r.maxCoeff(), 0.01, 1e-12);  // the zero eigenvalue
    EXPECT_NEAR(force_closure(model, sphere, world_contacts(model, opposite)), 0.0, 1e-24);
  }
}

// Against an independent solution: the same programme as the QP 1/2 x^T H x - g^T x with H = G^T G + cost I
// and g = G^T w, every subset of free variables solved as an equality-constrained problem in that form, the
// best feasible one kept (the optimum of a strictly convex QP is one of them).
TEST(NonnegativeLeastSquares, MatchesTheBestOfEveryActiveSetAndMeetsKkt) {
  Random random(5);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + static_cast<int>(random.index(10));
    WrenchMatrix G(6, n);
    for (int i = 0; i < G.size(); ++i) G.data()[i] = random.uniform(-1.0, 1.0);
    Wrench w;
    for (int i = 0; i < 6; ++i) w[i] = random.uniform(-1.0, 1.0);
    const double cost = random.uniform(0.01, 1.0);
    Eigen::MatrixXd H = G.transpose() * G;
    H.diagonal().array() += cost;
    const Eigen::VectorXd g = G.transpose() * w;
    const auto objective = [&](const Eigen::VectorXd& x) { return 0.5 * x.dot(H * x) - g.dot(x); };
    double best = 0.0;  // x = 0
    for (int mask = 1; mask < (1 << n); ++mask) {
      std::vector<int> set;
      for (int j = 0; j < n; ++j)
        if (mask & (1 << j)) set.push_back(j);
      Eigen::MatrixXd H_set(set.size(), set.size());
      Eigen::VectorXd g_set(set.size());
      for (size_t a = 0; a < set.size(); ++a) {
        g_set[a] = g[set[a]];
        for (size_t b = 0; b < set.size(); ++b) H_set(a, b) = H(set[a], set[b]);
      }
      const Eigen::VectorXd z = H_set.ldlt().solve(g_set);
      if (z.minCoeff() < 0.0) continue;
      Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
      for (size_t a = 0; a < set.size(); ++a) x[set[a]] = z[a];
      best = std::min(best, objective(x));
    }
    const NonnegativeLeastSquaresResult result = solve_nonnegative_least_squares(G, w, cost);
    ASSERT_TRUE(result.converged);
    EXPECT_GE(result.x.minCoeff(), 0.0);
    EXPECT_NEAR(objective(result.x), best, 1e-12 * (1.0 + std::abs(best))) << "trial " << trial;
    const Eigen::VectorXd gradient = H * result.x - g;
    Eigen::Matrix<double, 6, 6> gram = cost * Eigen::Matrix<double, 6, 6>::Identity();
    for (int j = 0; j < n; ++j) {
      EXPECT_GE(gradient[j], -1e-10);                      // no descent into the orthant
      EXPECT_NEAR(result.x[j] * gradient[j], 0.0, 1e-10);  // complementarity
      const bool listed = std::find(result.free.begin(), result.free.end(), j) != result.free.end();
      EXPECT_EQ(listed, result.x[j] > 0.0) << "trial " << trial << ", entry " << j;
      if (listed) gram += G.col(j) * G.col(j).transpose();
    }
    EXPECT_LT((result.free_gram - gram).norm(), 1e-12);
  }
}

/// Per-target energies E_k = ||r_k||^2 (7 residuals a target) of the wrench term.
std::vector<double> wrench_energies(const HandModel& model, const ObjectField& object,
                                    const std::vector<LinkPoint>& contacts,
                                    const WrenchResistanceTerm& term) {
  HandData data(model);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(model.num_independent());
  forward_kinematics(model, data, model.full_from_independent(q));
  Eigen::VectorXd r(term.num_residuals(model, static_cast<int>(contacts.size())));
  term.evaluate(TermInput{model, data, q, object, contacts}, r, nullptr);
  std::vector<double> energies;
  for (int k = 0; k < term.num_targets(); ++k) energies.push_back(r.segment<7>(7 * k).squaredNorm());
  return energies;
}

// Closed forms for two opposite contacts on a sphere (length scale = radius) along x. The push along +x is
// met by the contact whose inward normal is +x: its six edges all have unit x-component, so by symmetry
// each carries S / 6 and E = min_S (S - 1)^2 + eps S^2 / 6 = (eps / 6) / (1 + eps / 6). No edge has a
// torque about the contacts' line, so twists about x are not resisted at all: E = torque^2.
TEST(WrenchResistance, ClosedFormsForTwoOpposedContacts) {
  const HandModel& model = hand("demo");
  const Eigen::Vector3d centre(0.3, -0.2, 0.5);
  const SphereField sphere(centre, 0.05);
  const std::vector<LinkPoint> opposite =
      world_contacts(model, {centre + Eigen::Vector3d(0.05, 0, 0), centre - Eigen::Vector3d(0.05, 0, 0)});
  for (const double cost : {0.1, 1.0}) {
    WrenchResistanceTerm::Options options;
    options.force_cost = cost;
    options.torque = 0.7;
    const std::vector<double> energies =
        wrench_energies(model, sphere, opposite, WrenchResistanceTerm(options));
    ASSERT_EQ(energies.size(), 12u);
    const double push = (cost / 6.0) / (1.0 + cost / 6.0);
    EXPECT_NEAR(energies[0], push, 1e-12);  // +x force
    EXPECT_NEAR(energies[1], push, 1e-12);  // -x force, by the other contact
    EXPECT_NEAR(energies[6], 0.49, 1e-12);  // +x torque
    EXPECT_NEAR(energies[7], 0.49, 1e-12);  // -x torque
    // A push along y needs friction: more force than along the normals, so a higher price.
    EXPECT_GT(energies[2], push);
  }
  // A regular tetrahedron resists every push and twist better than the opposed pair.
  std::vector<Eigen::Vector3d> tetrahedron;
  for (const Eigen::Vector3d& v : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, -1, -1),
                                   Eigen::Vector3d(-1, 1, -1), Eigen::Vector3d(-1, -1, 1)})
    tetrahedron.push_back(centre + 0.05 * v.normalized());
  const WrenchResistanceTerm term;
  const std::vector<double> pair = wrench_energies(model, sphere, opposite, term);
  const std::vector<double> four = wrench_energies(model, sphere, world_contacts(model, tetrahedron), term);
  EXPECT_LT(std::accumulate(four.begin(), four.end(), 0.0), std::accumulate(pair.begin(), pair.end(), 0.0));
  EXPECT_THROW(WrenchResistanceTerm({.friction = 0.0}), InputError);
  EXPECT_THROW(WrenchResistanceTerm({.force_cost = 0.0}), InputError);
}

TEST(HandCollision, DepthsAndPairsOnTheDemoHand) {
  const HandModel& model = hand("demo");
  const HandCollisionModel& collision = collision_model(model);
  HandData data(model);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(model.num_independent());
  forward_kinematics(model, data, model.full_from_independent(q));
  // The palm is a 3 x 9 x 10 cm box at the origin: its centre is 1.5 cm deep, a point 1 cm beyond its
  // +x face is outside.
  Points3 points(2, 3);
  points << 0, 0, 0, 0.025, 0, 0;
  Eigen::VectorXd r(2);
  ObjectInHandTerm(collision, points)
      .evaluate(TermInput{model, data, q, SphereField({0, 0, 0}, 0.01), {}}, r, nullptr);
  EXPECT_NEAR(r[0], 0.015, 1e-12);
  EXPECT_EQ(r[1], 0.0);
  const int palm = model.find_link("palm"), proximal = model.find_link("index_proximal"),
            distal = model.find_link("index_distal"), other = model.find_link("middle_distal");
  EXPECT_FALSE(collision.checks(proximal, palm));  // parent and child
  EXPECT_TRUE(collision.checks(distal, palm));
  EXPECT_TRUE(collision.checks(distal, other));
  EXPECT_FALSE(collision.checks(distal, distal));
}

// One collision model per loaded hand: copies of a model share it, a second load of the same URDF gets its
// own, and the shared model equals one built directly.
TEST(HandCollision, SharedModelIsOnePerLoadedHand) {
  const HandModel first = HandModel::from_urdf(testing::demo_hand_urdf());
  const HandModel copy = first;
  const HandModel second = HandModel::from_urdf(testing::demo_hand_urdf());
  const std::shared_ptr<const HandCollisionModel> shared = HandCollisionModel::shared(first);
  EXPECT_EQ(HandCollisionModel::shared(copy).get(), shared.get());
  EXPECT_NE(HandCollisionModel::shared(second).get(), shared.get());
  const HandCollisionModel direct(first);
  ASSERT_EQ(direct.links_with_hulls(), shared->links_with_hulls());
  for (int link = 0; link < first.num_links(); ++link) {
    ASSERT_EQ(direct.hulls(link).size(), shared->hulls(link).size());
    for (size_t h = 0; h < direct.hulls(link).size(); ++h) {
      EXPECT_EQ(direct.hulls(link)[h].normals_L, shared->hulls(link)[h].normals_L);
      EXPECT_EQ(direct.hulls(link)[h].offsets, shared->hulls(link)[h].offsets);
    }
    for (int other = 0; other < first.num_links(); ++other)
      EXPECT_EQ(direct.checks(link, other), shared->checks(link, other));
  }
}

// The link-penetration terms cull links by bounding spheres and stop a hull's faces early; against a
// brute-force depth over every hull of every link they are checked against, at random poses of every
// shared hand, the residuals agree to rounding (coplanar faces are merged, so the chosen normal may differ
// in the last bits).
TEST(HandCollision, CulledTermsMatchBruteForceDepths) {
  for (const std::string& label :
       {"allegro_left", "barrett", "shadow_right", "leap_right", "inspire_right"}) {
    const HandModel& model = hand(label);
    const HandCollisionModel& collision = collision_model(model);
    std::vector<LinkPoint> cloud;
    for (int k = 0; k < model.point_cloud().size(); ++k)
      cloud.push_back({model.point_cloud().link[k], model.point_cloud().p_L.row(k).transpose()});
    Random random(21);
    Points3 object_points(200, 3);
    for (int j = 0; j < 200; ++j)
      object_points.row(j) = (0.08 * random.uniform() * random.unit_vector()).transpose();
    const SelfPenetrationTerm self(collision, cloud);
    const ObjectInHandTerm object_in_hand(collision, object_points);
    const SphereField sphere(Eigen::Vector3d::Zero(), 0.03);
    HandData data(model);
    const auto brute_force = [&](const Eigen::Vector3d& p_W, int probe_link) {
      double deepest = 0.0;
      for (int b = 0; b < model.num_links(); ++b) {
        if (probe_link >= 0 && !collision.checks(probe_link, b)) continue;
        for (const LinkHull& hull : collision.hulls(b))
          deepest = std::max(deepest, hull.depth(data.X_WL[b].inverse() * p_W, nullptr));
      }
      return deepest;
    };
    int active = 0;
    for (int s = 0; s < 40; ++s) {
      const Eigen::VectorXd q = configuration_near(model, Eigen::Vector3d::Zero(), random);
      forward_kinematics(model, data, model.full_from_independent(q));
      const TermInput input{model, data, q, sphere, {}};
      Eigen::VectorXd r_self(cloud.size()), r_object(object_points.rows());
      self.evaluate(input, r_self, nullptr);
      object_in_hand.evaluate(input, r_object, nullptr);
      for (size_t k = 0; k < cloud.size(); ++k) {
        const double expected = brute_force(data.X_WL[cloud[k].link] * cloud[k].p_L, cloud[k].link);
        ASSERT_NEAR(r_self[k], expected, 1e-12) << label << " probe " << k;
        active += expected > 0.0;
      }
      for (Eigen::Index j = 0; j < object_points.rows(); ++j) {
        const double expected = brute_force(object_points.row(j).transpose(), -1);
        ASSERT_NEAR(r_object[j], expected, 1e-12) << label << " object point " << j;
        active += expected > 0.0;
      }
    }
    EXPECT_GT(active, 0) << label << ": no point inside any hull, the comparison says nothing";
  }
}

TEST(PalmFrame, DemoHandApproachesAlongPlusX) {
  const PalmFrame palm = estimate_palm_frame(hand("demo"));
  EXPECT_EQ(hand("demo").link(palm.link).name, "palm");
  EXPECT_GT(palm.approach_P.x(), 0.99) << palm.approach_P.transpose();
  EXPECT_GT(palm.fingers_P.z(), 0.7) << palm.fingers_P.transpose();
  // Every shared hand: the palm is the link the fingers branch from, and the approach is a unit vector.
  for (const auto& [label, path] : testing::shared_hand_urdfs()) {
    const PalmFrame shared = estimate_palm_frame(hand(label));
    std::cout << label << ": palm link " << hand(label).link(shared.link).name << ", approach "
              << shared.approach_P.transpose() << ", fingers " << shared.fingers_P.transpose() << "\n";
    EXPECT_NEAR(shared.approach_P.norm(), 1.0, 1e-12);
  }
  // Hands whose palm is a flat plate: the approach is its normal, on the side the fingers curl to.
  EXPECT_GT(std::abs(estimate_palm_frame(hand("allegro_left")).approach_P.x()), 0.99);
  EXPECT_GT(std::abs(estimate_palm_frame(hand("leap_right")).approach_P.z()), 0.99);
}

// The palm normals read off the URDFs (the face of the palm link the fingers flex towards): Allegro +x,
// LEAP -z (palm_lower), ShadowHand -y (palm), Inspire -x (hand_base_link), and Barrett +z: its three
// fingers are mounted on the top of base_link (joint origins at z = 0.04 to 0.075) and stand straight out
// sideways at q = 0, two towards +y and one towards -y, then flex up over the palm. The estimate once
// pointed Barrett's palm along -y, 72 degrees off.
TEST(PalmFrame, SharedHandsFaceTheirPalmNormals) {
  const std::map<std::string, Eigen::Vector3d> normals = {
      {"allegro_left", Eigen::Vector3d::UnitX()},  {"allegro_right", Eigen::Vector3d::UnitX()},
      {"leap_right", -Eigen::Vector3d::UnitZ()},   {"shadow_right", -Eigen::Vector3d::UnitY()},
      {"shadow_left", -Eigen::Vector3d::UnitY()},  {"inspire_right", -Eigen::Vector3d::UnitX()},
      {"inspire_left", -Eigen::Vector3d::UnitX()}, {"barrett", Eigen::Vector3d::UnitZ()}};
  for (const auto& [label, normal_P] : normals) {
    const Eigen::Vector3d approach_P = estimate_palm_frame(hand(label)).approach_P;
    const double degrees = std::acos(std::clamp(approach_P.dot(normal_P), -1.0, 1.0)) * 180.0 / M_PI;
    EXPECT_LT(degrees, 30.0) << label << ": approach " << approach_P.transpose();
  }
}

TEST(Ranking, SortsByEnergyWithNanLast) {
  EXPECT_EQ(rank_by_energy({3.0, NAN, 1.0, 2.0, 1.0}), (std::vector<int>{2, 4, 3, 0, 1}));
}

TEST(GraspEnergy, WeightedSumMatchesTermsAndGradientMatchesDifferences) {
  const HandModel& model = hand("allegro_left");
  const SphereField sphere(Eigen::Vector3d::Zero(), 0.04);
  const GraspEnergy energy = GraspEnergy::with_default_terms(model, sphere);
  const ContactCandidates candidates = ContactCandidates::from_hand(model, 8, 1);
  const std::vector<LinkPoint> contacts = candidates.select({0, 1, 2, 3});
  Random random(5);
  HandData data(model);
  for (int s = 0; s < 10; ++s) {
    const Eigen::VectorXd q = configuration_near(model, Eigen::Vector3d::Zero(), random);
    GraspEnergy::Evaluation evaluation;
    energy.evaluate(q, contacts, data, evaluation, true);
    double sum = 0;
    for (double v : evaluation.term_values) sum += v;
    EXPECT_NEAR(sum, evaluation.value, 1e-12 * std::max(1.0, evaluation.value));
    const auto value = [&](const Eigen::VectorXd& x) {
      HandData probe(model);
      return Eigen::VectorXd::Constant(1, energy.value(x, contacts, probe));
    };
    const DerivativeCheckResult check = check_derivatives(value, q, evaluation.gradient.transpose(), 1e-7);
    EXPECT_LT(check.worst_relative_error, 1e-4) << check.describe();
  }
  EXPECT_THROW(ContactCandidates::from_hand(model, 0), InputError);
}

}  // namespace
}  // namespace dexsynth
