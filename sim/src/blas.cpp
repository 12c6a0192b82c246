// MuJoCo 2.2.2's mju_addToScl (res += vec * scl), the inner loop of its dense constraint projection
// (mju_sqrMatTD in mj_projectConstraint) and of the Newton solver's Hessian: Debian builds MuJoCo for
// baseline x86-64, one double per instruction. Defined here, it takes the place of the library's for
// MuJoCo's own calls too (they go through its PLT; libdexsynth_sim.so precedes libmujoco.so in every
// executable's search order). Each element is still one IEEE multiply and one add, in the same order,
// so the result is the same bits: four at a time with AVX (no FMA: fused multiply-adds round once and
// would change bits) once engaged, MuJoCo's own function until then (fast_paths.cpp engages them after
// its self-check). Compiled only with DEXSYNTH_MUJOCO_FASTPATHS: these definitions replace MuJoCo's by
// merely being linked. Tested bit for bit against the library's function.

#include <dlfcn.h>
#include <immintrin.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <mutex>
#include <vector>

#include <mujoco/mujoco.h>

#include "dexsynth/sim/collision.h"
#include "fast_paths_internal.h"

namespace dexsynth {
namespace {

using AddToScl = void (*)(mjtNum*, const mjtNum*, mjtNum, int);
using SqrMatTD = void (*)(mjtNum*, const mjtNum*, const mjtNum*, int, int);
using Dot = mjtNum (*)(const mjtNum*, const mjtNum*, int);
using SolveM2 = void (*)(const mjModel*, mjData*, mjtNum*, const mjtNum*, int);
using MulMatVec = void (*)(mjtNum*, const mjtNum*, const mjtNum*, int, int);
using CholFactor = int (*)(mjtNum*, int, mjtNum);
using CholSolve = void (*)(mjtNum*, const mjtNum*, const mjtNum*, int);

// MuJoCo's own function of that name (the next definition after this library's), looked up once.
template <typename Function, const char* kName>
Function library() {
  static const Function function = reinterpret_cast<Function>(dlsym(RTLD_NEXT, kName));
  return function;
}
constexpr char kSolveM2[] = "mj_solveM2", kDot[] = "mju_dot", kSqrMatTD[] = "mju_sqrMatTD",
               kAddToScl[] = "mju_addToScl", kMulMatVec[] = "mju_mulMatVec", kMulMatTVec[] = "mju_mulMatTVec",
               kCholFactor[] = "mju_cholFactor", kCholSolve[] = "mju_cholSolve";
SolveM2 library_solve_m2() { return library<SolveM2, kSolveM2>(); }
Dot library_dot() { return library<Dot, kDot>(); }
SqrMatTD library_sqr_mat_td() { return library<SqrMatTD, kSqrMatTD>(); }
AddToScl library_add_to_scl() { return library<AddToScl, kAddToScl>(); }
MulMatVec library_mul_mat_vec() { return library<MulMatVec, kMulMatVec>(); }
MulMatVec library_mul_mat_t_vec() { return library<MulMatVec, kMulMatTVec>(); }
CholFactor library_chol_factor() { return library<CholFactor, kCholFactor>(); }
CholSolve library_chol_solve() { return library<CholSolve, kCholSolve>(); }

// Whether [a, a + n) and [b, b + m) share an element.
bool overlap(const mjtNum* a, long n, const mjtNum* b, long m) { return a < b + m && b < a + n; }

using internal::BlasFunction;
using internal::Engage;

// Off until fast_paths.cpp engages it (no static initialiser switches anything on).
std::atomic<Engage> g_mode{Engage::kOff};
std::array<std::atomic<long>, internal::kBlasFunctions> g_calls{};

// Whether the AVX implementations are chosen, counting the call in the self-check's mode.
inline bool simd_on(BlasFunction function) {
  const Engage mode = g_mode.load(std::memory_order_relaxed);
  if (mode == Engage::kCounting) g_calls[function].fetch_add(1, std::memory_order_relaxed);
  return mode != Engage::kOff;
}

// MuJoCo's own, or a plain loop where it cannot be found: what runs without AVX or with it switched off.
void add_to_scl_portable(mjtNum* res, const mjtNum* vec, mjtNum scl, int n) {
  if (const AddToScl library = library_add_to_scl()) {
    library(res, vec, scl, n);
  } else {
    for (int i = 0; i < n; ++i) res[i] = vec[i] * scl + res[i];
  }
}
mjtNum dot_portable(const mjtNum* vec1, const mjtNum* vec2, int n) { return library_dot()(vec1, vec2, n); }

__attribute__((target("avx"))) void add_to_scl_avx(mjtNum* res, const mjtNum* vec, mjtNum scl, int n) {
  const __m256d s = _mm256_set1_pd(scl);
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    const __m256d product = _mm256_mul_pd(_mm256_loadu_pd(vec + i), s);
    _mm256_storeu_pd(res + i, _mm256_add_pd(product, _mm256_loadu_pd(res + i)));
  }
  if (i + 2 <= n) {
    const __m128d product = _mm_mul_pd(_mm_loadu_pd(vec + i), _mm256_castpd256_pd128(s));
    _mm_storeu_pd(res + i, _mm_add_pd(product, _mm_loadu_pd(res + i)));
    i += 2;
  }
  if (i < n) res[i] = vec[i] * scl + res[i];
}

__attribute__((target("avx"))) void add_to_scl_checked_avx(mjtNum* res, const mjtNum* vec, mjtNum scl,
                                                           int n) {
  // Partly overlapping arrays would see a different order of reads and writes four at a time.
  if (res != vec && res < vec + n && vec < res + n) return add_to_scl_portable(res, vec, scl, n);
  add_to_scl_avx(res, vec, scl, n);
}

// Lanes [0, count) of a block of four, for the ends of rows.
__attribute__((target("avx"))) inline __m256i first_lanes(int count) {
  return _mm256_setr_epi64x(count > 0 ? -1 : 0, count > 1 ? -1 : 0, count > 2 ? -1 : 0, count > 3 ? -1 : 0);
}

// out[0, 4 kBlocks) = sum over e of factor[e] * in[row[e] * nc + (0, 4 kBlocks)], each product added to
// the running sum in the order of e, from +0. Masked: the last block's lanes from `last_lanes` on (past
// the row's end) are neither read nor written.
template <int kBlocks, bool kMasked>
__attribute__((target("avx"))) void sum_rows(const mjtNum* in, int nc, const int* row, const mjtNum* factor,
                                             int count, int last_lanes, mjtNum* out) {
  const __m256i last = first_lanes(last_lanes);
  __m256d sum[kBlocks];
  for (int b = 0; b < kBlocks; ++b) sum[b] = _mm256_setzero_pd();
  for (int e = 0; e < count; ++e) {
    const __m256d f = _mm256_set1_pd(factor[e]);
    const mjtNum* x = in + row[e] * nc;
    for (int b = 0; b < kBlocks; ++b) {
      const __m256d v =
          kMasked && b == kBlocks - 1 ? _mm256_maskload_pd(x + 4 * b, last) : _mm256_loadu_pd(x + 4 * b);
      sum[b] = _mm256_add_pd(_mm256_mul_pd(v, f), sum[b]);
    }
  }
  for (int b = 0; b < kBlocks; ++b) {
    if (kMasked && b == kBlocks - 1)
      _mm256_maskstore_pd(out + 4 * b, last, sum[b]);
    else
      _mm256_storeu_pd(out + 4 * b, sum[b]);
  }
}

// sum_rows for 1 to 4 blocks, the last one whole or masked.
using SumRows = void (*)(const mjtNum*, int, const int*, const mjtNum*, int, int, mjtNum*);
constexpr SumRows kSumRows[8] = {sum_rows<1, false>, sum_rows<1, true>,  sum_rows<2, false>,
                                 sum_rows<2, true>,  sum_rows<3, false>, sum_rows<3, true>,
                                 sum_rows<4, false>, sum_rows<4, true>};

// MuJoCo 2.2.2's mju_sqrMatTD (res = mat' diag mat, nc x nc, from nr x nc; diag NULL: identity): zero
// res; for each row j with diag[j] != 0 and each i with tmp = mat[j][i] != 0 (times diag[j]), add
// tmp * mat[j][0..i] to res[i][0..i] (mju_addToScl: product, then plus res); then copy the lower
// triangle up. Here each row i of res is summed in registers, up to sixteen elements at a time, over
// the same rows j, skipped by the same tests and taken in the same order: the same additions, so the
// same bits. Elements past i are summed too and overwritten by the copy; nothing past a row's end is
// read or written.
__attribute__((target("avx"))) void sqr_mat_td_avx(mjtNum* res, const mjtNum* mat, const mjtNum* diag, int nr,
                                                   int nc) {
  thread_local std::vector<int> rows;
  thread_local std::vector<mjtNum> factors;
  if (static_cast<int>(rows.size()) < nr) rows.resize(nr), factors.resize(nr);
  int* row = rows.data();
  mjtNum* factor = factors.data();
  for (int i = 0; i < nc; ++i) {
    int count = 0;
    for (int j = 0; j < nr; ++j) {
      if (diag && diag[j] == 0) continue;
      mjtNum tmp = mat[j * nc + i];
      if (tmp == 0) continue;
      if (diag) tmp *= diag[j];
      row[count] = j;
      factor[count] = tmp;
      ++count;
    }
    for (int k = 0; k <= i; k += 16) {
      const int blocks = std::min(4, (i - k) / 4 + 1);
      const bool masked = nc - k < 4 * blocks;
      const mjtNum* in = mat + k;
      mjtNum* out = res + i * nc + k;
      kSumRows[(blocks - 1) * 2 + masked](in, nc, row, factor, count, nc - k - 4 * (blocks - 1), out);
    }
  }
  for (int i = 0; i < nc; ++i)
    for (int k = i + 1; k < nc; ++k) res[i * nc + k] = res[k * nc + i];
}

// MuJoCo 2.2.2's mju_dot (SSE2 build): four running sums a0..a3 over elements 4k, 4k+1, 4k+2, 4k+3
// (two per register), then (a2 + a0) + (a3 + a1), then the n % 4 remaining products summed left to
// right and added. One AVX register holds the four sums: the same additions in the same order.
__attribute__((target("avx"))) mjtNum dot_avx(const mjtNum* vec1, const mjtNum* vec2, int n) {
  mjtNum res = 0;
  int i = 0;
  if (n >= 4) {
    __m256d sum = _mm256_setzero_pd();
    for (; i + 4 <= n; i += 4)
      sum = _mm256_add_pd(sum, _mm256_mul_pd(_mm256_loadu_pd(vec2 + i), _mm256_loadu_pd(vec1 + i)));
    alignas(32) mjtNum a[4];
    _mm256_store_pd(a, sum);
    res = (a[2] + a[0]) + (a[3] + a[1]);
  }
  switch (n - i) {
    case 3:
      res += (vec1[i] * vec2[i] + vec1[i + 1] * vec2[i + 1]) + vec1[i + 2] * vec2[i + 2];
      break;
    case 2:
      res += vec1[i] * vec2[i] + vec1[i + 1] * vec2[i + 1];
      break;
    case 1:
      res += vec1[i] * vec2[i];
      break;
    default:
      break;
  }
  return res;
}

// MuJoCo 2.2.2's mju_mulMatVec (res[r] = mju_dot(row r, vec, nc)), mju_mulMatTVec (res = 0, then
// mju_addToScl(res, row r, vec[r], nc) for each r with vec[r] != 0, NaN included) and mju_cholFactor
// (per column j: d = mat[j][j] - dot(row j, row j, j), raised to mindiag below it (rank - 1), stored as
// sqrt(d); then mat[i][j] = (mat[i][j] - dot(row i, row j, j)) * (1 / that) for i > j), all read off
// the library's machine code, with the same dot products and sums inlined instead of a call each.
__attribute__((target("avx"))) void mul_mat_vec_avx(mjtNum* res, const mjtNum* mat, const mjtNum* vec, int nr,
                                                    int nc) {
  for (int r = 0; r < nr; ++r) res[r] = dot_avx(mat + static_cast<long>(r) * nc, vec, nc);
}

__attribute__((target("avx"))) void mul_mat_t_vec_avx(mjtNum* res, const mjtNum* mat, const mjtNum* vec,
                                                      int nr, int nc) {
  for (int c = 0; c < nc; ++c) res[c] = 0;
  for (int r = 0; r < nr; ++r)
    if (vec[r] != 0 || vec[r] != vec[r]) add_to_scl_avx(res, mat + static_cast<long>(r) * nc, vec[r], nc);
}

__attribute__((target("avx"))) int chol_factor_avx(mjtNum* mat, int n, mjtNum mindiag) {
  int rank = n;
  for (int j = 0; j < n; ++j) {
    mjtNum* row_j = mat + static_cast<long>(j) * n;
    mjtNum diagonal = row_j[j];
    if (j) diagonal -= dot_avx(row_j, row_j, j);
    if (diagonal < mindiag) {
      diagonal = mindiag;
      --rank;
    }
    row_j[j] = std::sqrt(diagonal);
    const mjtNum inverse = 1 / row_j[j];
    for (int i = j + 1; i < n; ++i) {
      mjtNum* row_i = mat + static_cast<long>(i) * n;
      row_i[j] = (row_i[j] - dot_avx(row_i, row_j, j)) * inverse;
    }
  }
  return rank;
}

// MuJoCo 2.2.2's mju_cholSolve (read off its machine code): res = vec; forward, res[i] = (res[i] -
// dot(row i, res, i)) / mat[i][i]; backward, res[i] -= mat[j][i] * res[j] for j = i+1 .. n-1 in turn,
// then res[i] /= mat[i][i].
__attribute__((target("avx"))) void chol_solve_avx(mjtNum* res, const mjtNum* mat, const mjtNum* vec, int n) {
  if (res != vec)
    for (int i = 0; i < n; ++i) res[i] = vec[i];
  for (int i = 0; i < n; ++i) {
    if (i) res[i] -= dot_avx(mat + static_cast<long>(i) * n, res, i);
    res[i] /= mat[static_cast<long>(i) * (n + 1)];
  }
  for (int i = n - 1; i >= 0; --i) {
    for (int j = i + 1; j < n; ++j) res[i] -= mat[static_cast<long>(j) * n + i] * res[j];
    res[i] /= mat[static_cast<long>(i) * (n + 1)];
  }
}

// MuJoCo 2.2.2's mj_solveM2 (x = sqrt(inv(D)) inv(L') y for n vectors of nv; read off its machine code):
// copy y to x; per vector, for i = nv-1 down to 0, unless dof i is simple (dof_simplenum) or tmp = x[i]
// is zero, x[j] -= qLD[adr++] * tmp along i's parent chain from adr = dof_Madr[i] + 1; then x[i] *=
// qLDiagSqrtInv[i]. Four vectors at a time, one per AVX lane, transposed into a scratch block: the same
// operations per vector, and a lane whose tmp is zero keeps its x (as MuJoCo skips it).
__attribute__((target("avx"))) void solve_m2_avx(const mjModel* m, mjData* d, mjtNum* x, const mjtNum* y,
                                                 int n) {
  const int nv = m->nv;
  const int *parent = m->dof_parentid, *madr = m->dof_Madr, *simple = m->dof_simplenum;
  const mjtNum *qLD = d->qLD, *sqrt_inv = d->qLDiagSqrtInv;
  thread_local std::vector<mjtNum> scratch;
  scratch.resize(4 * static_cast<size_t>(nv) + 4);
  mjtNum* block = scratch.data();
  const __m256d zero = _mm256_setzero_pd();
  int v = 0;
  for (; v + 4 <= n; v += 4) {
    const mjtNum* in = y + static_cast<size_t>(v) * nv;
    for (int i = 0; i < nv; ++i)
      for (int lane = 0; lane < 4; ++lane) block[4 * i + lane] = in[lane * nv + i];
    for (int i = nv - 1; i >= 0; --i) {
      if (simple[i]) continue;
      const __m256d tmp = _mm256_loadu_pd(block + 4 * i);
      const __m256d live = _mm256_cmp_pd(tmp, zero, _CMP_NEQ_UQ);  // tmp != 0 or NaN
      if (_mm256_movemask_pd(live) == 0) continue;
      int adr = madr[i] + 1;
      for (int j = parent[i]; j >= 0; j = parent[j]) {
        const __m256d xj = _mm256_loadu_pd(block + 4 * j);
        const __m256d updated = _mm256_sub_pd(xj, _mm256_mul_pd(_mm256_set1_pd(qLD[adr++]), tmp));
        _mm256_storeu_pd(block + 4 * j, _mm256_blendv_pd(xj, updated, live));
      }
    }
    mjtNum* out = x + static_cast<size_t>(v) * nv;
    for (int i = 0; i < nv; ++i)
      for (int lane = 0; lane < 4; ++lane) out[lane * nv + i] = block[4 * i + lane] * sqrt_inv[i];
  }
  if (v < n)
    library_solve_m2()(m, d, x + static_cast<size_t>(v) * nv, y + static_cast<size_t>(v) * nv, n - v);
}

// mju_addToScl and mju_dot are called thousands of times a step, mostly on short vectors: they jump
// straight to the chosen implementation (a test and a register spill per call cost 5 % of a validation).
std::atomic<AddToScl> g_add_to_scl{add_to_scl_portable};
std::atomic<Dot> g_dot{dot_portable};

void add_to_scl_counted(mjtNum* res, const mjtNum* vec, mjtNum scl, int n) {
  g_calls[internal::kAddToScl].fetch_add(1, std::memory_order_relaxed);
  add_to_scl_checked_avx(res, vec, scl, n);
}
mjtNum dot_counted(const mjtNum* vec1, const mjtNum* vec2, int n) {
  g_calls[internal::kDot].fetch_add(1, std::memory_order_relaxed);
  return dot_avx(vec1, vec2, n);
}

}  // namespace

