#pragma once
// Grasp energy terms in residual form: each term fills residuals r(q) and, when asked, their Jacobian
// dr/dq over the independent coordinates; its energy is ||r||^2. The residual form gives solvers a
// Gauss-Newton Hessian 2 J^T J for free (see solver/).

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "dexsynth/energies/object_field.h"
#include "dexsynth/kinematics/forward_kinematics.h"
#include "dexsynth/kinematics/hand_model.h"

namespace dexsynth {

/// A point fixed on a link: a contact point or a penetration probe.
struct LinkPoint {
  int link = -1;
  Eigen::Vector3d p_L = Eigen::Vector3d::Zero();
};

/// What every term reads: forward kinematics already evaluated at q.
struct TermInput {
  const HandModel& hand;
  const HandData& data;
  const Eigen::VectorXd& q;  ///< independent coordinates
  const ObjectField& object;
  const std::vector<LinkPoint>& contacts;  ///< the current contact points, one per finger by default
};

class EnergyTerm {
 public:
  virtual ~EnergyTerm() = default;
  virtual std::string name() const = 0;
  /// Number of residuals for `num_contacts` contacts on `hand` (fixed while a problem is solved).
  virtual int num_residuals(const HandModel& hand, int num_contacts) const = 0;
  /// Fills r (num_residuals) and, when `jacobian` is non-null, dr/dq (num_residuals x num_independent;
  /// the block is overwritten).
  virtual void evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                        Eigen::Ref<Eigen::MatrixXd>* jacobian) const = 0;
  /// True when the Jacobian is dr/dq row by row. A term may instead fill a J whose J^T r is the exact
  /// half-gradient of ||r||^2 while its rows are not (the wrench term's): enough for the energy's gradient
  /// and a Gauss-Newton Hessian, not for a constraint on the rows.
  virtual bool jacobian_rows_exact() const { return true; }
};

/// DFC force closure: r = G c = [sum c_i ; sum ((x_i - com) / L) x c_i] with c_i the inward unit normal
/// of the object at contact x_i, L the object's length scale (6 residuals).
class ForceClosureTerm final : public EnergyTerm {
 public:
  std::string name() const override { return "force_closure"; }
  int num_residuals(const HandModel&, int) const override { return 6; }
  void evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                Eigen::Ref<Eigen::MatrixXd>* jacobian) const override;
};

/// DFC's rank term: r_k = max(0, threshold - eig_k(G G^T)), k = 1..6, with G = [I ... I; [a_1]x ... [a_n]x]
/// the grasp matrix over the scaled arms a_i = (x_i - com) / L. Force closure needs G of full rank; ||G c||^2
/// alone is also zero for degenerate sets such as two opposite contacts (collinear: one eigenvalue is zero).
/// Optional (EnergyWeights::force_closure_rank): DexGraspNet leaves it out.
class ForceClosureRankTerm final : public EnergyTerm {
 public:
  explicit ForceClosureRankTerm(double threshold = 0.01);
  std::string name() const override { return "force_closure_rank"; }
  int num_residuals(const HandModel&, int) const override { return 6; }
  void evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                Eigen::Ref<Eigen::MatrixXd>* jacobian) const override;

 private:
  double threshold_;
};

/// Wrench resistance (after BODex): how cheaply contact forces inside friction cones resist each of a set
/// of target wrenches. Per target w_k (unit forces along +-x, +-y, +-z at the centre of mass and, with
/// `torque` > 0, torques of that size in the scaled units of the force-closure term about the same axes):
///   E_k = min over lambda >= 0 of ||G lambda - w_k||^2 + force_cost ||lambda||^2,
/// where the columns of G are the wrenches [e; a x e] of each contact's cone edges e = c + friction P d
/// (c the inward unit normal, P = I - c c^T, d = +-x, +-y, +-z: six edges inside the cone, smooth in c) and
/// a = (x - com) / L. Residuals per target: the 6 of G lambda* - w_k and sqrt(force_cost) |lambda*|, so
/// ||r||^2 = sum_k E_k. Where DFC's ||G c||^2 asks only that unit normal forces balance, this asks that the
/// grasp resist pushes and twists with small forces. The Jacobian holds lambda at lambda*: since E_k is a
/// minimum over lambda, J^T r is the exact half-gradient of sum_k E_k (envelope theorem), at a fraction of
/// the cost of differentiating lambda* through its free set, and J^T J is variable projection's Kaufman
/// Gauss-Newton matrix. Its rows are not dr/dq (jacobian_rows_exact() is false).
class WrenchResistanceTerm final : public EnergyTerm {
 public:
  struct Options {
    double friction = 0.5;    ///< of the cone edges (below the strict test's 0.6: the edges lie inside)
    double force_cost = 0.1;  ///< price of force: without it any force-closure grasp costs zero
    double torque = 0.5;      ///< size of the target torques (scaled units; 0: forces only)
  };
  WrenchResistanceTerm() : WrenchResistanceTerm(Options{}) {}
  explicit WrenchResistanceTerm(const Options& options);
  std::string name() const override { return "wrench_resistance"; }
  int num_residuals(const HandModel&, int) const override { return 7 * num_targets(); }
  void evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                Eigen::Ref<Eigen::MatrixXd>* jacobian) const override;
  bool jacobian_rows_exact() const override { return false; }
  int num_targets() const { return options_.torque > 0.0 ? 12 : 6; }
  const Options& options() const { return options_; }

 private:
  Options options_;
};

