#pragma once
// The unchecked switches of the MuJoCo fast paths (blas.cpp, collision.cpp; compiled only with
// DEXSYNTH_MUJOCO_FASTPATHS), for fast_paths.cpp's self-check and its public, checked switches.

#include <array>

namespace dexsynth::internal {

// MuJoCo's functions that blas.cpp defines again, in the order of kBlasNames.
enum BlasFunction { kAddToScl, kDot, kSqrMatTD, kSolveM2, kMulMatVec, kMulMatTVec, kCholFactor, kCholSolve };
constexpr int kBlasFunctions = 8;
constexpr std::array<const char*, kBlasFunctions> kBlasNames = {
    "mju_addToScl",  "mju_dot",        "mju_sqrMatTD",   "mj_solveM2",
    "mju_mulMatVec", "mju_mulMatTVec", "mju_cholFactor", "mju_cholSolve"};

// Off: MuJoCo's own code. On: the replacement. Counting: the replacement, and every call that reaches it
// is counted (single-threaded use only: the self-check).
enum class Engage { kOff, kOn, kCounting };

bool cpu_has_avx();
// The first of MuJoCo's functions (kBlasNames, mj_deleteModel) that dlsym(RTLD_NEXT) does not find after
// libdexsynth_sim.so, or null when it finds them all.
const char* missing_library_function();
// Without AVX or a library function, anything but kOff leaves it off and returns false.
bool engage_simd_blas(Engage mode);
bool simd_blas_engaged();
// Calls counted since the last engage_simd_blas(Engage::kCounting), per BlasFunction.
std::array<long, kBlasFunctions> simd_blas_calls();

// Where MuJoCo's collision table does not hold one function for box-mesh and mesh-mesh (as 2.2.2's
// does), anything but kOff leaves it off and returns false.
bool engage_convex_collision(Engage mode);
bool convex_collision_engaged();
long convex_collision_calls();  // since the last engage_convex_collision(Engage::kCounting)

}  // namespace dexsynth::internal
