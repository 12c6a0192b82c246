// Inputs found by fuzzing (scripts/fuzz.sh), kept in tests/reliability/regressions/ and read by the normal
// build's readers: each is refused with an InputError naming the file and what is wrong, and no file of
// that folder makes a reader throw anything else (or crash, under scripts/sanitize.sh asan).

#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>

#include <tuple>
#include <vector>

#include <gtest/gtest.h>
#include <hdf5.h>

#include "dexsynth/core/error.h"
#include "dexsynth/geometry/triangle_mesh.h"
#include "dexsynth/io/grasp_file.h"
#include "dexsynth/io/hdf5_table.h"
#include "dexsynth/kinematics/hand_model.h"
#include "test_support.h"

namespace dexsynth {
namespace {

const std::filesystem::path kFolder =
    std::filesystem::path(DEXSYNTH_SOURCE_DIR) / "tests/reliability/regressions";

std::string refusal(const std::function<void()>& read) {
  try {
    read();
  } catch (const InputError& error) {
    return error.what();
  }
  return "accepted";
}

// assimp 5.2.5 leaks the meshes of this failed import (fuzz_mesh_obj); the fallback OBJ reader then finds
// line 527 naming vertex 128 when 127 `v` lines came before it.
TEST(ReaderRegressions, ObjWithAFaceBeyondTheVerticesNamesTheLine) {
  const std::filesystem::path file = kFolder / "assimp_leak_bad_face_index.obj";
  const std::string message = refusal([&] { load_mesh(file); });
  EXPECT_NE(message.find(file.string()), std::string::npos) << message;
  EXPECT_NE(message.find("line 527: face refers to vertex 128 but 127 vertices"), std::string::npos)
      << message;
}

// An ASCII STL whose third vertex has bytes 0xcf where a number belongs (fuzz_mesh_stl; assimp leaks here
// too).
TEST(ReaderRegressions, StlWithAMalformedNumberIsUnreadable) {
  const std::filesystem::path file = kFolder / "assimp_leak_bad_number.stl";
  const std::string message = refusal([&] { load_mesh(file); });
  EXPECT_NE(message.find(file.string()), std::string::npos) << message;
  EXPECT_NE(message.find("cannot be read"), std::string::npos) << message;
}

// A truncated PLY (a face promised, none given): assimp's triangulation aborted the process on it
// (ai_assert, status 134 from `dexsynth object info`). dexsynth's own PLY reader refuses it from its header:
// three vertices cannot fit in the 12 bytes that follow it.
TEST(ReaderRegressions, TruncatedPlyIsRefusedNotAborted) {
  const std::filesystem::path file = kFolder / "assimp_abort_truncated.ply";
  const std::string message = refusal([&] { load_mesh(file); });
  EXPECT_NE(message.find(file.string()), std::string::npos) << message;
  EXPECT_NE(message.find("element 'vertex' claims 3 entries, more than the file's 12 bytes"),
            std::string::npos)
      << message;
}

// A PLY header without its end_header line (fuzz_mesh_ply): assimp looped for ever on it (`object info`
// hung). dexsynth's own reader stops at its first line that is no PLY keyword.
TEST(ReaderRegressions, PlyHeaderWithoutEndIsRefusedNotHung) {
  const std::filesystem::path file = kFolder / "assimp_hang_ply_header.ply";
  const std::string message = refusal([&] { load_mesh(file); });
  EXPECT_NE(message.find(file.string()), std::string::npos) << message;
  EXPECT_NE(message.find("line 7 ('e/ement face 1'): 'e/ement' is not format, element"), std::string::npos)
      << message;
  const std::filesystem::path endless =
      std::filesystem::temp_directory_path() / "dexsynth_endless_header.ply";
  std::ofstream(endless) << "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n";
  EXPECT_NE(refusal([&] { load_mesh(endless); }).find("no 'end_header' line"), std::string::npos);
  std::filesystem::remove(endless);
}

// A PLY header whose element count no file could hold (fuzz_mesh_ply, 246 bytes claiming 5.6e36 vertices):
// assimp asked for 46 GB. Refused before assimp reads it; so is a plausible count larger than the file.
TEST(ReaderRegressions, PlyElementCountsBeyondTheFileAreRefusedBeforeAllocating) {
  const std::filesystem::path file = kFolder / "assimp_huge_ply_element_count.ply";
  const std::string message = refusal([&] { load_mesh(file); });
  EXPECT_NE(message.find(file.string()), std::string::npos) << message;
  EXPECT_NE(message.find("element 'vertex' has count '5555"), std::string::npos) << message;
  const std::filesystem::path large = std::filesystem::temp_directory_path() / "dexsynth_large_count.ply";
  std::ofstream(large) << "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n"
                          "property float x\nproperty float y\nproperty float z\nend_header\n";
  const std::string large_message = refusal([&] { load_mesh(large); });
  EXPECT_NE(large_message.find("claims 1000000000000 entries, more than the file's"), std::string::npos)
      << large_message;
  std::filesystem::remove(large);
}

// A PLY list whose count reads -1 from a signed count type (fuzz_mesh_ply, round 11): UBSan stopped the
// cast of -1 to a size. A count must be a whole number of at least 0.
TEST(ReaderRegressions, PlyListWithANegativeCountIsRefused) {
  const std::filesystem::path file = kFolder / "ply_negative_list_count.ply";
  const std::string message = refusal([&] { load_mesh(file); });
  EXPECT_NE(message.find(file.string()), std::string::npos) << message;
  EXPECT_NE(message.find("property 'verteoat': list count -1.000000 is not a count"), std::string::npos)
      << message;
}

// A table whose dataset claims 2^40 rows in a 6 kB file (fuzz_table): refused before allocating 8 TB.
TEST(ReaderRegressions, TableClaimingTrillionsOfRowsIsRefusedBeforeAllocating) {
  const std::filesystem::path file = kFolder / "table_claims_2e40_rows.h5";
  const std::string message = refusal([&] { read_table(file); });
  EXPECT_NE(message.find(file.string()), std::string::npos) << message;
  EXPECT_NE(message.find("1099511627776"), std::string::npos) << message;
}

// A results file whose float dataset's datatype message claims 4,278,124,552 bytes per number (fuzz_table,
// round 7): HDF5 allocated and zeroed a conversion buffer of three such numbers (4.2 GB resident, 25 s)
// before its read failed. Refused at once (its strings are corrupt too, which the string check finds first).
TEST(ReaderRegressions, NumbersClaimingGigabytesEachAreRefusedQuickly) {
  const std::filesystem::path file = kFolder / "hdf5_4gb_float_type.h5";
  const auto start = std::chrono::steady_clock::now();
  const std::string message = refusal([&] { read_table(file); });
  EXPECT_NE(message.find(file.string()), std::string::npos) << message;
  EXPECT_NE(message.find("corrupt"), std::string::npos) << message;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 10.0);
}

// The element sizes HDF5 types can have in a real file pass; what only a corrupt datatype message claims
// does not (HDF5's own types, resized).
TEST(ReaderRegressions, ElementSizesBeyondRealTypesAreRefused) {
  const auto sized = [](hid_t base, size_t size) {
    const hid_t type = H5Tcopy(base);
    H5Tset_size(type, size);
    return type;
  };
  for (const auto& [base, size, plausible] :
       std::vector<std::tuple<hid_t, size_t, bool>>{{H5T_IEEE_F64LE, 8, true},
                                                    {H5T_IEEE_F32BE, 4, true},
                                                    {H5T_STD_I64LE, 16, true},
                                                    {H5T_IEEE_F64LE, 4096, false},
                                                    {H5T_STD_U8LE, 1 << 20, false},
                                                    {H5T_C_S1, 255, true},
                                                    {H5T_C_S1, 2 << 20, false}}) {
    const hid_t type = sized(base, size);
    if (plausible)
      EXPECT_NO_THROW(require_plausible_element_size(type, "t")) << size;
    else
      EXPECT_NE(refusal([&] { require_plausible_element_size(type, "t"); }).find(std::to_string(size)),
                std::string::npos);
    H5Tclose(type);
  }
}

// A results file and a grasp file whose string references claim gigabytes (fuzz_table, fuzz_grasp_file,
// round 8): HDF5 allocated and zeroed what they claimed, 1.7 to 8.4 GB resident and 10 to 31 s, before the
// reads failed. The string-reading child has at most 1 GiB of address space to spare, and a read it cannot
// make refuses the file.
TEST(ReaderRegressions, StringReferencesClaimingGigabytesAreRefusedQuickly) {
  for (const char* name :
       {"hdf5_vlen_reference_claims_gigabytes.h5", "hdf5_vlen_reference_claims_gigabytes_grasps.h5"}) {
    const std::filesystem::path file = kFolder / name;
    const auto start = std::chrono::steady_clock::now();
    const std::string message = refusal([&] { read_table(file); });
    EXPECT_NE(message.find(file.string()), std::string::npos) << message;
    EXPECT_NE(message.find("HDF5 could not read its variable-length strings"), std::string::npos) << message;
    EXPECT_NE(refusal([&] { read_grasp_file(file); }).find("variable-length strings"), std::string::npos);
    // Not a timing test: 10 s is fifty times the refusal's cost, a tenth of HDF5's zeroing.
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 10.0) << name;
  }
}