namespace internal {

bool cpu_has_avx() {
  static const bool avx = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx") != 0;
  }();
  return avx;
}

const char* missing_library_function() {
  for (const char* name : kBlasNames)
    if (!dlsym(RTLD_NEXT, name)) return name;
  if (!dlsym(RTLD_NEXT, "mj_deleteModel")) return "mj_deleteModel";
  return nullptr;
}

bool engage_simd_blas(Engage mode) {
  if (mode != Engage::kOff && (!cpu_has_avx() || missing_library_function())) mode = Engage::kOff;
  for (std::atomic<long>& calls : g_calls) calls.store(0, std::memory_order_relaxed);
  g_add_to_scl = mode == Engage::kOff  ? add_to_scl_portable
                 : mode == Engage::kOn ? add_to_scl_checked_avx
                                       : add_to_scl_counted;
  g_dot = mode == Engage::kOff ? dot_portable : mode == Engage::kOn ? dot_avx : dot_counted;
  g_mode = mode;
  return mode != Engage::kOff;
}

bool simd_blas_engaged() { return g_mode.load() != Engage::kOff; }

std::array<long, kBlasFunctions> simd_blas_calls() {
  std::array<long, kBlasFunctions> calls{};
  for (int i = 0; i < kBlasFunctions; ++i) calls[i] = g_calls[i].load(std::memory_order_relaxed);
  return calls;
}

}  // namespace internal

