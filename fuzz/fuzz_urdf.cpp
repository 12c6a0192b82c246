// libFuzzer target: HandModel::from_urdf on arbitrary bytes (the URDF loader: XML, urdfdom, joints, mimic,
// geometry; mesh references resolve next to the temporary file, so they are mostly missing).

#include "dexsynth/kinematics/hand_model.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = dexsynth::fuzz::write_input(data, size, "urdf");
  dexsynth::HandModelOptions options;
  options.point_cloud_size = 64;  // the cloud is sampled on every accepted hand: keep each run short
  dexsynth::fuzz::expect_only_input_errors([&] { dexsynth::HandModel::from_urdf(path, options); });
  return 0;
}
