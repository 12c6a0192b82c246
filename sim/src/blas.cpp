// MuJoCo 2.2.2's mju_addToScl (res += vec * scl), the inner loop of its dense constraint projection
// (mju_sqrMatTD in mj_projectConstraint) and of the Newton solver's Hessian: Debian builds MuJoCo for
// baseline x86-64, one double per instruction. Defined here, it takes the place of the library's for
// MuJoCo's own calls too (they go through its PLT; libdexsynth_sim.so precedes libmujoco.so in every
// executable's search order). Each element is still one IEEE multiply and one add, in the same order,
// so the result is the same bits: four at a time with AVX where the CPU has it (no FMA: fused
// multiply-adds round once and would change bits), MuJoCo's own function otherwise or when switched off
// (set_simd_blas). Tested bit for bit against the library's function.

#include <dlfcn.h>
#include <immintrin.h>

#include <atomic>
#include <mutex>

#include <mujoco/mujoco.h>

#include "dexsynth/sim/collision.h"

namespace dexsynth {
namespace {

using AddToScl = void (*)(mjtNum*, const mjtNum*, mjtNum, int);
using SqrMatTD = void (*)(mjtNum*, const mjtNum*, const mjtNum*, int, int);

SqrMatTD library_sqr_mat_td() {
  static const SqrMatTD function = reinterpret_cast<SqrMatTD>(dlsym(RTLD_NEXT, "mju_sqrMatTD"));
  return function;
}

AddToScl library_add_to_scl() {
  static const AddToScl function = reinterpret_cast<AddToScl>(dlsym(RTLD_NEXT, "mju_addToScl"));
  return function;
}

std::atomic<bool> g_simd{true};
const bool g_has_avx = __builtin_cpu_supports("avx");

__attribute__((target("avx"))) void add_to_scl_avx(mjtNum* res, const mjtNum* vec, mjtNum scl, int n) {
  const __m256d s = _mm256_set1_pd(scl);
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    const __m256d product = _mm256_mul_pd(_mm256_loadu_pd(vec + i), s);
    _mm256_storeu_pd(res + i, _mm256_add_pd(product, _mm256_loadu_pd(res + i)));
  }
  for (; i < n; ++i) res[i] = vec[i] * scl + res[i];
}

// MuJoCo 2.2.2's mju_sqrMatTD (res = mat' diag mat, nc x nc, from nr x nc; diag NULL: identity): zero
// res; for each row j with diag[j] != 0 and each i with tmp = mat[j][i] != 0 (times diag[j]), add
// tmp * mat[j][0..i] to res[i][0..i] (mju_addToScl); then copy the lower triangle up. Every element
// receives the same products in the same order of j here, without a call per (j, i).
__attribute__((target("avx"))) void sqr_mat_td_avx(mjtNum* res, const mjtNum* mat, const mjtNum* diag, int nr,
                                                   int nc) {
  for (int i = 0; i < nc * nc; ++i) res[i] = 0;
  for (int j = 0; j < nr; ++j) {
    if (diag && diag[j] == 0) continue;
    const mjtNum* row = mat + j * nc;
    for (int i = 0; i < nc; ++i) {
      mjtNum tmp = row[i];
      if (tmp == 0) continue;
      if (diag) tmp *= diag[j];
      add_to_scl_avx(res + i * nc, row, tmp, i + 1);
    }
  }
  for (int i = 0; i < nc; ++i)
    for (int k = i + 1; k < nc; ++k) res[i * nc + k] = res[k * nc + i];
}

}  // namespace

bool set_simd_blas(bool on) {
  g_simd = on && g_has_avx && library_add_to_scl() != nullptr && library_sqr_mat_td() != nullptr;
  return g_simd;
}

bool simd_blas() { return g_simd && g_has_avx; }

void library_mju_addToScl(mjtNum* res, const mjtNum* vec, mjtNum scl, int n) {
  library_add_to_scl()(res, vec, scl, n);
}
void library_mju_sqrMatTD(mjtNum* res, const mjtNum* mat, const mjtNum* diag, int nr, int nc) {
  library_sqr_mat_td()(res, mat, diag, nr, nc);
}

}  // namespace dexsynth

extern "C" void mju_addToScl(mjtNum* res, const mjtNum* vec, mjtNum scl, int n) {
  // Partly overlapping arrays would see a different order of reads and writes four at a time.
  const bool overlap = res != vec && res < vec + n && vec < res + n;
  if (dexsynth::g_simd.load(std::memory_order_relaxed) && dexsynth::g_has_avx && !overlap) {
    dexsynth::add_to_scl_avx(res, vec, scl, n);
  } else if (const dexsynth::AddToScl library = dexsynth::library_add_to_scl()) {
    library(res, vec, scl, n);
  } else {
    for (int i = 0; i < n; ++i) res[i] = vec[i] * scl + res[i];
  }
}

extern "C" void mju_sqrMatTD(mjtNum* res, const mjtNum* mat, const mjtNum* diag, int nr, int nc) {
  // MuJoCo never passes overlapping res and mat here (res is nc x nc scratch or efc_AR / the Hessian).
  if (dexsynth::g_simd.load(std::memory_order_relaxed) && dexsynth::g_has_avx) {
    dexsynth::sqr_mat_td_avx(res, mat, diag, nr, nc);
  } else {
    dexsynth::library_sqr_mat_td()(res, mat, diag, nr, nc);
  }
}