void library_mju_addToScl(mjtNum* res, const mjtNum* vec, mjtNum scl, int n) {
  library_add_to_scl()(res, vec, scl, n);
}
mjtNum library_mju_dot(const mjtNum* vec1, const mjtNum* vec2, int n) { return library_dot()(vec1, vec2, n); }
void library_mj_solveM2(const mjModel* m, mjData* d, mjtNum* x, const mjtNum* y, int n) {
  library_solve_m2()(m, d, x, y, n);
}
void library_mju_mulMatVec(mjtNum* res, const mjtNum* mat, const mjtNum* vec, int nr, int nc) {
  library_mul_mat_vec()(res, mat, vec, nr, nc);
}
void library_mju_mulMatTVec(mjtNum* res, const mjtNum* mat, const mjtNum* vec, int nr, int nc) {
  library_mul_mat_t_vec()(res, mat, vec, nr, nc);
}
int library_mju_cholFactor(mjtNum* mat, int n, mjtNum mindiag) {
  return library_chol_factor()(mat, n, mindiag);
}
void library_mju_cholSolve(mjtNum* res, const mjtNum* mat, const mjtNum* vec, int n) {
  library_chol_solve()(res, mat, vec, n);
}
void library_mju_sqrMatTD(mjtNum* res, const mjtNum* mat, const mjtNum* diag, int nr, int nc) {
  library_sqr_mat_td()(res, mat, diag, nr, nc);
}

}  // namespace dexsynth

