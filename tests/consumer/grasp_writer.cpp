// A user's program that only writes grasp files (io/ and solver/): it must not need MuJoCo, which the
// consumer test checks on its dynamic dependencies.
#include <filesystem>
#include <iostream>

#include <dexsynth/io/grasp_file.h>
#include <dexsynth/kinematics/hand_model.h>
#include <dexsynth/solver/synthesis.h>

int main(int argc, char** argv) {
  const dexsynth::HandModel hand = dexsynth::HandModel::from_urdf(DEMO_HAND);
  const Eigen::Isometry3d X_WB(Eigen::Translation3d(0.0, 0.0, 0.12));
  const Eigen::VectorXd q =
      dexsynth::with_base_pose(hand, X_WB, hand.independent_from_full(hand.canonical_full_configuration()));
  dexsynth::GraspSet grasps;
  grasps.q = hand.full_from_independent(q).transpose();
  grasps.joint_names = hand.full_joint_names();
  grasps.hand = hand.name();
  const std::filesystem::path out = argc > 1 ? argv[1] : "grasps.h5";
  dexsynth::write_grasp_file(out, grasps);
  const dexsynth::GraspSet read = dexsynth::read_grasp_file(out);
  const bool ok = read.q == grasps.q && read.joint_names == grasps.joint_names && read.q(0, 2) == 0.12;
  std::cout << "grasp_writer: " << read.q.rows() << " grasp of " << read.hand << (ok ? " ok" : " WRONG")
            << "\n";
  return ok ? 0 : 1;
}
