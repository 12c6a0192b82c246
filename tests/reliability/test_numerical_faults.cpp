// Numerical faults in the middle of the pipeline (docs/RELIABILITY.md): a NaN or infinite value that
// reaches the simulation or the synthesis must be reported per grasp as a failure, never come out as a
// successful grasp, and leave the other grasps of the batch exactly as they are without it.

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "dexsynth/energies/object_field.h"
#include "dexsynth/geometry/shape.h"
#include "dexsynth/kinematics/hand_model.h"
#include "dexsynth/sim/scene.h"
#include "dexsynth/sim/validator.h"
#include "dexsynth/solver/synthesis.h"
#include "sim/sim_fixtures.h"
#include "test_support.h"

namespace dexsynth {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Grasps of the demo hand on a box whose q rows are spoiled one value each: a joint NaN, the base at
// infinity, the base 1e300 m away (finite, but overflows inside the simulation), a joint at 1e300.
TEST(NumericalFaults, ASpoiledGraspFailsInTheSimulationAndTheOthersDoNotChange) {
  const HandModel hand = HandModel::from_urdf(testing::demo_hand_urdf());
  const Eigen::Vector3d size(0.04, 0.04, 0.06);
  const SimScene scene = SimScene::build(hand, testing::box_object(size), Protocol::paper());
  const Eigen::VectorXd good = testing::demo_enclosing_grasp(scene, testing::demo_object_centre(0.02, 0.03));
  ASSERT_TRUE(good.allFinite());
  const int joint = HandModel::kNumVirtual + 1;
  struct Spoil {
    const char* what;
    int index;
    double value;
  };
  const std::vector<Spoil> spoils = {{"joint NaN", joint, kNaN},
                                     {"base x infinite", 0, kInf},
                                     {"base x 1e300", 0, 1e300},
                                     {"joint 1e300", joint, 1e300}};
  Eigen::MatrixXd Q(1 + spoils.size(), hand.num_full());
  Q.row(0) = good.transpose();
  for (size_t k = 0; k < spoils.size(); ++k) {
    Q.row(1 + k) = good.transpose();
    Q(1 + k, spoils[k].index) = spoils[k].value;
  }
  const std::vector<GraspResult> alone = validate_batch(scene, Q.topRows(1), {}, 1);
  const std::vector<GraspResult> batch = validate_batch(scene, Q, {}, 2);
  ASSERT_EQ(batch.size(), Q.rows());
  EXPECT_EQ(batch[0].success, alone[0].success);
  EXPECT_EQ(batch[0].failure, alone[0].failure);
  EXPECT_TRUE(batch[0].q_final.isApprox(alone[0].q_final)) << "the good grasp changed beside spoiled ones";
  for (size_t k = 0; k < spoils.size(); ++k) {
    const GraspResult& r = batch[1 + k];
    EXPECT_FALSE(r.success) << spoils[k].what;
    EXPECT_FALSE(r.filter_success) << spoils[k].what;
    EXPECT_FALSE(r.failure.empty()) << spoils[k].what << ": failed without a reason";
    std::cout << spoils[k].what << ": failure '" << r.failure << "'" << (r.diverged ? ", diverged" : "") << "\n";
  }
}

// A field that is NaN on one side of the object (x > 0): what a broken distance query would give.
class HalfNaNField final : public ObjectField {
 public:
  explicit HalfNaNField(double radius) : sphere_(Eigen::Vector3d::Zero(), radius), radius_(radius) {}
  double signed_distance(const Eigen::Vector3d& p_O, Eigen::Vector3d* gradient,
                         Eigen::Matrix3d* hessian) const override {
    const double d = sphere_.signed_distance(p_O, gradient, hessian);
    if (p_O.x() <= 0) return d;
    if (gradient) gradient->setConstant(kNaN);
    if (hessian) hessian->setConstant(kNaN);
    return kNaN;
  }
  Eigen::Vector3d centre_of_mass() const override { return Eigen::Vector3d::Zero(); }
  double length_scale() const override { return radius_; }

 private:
  SphereField sphere_;
  double radius_;
};

// Synthesis against that field: no grasp comes out with a NaN joint value; one whose energy could not be
// computed says so (status non_finite_..., not converged) rather than pass for a grasp.
TEST(NumericalFaults, SynthesisWithANaNFieldNeverReturnsANaNGraspAsConverged) {
  const HandModel hand = HandModel::from_urdf(testing::demo_hand_urdf());
  const double radius = 0.03;
  const HalfNaNField field(radius);
  Random random(5);
  const SynthesisObject object{field, sample_surface(Shape::sphere(radius), 512, random)};
  SynthesisOptions options;
  options.num_grasps = 6;
  options.seed = 11;
  options.explorer.steps = 40;
  options.threads = 2;
  const SynthesisResult result = synthesize(hand, object, options);
  ASSERT_EQ(result.grasps.size(), 6u);
  int faulty = 0;
  for (const SynthesizedGrasp& grasp : result.grasps) {
    EXPECT_TRUE(grasp.q_full.allFinite()) << "a grasp with a NaN joint value (status " << grasp.summary.status << ")";
    if (std::isfinite(grasp.energy) && grasp.summary.status.rfind("non_finite", 0) != 0) continue;
    ++faulty;
    EXPECT_FALSE(grasp.summary.converged) << "a NaN grasp reported as converged";
    EXPECT_EQ(grasp.summary.status.rfind("non_finite", 0), 0u) << "no reason given: " << grasp.summary.status;
  }
  std::cout << faulty << " of 6 grasps met the NaN side and were reported\n";
  EXPECT_GT(faulty, 0) << "the fault was not injected (no grasp reached the NaN side)";
}

}  // namespace
}  // namespace dexsynth
