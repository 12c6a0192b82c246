// libFuzzer target: read_table, the reader of results files, dataset files, chunks and parts (every
// dataset and attribute of an HDF5 file) on arbitrary bytes; seeded with real results and dataset files.

#include "dexsynth/io/hdf5_table.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = dexsynth::fuzz::write_input(data, size, "h5");
  dexsynth::fuzz::expect_only_input_errors([&] { dexsynth::read_table(path); });
  return 0;
}