extern "C" void mju_addToScl(mjtNum* res, const mjtNum* vec, mjtNum scl, int n) {
  dexsynth::g_add_to_scl.load(std::memory_order_relaxed)(res, vec, scl, n);
}

extern "C" void mju_sqrMatTD(mjtNum* res, const mjtNum* mat, const mjtNum* diag, int nr, int nc) {
  // MuJoCo never passes overlapping res and mat here (res is nc x nc scratch or efc_AR / the Hessian).
  if (dexsynth::simd_on(dexsynth::internal::kSqrMatTD)) {
    dexsynth::sqr_mat_td_avx(res, mat, diag, nr, nc);
  } else {
    dexsynth::library_sqr_mat_td()(res, mat, diag, nr, nc);
  }
}

extern "C" mjtNum mju_dot(const mjtNum* vec1, const mjtNum* vec2, int n) {
  return dexsynth::g_dot.load(std::memory_order_relaxed)(vec1, vec2, n);
}

extern "C" void mj_solveM2(const mjModel* m, mjData* d, mjtNum* x, const mjtNum* y, int n) {
  // x and y are distinct arrays in MuJoCo's one call (mj_projectConstraint: scratch from efc_J).
  if (dexsynth::simd_on(dexsynth::internal::kSolveM2) && x != y)
    dexsynth::solve_m2_avx(m, d, x, y, n);
  else
    dexsynth::library_solve_m2()(m, d, x, y, n);
}

