#include "dexsynth/solver/dense_ma27.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

// Storage of a factorisation (what ma27bd leaves for ma27cd):
//   IW(1) = kMagic, IW(2) = N, IW(3) = offset of the factor in A, IW(4) = number of negative eigenvalues,
//   IW(5..4+N) = pivot order (0-based: position i holds original row perm[i]),
//   IW(5+N..4+2N) = pivot kind per position (kOneByOne, kZero, kFirstOfTwo, kSecondOfTwo).
//   A(offset+1 .. offset+N*N) = the dense N x N factor, column-major, lower triangle: L below the diagonal
//   (unit diagonal implied), D on the diagonal and, for a 2x2 block at (k, k+1), its off-diagonal at (k+1,
//   k).
// The factor sits after the NZ input entries so that reading them and writing it never overlap.

namespace {

constexpr int kMagic = 0x4d413237;  // "MA27"
constexpr int kHeader = 4;
enum PivotKind : int { kOneByOne = 1, kZero = 0, kFirstOfTwo = 2, kSecondOfTwo = 3 };

long long factor_offset(int nz) { return nz; }
long long required_la(int n, int nz) { return factor_offset(nz) + static_cast<long long>(n) * n; }
long long required_liw(int n) { return kHeader + 2LL * n; }

void clear_info(int* info) { std::fill(info, info + 20, 0); }

// Ipopt keeps LA and LIW in Fortran integers: sizes beyond them cannot be asked for.
int clamp_int(long long value) {
  return static_cast<int>(std::min<long long>(value, std::numeric_limits<int>::max()));
}

struct Dense {
  double* data;
  int n;
  double& operator()(int i, int j) const { return data[i + static_cast<long long>(j) * n]; }
};

// Exchanges rows/columns p < q of the symmetric matrix held in F's lower triangle, and rows p and q of the
// finished columns of L before it, so that the whole factorisation is of one permuted matrix.
void symmetric_swap(const Dense& F, int p, int q) {
  const int n = F.n;
  for (int j = 0; j < p; ++j) std::swap(F(p, j), F(q, j));
  for (int j = p + 1; j < q; ++j) std::swap(F(j, p), F(q, j));
  for (int i = q + 1; i < n; ++i) std::swap(F(i, p), F(i, q));
  std::swap(F(p, p), F(q, q));
}

}  // namespace

