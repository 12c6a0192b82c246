// libFuzzer target: read_grasp_file (HDF5 `q` and `joint_names`) on arbitrary bytes. Mutating HDF5 bytes
// blindly mostly breaks the superblock; the seed corpus holds real grasp files so that the mutations reach
// datasets, types, shapes and attributes.

#include <cmath>

#include "dexsynth/io/grasp_file.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = dexsynth::fuzz::write_input(data, size, "h5");
  dexsynth::fuzz::expect_only_input_errors([&] {
    const dexsynth::GraspSet grasps = dexsynth::read_grasp_file(path);
    if (grasps.q.cols() != static_cast<Eigen::Index>(grasps.joint_names.size())) std::abort();
    if (!grasps.q.allFinite()) std::abort();
  });
  return 0;
}
