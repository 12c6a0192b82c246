// Loads the installed demo hand and checks one pose against its URDF by hand.
#include <cmath>
#include <iostream>

#include <dexsynth/kinematics/forward_kinematics.h>
#include <dexsynth/kinematics/hand_model.h>

int main() {
  const dexsynth::HandModel hand = dexsynth::HandModel::from_urdf(DEMO_HAND);
  dexsynth::HandData data(hand);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(hand.num_full());
  q[0] = 0.1;  // virtual x
  dexsynth::forward_kinematics(hand, data, q);
  // index_mcp sits at (0.005, 0.022, 0.05) in the palm frame.
  const Eigen::Vector3d p = data.X_WL[hand.find_link("index_proximal")].translation();
  const bool ok = (p - Eigen::Vector3d(0.105, 0.022, 0.05)).norm() < 1e-12 && hand.num_full() == 15;
  std::cout << "consumer: " << hand.name() << " index_proximal at " << p.transpose()
            << (ok ? " ok" : " WRONG") << "\n";
  return ok ? 0 : 1;
}