// Written while read, a res aliasing mat or vec would see a different order here (MuJoCo never aliases
// them): such calls go to the library's.
extern "C" void mju_mulMatVec(mjtNum* res, const mjtNum* mat, const mjtNum* vec, int nr, int nc) {
  using namespace dexsynth;
  const bool apart = !overlap(res, nr, mat, static_cast<long>(nr) * nc) && !overlap(res, nr, vec, nc);
  const MulMatVec function = simd_on(internal::kMulMatVec) && apart ? mul_mat_vec_avx : library_mul_mat_vec();
  function(res, mat, vec, nr, nc);
}

extern "C" void mju_mulMatTVec(mjtNum* res, const mjtNum* mat, const mjtNum* vec, int nr, int nc) {
  using namespace dexsynth;
  const bool apart = !overlap(res, nc, mat, static_cast<long>(nr) * nc) && !overlap(res, nc, vec, nr);
  const MulMatVec function =
      simd_on(internal::kMulMatTVec) && apart ? mul_mat_t_vec_avx : library_mul_mat_t_vec();
  function(res, mat, vec, nr, nc);
}

extern "C" int mju_cholFactor(mjtNum* mat, int n, mjtNum mindiag) {
  if (dexsynth::simd_on(dexsynth::internal::kCholFactor)) return dexsynth::chol_factor_avx(mat, n, mindiag);
  return dexsynth::library_chol_factor()(mat, n, mindiag);
}

extern "C" void mju_cholSolve(mjtNum* res, const mjtNum* mat, const mjtNum* vec, int n) {
  // res may be vec (MuJoCo solves in place), not a part of mat or a shifted vec.
  if (dexsynth::simd_on(dexsynth::internal::kCholSolve) &&
      !dexsynth::overlap(res, n, mat, static_cast<long>(n) * n) &&
      (res == vec || !dexsynth::overlap(res, n, vec, n)))
    dexsynth::chol_solve_avx(res, mat, vec, n);
  else
    dexsynth::library_chol_solve()(res, mat, vec, n);
}