extern "C" {

void dexsynth_ma27id(int* icntl, double* cntl) {
  // The values MA27's documentation lists; only CNTL(3) is read here.
  std::fill(icntl, icntl + 30, 0);
  icntl[0] = 6;   // error message stream
  icntl[1] = 6;   // diagnostic stream
  icntl[2] = 0;   // diagnostic level
  cntl[0] = 0.1;  // threshold pivoting tolerance
  cntl[1] = 1.0;  // dense-row threshold of the analysis
  cntl[2] = 0.0;  // pivots of modulus at or below this are zero
  cntl[3] = cntl[4] = 0.0;
}

void dexsynth_ma27ad(int* n, int* nz, const int* irn, const int* icn, int* /*iw*/, int* /*liw*/, int* ikeep,
                     int* /*iw1*/, int* nsteps, int* /*iflag*/, int* /*icntl*/, double* /*cntl*/, int* info,
                     double* ops) {
  clear_info(info);
  if (*n < 1) {
    info[0] = -1, info[1] = *n;
    return;
  }
  if (*nz < 0) {
    info[0] = -2, info[1] = *nz;
    return;
  }
  int outside = 0;
  for (int k = 0; k < *nz; ++k)
    if (irn[k] < 1 || irn[k] > *n || icn[k] < 1 || icn[k] > *n) ++outside;
  if (outside > 0) info[0] = 1, info[1] = outside;
  // The pivot order is chosen numerically in ma27bd; IKEEP holds the identity for callers that read it.
  for (int i = 0; i < *n; ++i) ikeep[i] = i + 1, ikeep[*n + i] = 0, ikeep[2 * *n + i] = 0;
  *nsteps = 1;
  const long long la = required_la(*n, *nz), liw = required_liw(*n);
  info[2] = info[4] = info[6] = clamp_int(la);   // NRLTOT, NRLNEC, NRLADU
  info[3] = info[5] = info[7] = clamp_int(liw);  // NIRTOT, NIRNEC, NIRADU
  info[10] = 0;                                  // compressions
  if (ops) *ops = static_cast<double>(*n) * *n * *n / 3.0;
}

void dexsynth_ma27bd(int* n_in, int* nz_in, const int* irn, const int* icn, double* a, int* la, int* iw,
                     int* liw, int* /*ikeep*/, int* nsteps, int* maxfrt, int* /*iw1*/, int* /*icntl*/,
                     double* cntl, int* info) {
  clear_info(info);
  const int n = *n_in, nz = *nz_in;
  if (n < 1) {
    info[0] = -1, info[1] = n;
    return;
  }
  if (nz < 0) {
    info[0] = -2, info[1] = nz;
    return;
  }
  if (*liw < required_liw(n)) {
    info[0] = -3, info[1] = clamp_int(required_liw(n));
    return;
  }
  if (*la < required_la(n, nz)) {
    info[0] = -4, info[1] = clamp_int(required_la(n, nz));
    return;
  }
  const long long offset = factor_offset(nz);
  const Dense F{a + offset, n};
  std::fill(F.data, F.data + static_cast<long long>(n) * n, 0.0);
  for (int k = 0; k < nz; ++k) {
    int i = irn[k] - 1, j = icn[k] - 1;
    if (i < 0 || i >= n || j < 0 || j >= n) continue;
    if (i < j) std::swap(i, j);
    F(i, j) += a[k];
  }
  // MA27's rule: a pivot is zero only at or below CNTL(3) (default 0). A threshold relative to the largest
  // entry would call pivots zero in Ipopt's late systems, whose barrier terms reach 1e10 next to entries
  // of 1.
  const double zero = std::max(cntl[2], 0.0);

  int* perm = iw + kHeader;
  int* kind = perm + n;
  for (int i = 0; i < n; ++i) perm[i] = i;
  const double alpha = (1.0 + std::sqrt(17.0)) / 8.0;
  int negative = 0, two_by_two = 0, rank = n;
  for (int k = 0; k < n;) {
    const double absakk = std::abs(F(k, k));
    int imax = k;
    double colmax = 0.0;
    for (int i = k + 1; i < n; ++i)
      if (std::abs(F(i, k)) > colmax) colmax = std::abs(F(i, k)), imax = i;
    if (std::max(absakk, colmax) <= zero) {
      // A zero column: L's column and the pivot are zero; the solve drops this component.
      kind[k] = kZero;
      F(k, k) = 0.0;
      for (int i = k + 1; i < n; ++i) F(i, k) = 0.0;
      --rank;
      ++k;
      continue;
    }
    int kp = k, size = 1;
    if (absakk < alpha * colmax) {
      double rowmax = 0.0;
      for (int j = k; j < imax; ++j) rowmax = std::max(rowmax, std::abs(F(imax, j)));
      for (int i = imax + 1; i < n; ++i) rowmax = std::max(rowmax, std::abs(F(i, imax)));
      if (absakk >= alpha * colmax * (colmax / rowmax)) {
        kp = k;
      } else if (std::abs(F(imax, imax)) >= alpha * rowmax) {
        kp = imax;
      } else {
        kp = imax, size = 2;
      }
    }
    const int kk = k + size - 1;
    if (kp != kk) {
      symmetric_swap(F, kk, kp);
      std::swap(perm[kk], perm[kp]);
    }
    if (size == 1) {
      const double d = F(k, k);
      if (std::abs(d) <= zero) {  // reachable only through the 1x1 choices above with a tiny diagonal
        kind[k] = kZero;
        F(k, k) = 0.0;
        for (int i = k + 1; i < n; ++i) F(i, k) = 0.0;
        --rank;
        ++k;
        continue;
      }
      kind[k] = kOneByOne;
      if (d < 0) ++negative;
      for (int j = k + 1; j < n; ++j) {
        const double t = F(j, k) / d;
        if (t == 0.0) continue;
        for (int i = j; i < n; ++i) F(i, j) -= F(i, k) * t;
      }
      for (int i = k + 1; i < n; ++i) F(i, k) /= d;
    } else {
      const double d11 = F(k, k), d21 = F(k + 1, k), d22 = F(k + 1, k + 1);
      const double det = d11 * d22 - d21 * d21;
      // Bunch-Kaufman's choice makes det < 0 (one eigenvalue of each sign); the other cases for safety.
      if (det < 0)
        negative += 1;
      else if (d11 + d22 < 0)
        negative += 2;
      ++two_by_two;
      kind[k] = kFirstOfTwo, kind[k + 1] = kSecondOfTwo;
      // L(i, k:k+1) = W(i, :) D^-1, with W the block's two columns below it; A22 -= W D^-1 W^T.
      for (int j = k + 2; j < n; ++j) {
        const double wj1 = F(j, k), wj2 = F(j, k + 1);
        const double l1 = (d22 * wj1 - d21 * wj2) / det, l2 = (d11 * wj2 - d21 * wj1) / det;
        for (int i = j; i < n; ++i) F(i, j) -= F(i, k) * l1 + F(i, k + 1) * l2;
      }
      for (int i = k + 2; i < n; ++i) {
        const double w1 = F(i, k), w2 = F(i, k + 1);
        F(i, k) = (d22 * w1 - d21 * w2) / det;
        F(i, k + 1) = (d11 * w2 - d21 * w1) / det;
      }
    }
    k += size;
  }
  iw[0] = kMagic, iw[1] = n, iw[2] = static_cast<int>(offset), iw[3] = negative;
  *nsteps = 1;
  *maxfrt = n;
  if (rank < n) info[0] = 3, info[1] = rank;
  info[8] = clamp_int(static_cast<long long>(n) * (n + 1) / 2);  // NRLBDU: reals in the factors
  info[9] = clamp_int(required_liw(n));                          // NIRBDU
  info[13] = two_by_two;                                         // NTWO
  info[14] = negative;                                           // NEIG
}

void dexsynth_ma27cd(int* n_in, double* a, int* /*la*/, int* iw, int* /*liw*/, double* w, int* /*maxfrt*/,
                     double* rhs, int* /*iw1*/, int* /*nsteps*/, int* /*icntl*/, double* /*cntl*/) {
  const int n = *n_in;
  if (n < 1 || iw[0] != kMagic || iw[1] != n) return;  // no factorisation of this size: MA27 has no flag here
  const Dense F{a + iw[2], n};
  const int* perm = iw + kHeader;
  const int* kind = perm + n;
  double* y = w;  // MAXFRT = N
  for (int i = 0; i < n; ++i) y[i] = rhs[perm[i]];
  // L y = P b (a 2x2 block's own off-diagonal is D's, not L's).
  for (int k = 0; k < n; ++k) {
    const int first = kind[k] == kFirstOfTwo ? k + 2 : k + 1;
    const double yk = y[k];
    if (yk != 0.0)
      for (int i = first; i < n; ++i) y[i] -= F(i, k) * yk;
  }
  // D z = y.
  for (int k = 0; k < n;) {
    if (kind[k] == kFirstOfTwo) {
      const double d11 = F(k, k), d21 = F(k + 1, k), d22 = F(k + 1, k + 1);
      const double det = d11 * d22 - d21 * d21;
      const double y1 = y[k], y2 = y[k + 1];
      y[k] = (d22 * y1 - d21 * y2) / det;
      y[k + 1] = (d11 * y2 - d21 * y1) / det;
      k += 2;
    } else {
      y[k] = kind[k] == kZero ? 0.0 : y[k] / F(k, k);
      k += 1;
    }
  }
  // L^T x = z.
  for (int k = n - 1; k >= 0; --k) {
    const int first = kind[k] == kFirstOfTwo ? k + 2 : k + 1;
    double sum = y[k];
    for (int i = first; i < n; ++i) sum -= F(i, k) * y[i];
    y[k] = sum;
  }
  for (int i = 0; i < n; ++i) rhs[perm[i]] = y[i];
}

}  // extern "C"