// A string reference that claims less than a gigabyte but far more than its file could hold (a slow
// fuzz_table input of round 9: 3.6 s and 0.7 GB, within the 1 GiB the child had then). The child's
// allowance now follows the file's size: the same 6 kB file claiming 400 MB is refused, claiming 64 MB it
// still reads (HDF5 zeroes what a length claims and then copies the real string: h5py reads it too).
TEST(ReaderRegressions, StringReferencesClaimingMoreThanTheFileCouldNeedAreRefused) {
  const std::filesystem::path file = std::filesystem::temp_directory_path() / "dexsynth_vlen_claim.h5";
  const auto write_names_claiming = [&](std::uint32_t claimed_bytes) {
    const hid_t h5 = H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, H5T_VARIABLE);
    const hsize_t count = 2;
    const hid_t space = H5Screate_simple(1, &count, nullptr);
    const hid_t dataset = H5Dcreate2(h5, "names", type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const char* names[2] = {"apple", "banana"};
    H5Dwrite(dataset, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, names);
    H5Dclose(dataset);
    H5Sclose(space);
    H5Tclose(type);
    H5Fclose(h5);
    // A stored reference is (length: 4 bytes, collection address: 8, index: 4); the collection is the
    // file's one "GCOL". Change the first reference's length.
    std::string bytes;
    {
      std::ifstream in(file, std::ios::binary);
      bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    const std::uint64_t collection = bytes.find("GCOL");
    ASSERT_NE(collection, std::string::npos);
    const std::string address(reinterpret_cast<const char*>(&collection), 8);  // little-endian, as HDF5's
    const std::size_t reference = bytes.find(address);
    ASSERT_TRUE(reference != std::string::npos && reference >= 4 && reference < collection);
    ASSERT_EQ(bytes.compare(reference - 4, 4, std::string("\x05\0\0\0", 4)), 0);  // "apple"
    std::memcpy(bytes.data() + reference - 4, &claimed_bytes, 4);
    std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
  };
  write_names_claiming(5);
  EXPECT_NO_THROW(check_global_heaps(file));
  write_names_claiming(64u << 20);
  EXPECT_NO_THROW(check_global_heaps(file));
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "under ASan the child has no address-space limit (ASan's shadow memory needs it)";
#endif
  write_names_claiming(400u << 20);
  const std::string message = refusal([&] { check_global_heaps(file); });
  EXPECT_NE(message.find("HDF5 could not read its variable-length strings"), std::string::npos) << message;
  std::filesystem::remove(file);
}

// A grasp file whose string attribute fails to read part-way (fuzz_grasp_file): refused, naming the file.
// (HDF5 itself leaks 30 bytes on this failed read; scripts/sanitize.sh suppresses it with the reason.)
TEST(ReaderRegressions, GraspFileWithACorruptStringAttributeIsRefused) {
  const std::filesystem::path file = kFolder / "hdf5_vlen_attribute_leak.h5";
  const std::string message = refusal([&] { read_grasp_file(file); });
  EXPECT_NE(message.find(file.string()), std::string::npos) << message;
}

// Grasp files with a corrupt global heap (fuzz_grasp_file, fuzz_table). HDF5 1.10.8 itself loops for ever
// on the first (a free-space object of size zero: `validate` hung) and copies past its buffer on the second
// (an object of 24587 bytes in a 4096-byte collection: `dataset stats` died of signal 11); dexsynth walks
// the collections before HDF5 does. The byte offsets are where `grep -obUa GCOL` finds each collection.
TEST(ReaderRegressions, GlobalHeapWithAZeroSizeFreeSpaceIsRefusedNotHung) {
  const std::filesystem::path file = kFolder / "hdf5_global_heap_hang.h5";
  for (const std::string& message :
       {refusal([&] { read_grasp_file(file); }), refusal([&] { read_table(file); })}) {
    EXPECT_NE(message.find(file.string()), std::string::npos) << message;
    EXPECT_NE(
        message.find("global heap (variable-length strings) at byte 2408: its free space has size zero"),
        std::string::npos)
        << message;
  }
}

TEST(ReaderRegressions, GlobalHeapObjectLargerThanItsCollectionIsRefusedNotCopied) {
  const std::filesystem::path file = kFolder / "hdf5_global_heap_segfault.h5";
  for (const std::string& message :
       {refusal([&] { read_grasp_file(file); }), refusal([&] { read_table(file); })}) {
    EXPECT_NE(message.find(file.string()), std::string::npos) << message;
    EXPECT_NE(message.find("at byte 2168: object 9 claims 24587 bytes in a collection of 4096"),
              std::string::npos)
        << message;
  }
}

// A grasp file whose joint_names string refers to object 524295 of a collection of 15 (fuzz_grasp_file):
// H5HG_read indexes its table with it unchecked (signal 11 in `validate`). A child process reads the
// strings first and dies instead.
TEST(ReaderRegressions, StringReferenceBeyondItsCollectionIsRefusedNotRead) {
  const std::filesystem::path file = kFolder / "hdf5_bad_heap_object_index.h5";
  for (const std::string& message :
       {refusal([&] { read_grasp_file(file); }), refusal([&] { read_table(file); })}) {
    EXPECT_NE(message.find(file.string()), std::string::npos) << message;
    EXPECT_NE(message.find("HDF5 crashed reading its variable-length strings"), std::string::npos) << message;
  }
}

// A 126-byte file whose superblock names a driver information block of 4 GB (fuzz_dro_matrix): HDF5
// allocated and read it (zeros past the end of the file), 4.3 GB resident for one `refine`.
TEST(ReaderRegressions, SuperblockClaimingAHugeDriverBlockIsRefusedBeforeHdf5) {
  const std::filesystem::path file = kFolder / "hdf5_4gb_superblock_entry.h5";
  const std::string message = refusal([&] { read_table(file); });
  EXPECT_NE(message.find(file.string()), std::string::npos) << message;
  EXPECT_NE(message.find("driver information block runs past the end of the file"), std::string::npos)
      << message;
}

// Every kept input, through the reader of its kind: refused with an InputError or read, nothing else.
TEST(ReaderRegressions, EveryKeptInputGivesAnInputErrorOrAResult) {
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kFolder)) {
    const std::filesystem::path& file = entry.path();
    const std::string extension = file.extension().string();
    SCOPED_TRACE(file.string());
    ++files;
    try {
      if (extension == ".obj" || extension == ".stl" || extension == ".ply") {
        load_mesh(file);
      } else if (extension == ".urdf") {
        HandModel::from_urdf(file);
      } else if (extension == ".h5") {
        try {
          read_grasp_file(file);
        } catch (const InputError&) {
        }
        read_table(file);
      } else {
        ADD_FAILURE() << "no reader for " << extension;
      }
    } catch (const InputError&) {
    } catch (const std::exception& error) {
      ADD_FAILURE() << "not an InputError: " << error.what();
    }
  }
  EXPECT_GE(files, 2);
}

}  // namespace
}  // namespace dexsynth
