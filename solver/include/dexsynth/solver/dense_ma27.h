#pragma once
// A dense, re-entrant symmetric-indefinite solver behind MA27's documented Fortran interface (MA27ID,
// MA27AD, MA27BD, MA27CD), written here from the interface's documentation (no HSL code). Debian's Ipopt
// 3.11 was built with the HSL loader: LSL_setMA27 hands it these four functions and `linear_solver ma27`
// then solves the augmented systems with them instead of sequential MUMPS, whose Fortran module state
// allows one solve per process at a time (docs/SYNTHESIS.md, "Ipopt in parallel").
//
// What it does: P A P^T = L D L^T with Bunch-Kaufman pivoting (1x1 and 2x2 blocks, growth bound
// alpha = (1 + sqrt 17) / 8) on a dense copy of the matrix; O(N^3) work, meant for N up to a few hundred
// (the grasp NLPs have 22 to 40). All state lives in the caller's arrays (A, IW, IKEEP), so calls on
// different arrays may run at once on any threads.
//
// Interface, as Ipopt's Ma27TSolverInterface uses it (indices 1-based, arrays as in MA27's documentation):
// - ma27id(ICNTL[30], CNTL[5]): defaults. CNTL(3) (pivots at or below it are zero) is honoured;
//   CNTL(1) (the threshold pivoting tolerance) is not needed: Bunch-Kaufman's fixed growth bound is stabler
//   than any threshold MA27 allows below 0.5, so Ipopt's IncreaseQuality has nothing to raise.
// - ma27ad(N, NZ, IRN, ICN, IW, LIW, IKEEP[3N], IW1[2N], NSTEPS, IFLAG, ICNTL, CNTL, INFO[20], OPS):
//   checks the structure; INFO(5) = LA and INFO(6) = LIW the factorisation needs; INFO(1) = -1 for N < 1,
//   -2 for NZ < 0, +1 (a warning, INFO(2) = how many) when entries lie outside 1..N (they are ignored).
// - ma27bd(N, NZ, IRN, ICN, A[LA], LA, IW[LIW], LIW, IKEEP, NSTEPS, MAXFRT, IW1, ICNTL, CNTL, INFO):
//   A(1..NZ) holds the entries (either triangle; duplicates are summed); on return A and IW hold the factors.
//   INFO(1) = 0, or -3 (LIW too small) / -4 (LA too small) with the size needed in INFO(2), or +3 when the
//   matrix is singular (INFO(2) = its numerical rank). INFO(14) = number of 2x2 pivots, INFO(15) = number
//   of negative eigenvalues (what Ipopt reads for the inertia). MAXFRT = N.
// - ma27cd(N, A, LA, IW, LIW, W[MAXFRT], MAXFRT, RHS[N], IW1[NSTEPS], NSTEPS, ICNTL, CNTL): overwrites
//   RHS with the solution. A zero pivot contributes zero to the solution (the least-squares choice).

extern "C" {

void dexsynth_ma27id(int* icntl, double* cntl);
void dexsynth_ma27ad(int* n, int* nz, const int* irn, const int* icn, int* iw, int* liw, int* ikeep, int* iw1,
                     int* nsteps, int* iflag, int* icntl, double* cntl, int* info, double* ops);
void dexsynth_ma27bd(int* n, int* nz, const int* irn, const int* icn, double* a, int* la, int* iw, int* liw,
                     int* ikeep, int* nsteps, int* maxfrt, int* iw1, int* icntl, double* cntl, int* info);
void dexsynth_ma27cd(int* n, double* a, int* la, int* iw, int* liw, double* w, int* maxfrt, double* rhs,
                     int* iw1, int* nsteps, int* icntl, double* cntl);

}  // extern "C"
