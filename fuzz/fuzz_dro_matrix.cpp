// libFuzzer target: the D(R,O) matrix reader (dro/src/matrix_file.cpp) on arbitrary bytes, as a .npy (the
// first byte picks .npy or .h5; a .npy's object cloud is the same bytes again) and as an HDF5 file.

#include "dexsynth/dro/refine.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool npy = data[0] & 1;
  const auto path = dexsynth::fuzz::write_input(data + 1, size - 1, npy ? "npy" : "h5", "matrices");
  if (npy) dexsynth::fuzz::write_input(data + 1, size - 1, "object_points.npy", "matrices");
  dexsynth::fuzz::expect_only_input_errors([&] {
    if (dexsynth::dro::is_matrix_file(path)) {
      dexsynth::dro::read_matrices(path);
    } else {
      std::vector<int> rows;
      dexsynth::dro::read_target_points(path, rows);
    }
  });
  return 0;
}