/// Contact distance: r_i = phi(x_i), the signed distance of each contact point to the surface.
class ContactDistanceTerm final : public EnergyTerm {
 public:
  std::string name() const override { return "contact_distance"; }
  int num_residuals(const HandModel&, int num_contacts) const override { return num_contacts; }
  void evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                Eigen::Ref<Eigen::MatrixXd>* jacobian) const override;
};

/// Hand in object: r_k = max(0, margin - phi(p_k)) over probe points on the hand (by default the robot
/// point cloud), so a point counts as penetrating once it is closer than `margin` (0: only inside).
class HandPenetrationTerm final : public EnergyTerm {
 public:
  explicit HandPenetrationTerm(std::vector<LinkPoint> probes, double margin = 0.0)
      : probes_(std::move(probes)), margin_(margin) {}
  /// Probes = the hand's point cloud.
  static std::unique_ptr<HandPenetrationTerm> from_point_cloud(const HandModel& hand, double margin = 0.0);
  std::string name() const override { return "hand_penetration"; }
  int num_residuals(const HandModel&, int) const override { return static_cast<int>(probes_.size()); }
  void evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                Eigen::Ref<Eigen::MatrixXd>* jacobian) const override;
  const std::vector<LinkPoint>& probes() const { return probes_; }

 private:
  std::vector<LinkPoint> probes_;
  double margin_;
};

/// Joint limits as a hinge: r_i = max(0, lower_i - q_i) + max(0, q_i - upper_i), virtual joints included.
class JointLimitTerm final : public EnergyTerm {
 public:
  std::string name() const override { return "joint_limits"; }
  int num_residuals(const HandModel& hand, int) const override { return hand.num_independent(); }
  void evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                Eigen::Ref<Eigen::MatrixXd>* jacobian) const override;
};

/// Palm orientation: keeps the palm's approach direction a_W (PalmFrame) within `cone_half_angle` of
/// `direction_W`: r = max(0, cos(cone_half_angle) - a_W . direction_W).
class PalmOrientationTerm final : public EnergyTerm {
 public:
  PalmOrientationTerm(const struct PalmFrame& palm, const Eigen::Vector3d& direction_W,
                      double cone_half_angle);
  std::string name() const override { return "palm_orientation"; }
  int num_residuals(const HandModel&, int) const override { return 1; }
  void evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                Eigen::Ref<Eigen::MatrixXd>* jacobian) const override;

 private:
  int palm_link_;
  Eigen::Vector3d approach_P_, direction_W_;
  double cos_half_angle_;
};

/// Table: no probe point below the plane n . p = offset (n unit, pointing up): r_k = max(0, offset - n .
/// p_k).
class TablePlaneTerm final : public EnergyTerm {
 public:
  TablePlaneTerm(std::vector<LinkPoint> probes, const Eigen::Vector3d& normal_W, double offset);
  std::string name() const override { return "table"; }
  int num_residuals(const HandModel&, int) const override { return static_cast<int>(probes_.size()); }
  void evaluate(const TermInput& input, Eigen::Ref<Eigen::VectorXd> r,
                Eigen::Ref<Eigen::MatrixXd>* jacobian) const override;

 private:
  std::vector<LinkPoint> probes_;
  Eigen::Vector3d normal_W_;
  double offset_;
};

/// The hand's palm, estimated from the URDF alone. The palm link is the lowest common ancestor of the
/// finger links. Its approach direction (the side the fingers close towards) is the direction from the
/// palm centre to the fingertips' centroid with the joints flexed (0.25 lower + 0.75 upper), less its
/// component along the fingers unless that is nearly all of it, snapped to
/// the palm's normal (the thinnest principal axis of its surface points) when the palm is clearly flat
/// and that normal is within 60 degrees of it. All in the palm link's frame P.
struct PalmFrame {
  int link = -1;
  Eigen::Vector3d centre_P = Eigen::Vector3d::Zero();
  Eigen::Vector3d approach_P = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d fingers_P = Eigen::Vector3d::UnitX();  ///< palm centre towards the open fingertips
};
PalmFrame estimate_palm_frame(const HandModel& hand);

}  // namespace dexsynth
