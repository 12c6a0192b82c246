#pragma once
// Faster convex collisions for MuJoCo 2.2.2, with the same contacts.
//
// MuJoCo collides a mesh with a box or a mesh by libccd's MPR over a support function that hill-climbs
// the mesh's convex-hull graph from hull vertex 0 at every support query (`mjc_Convex`, `mjccd_support`
// in engine_collision_convex.c). On the shared hands' meshes (700 to 1150 hull vertices) that climb is
// the largest single cost of a validation. The replacement runs the same MPR with the same parameters
// and returns the same vertex from each support query, but starts the climb where the same query of the
// same geom pair ended at the previous call (the previous time step, when nothing moved much), so it
// usually takes one neighbourhood scan instead of a walk across the hull. A greedy climb over a convex
// polytope's edge graph ends at the maximum whatever the start, except where vertices tie or nearly tie
// (MPR's directions are normals of faces built from earlier support points, so faces tie exactly; float
// rounding of the hull vertices makes the graph non-convex at about 3e-8 of its size): where any
// neighbour of the end lies within 1e-6 x rbound of it, the query climbs again from vertex 0 as MuJoCo
// does. Pairs that a plane clearly separates skip MPR (which finds no penetration there either). Tested
// bit for bit against MuJoCo's own function on real grasps (test_sim, sim_profile --compare).
//
// One of the MuJoCo fast paths (dexsynth/sim/fast_paths.h): compiled in only with the CMake option
// DEXSYNTH_MUJOCO_FASTPATHS, engaged by SimScene::build's first call (process-wide: MuJoCo's collision
// table is global) after a self-check proves that MuJoCo's collision driver calls it and that it gives
// MuJoCo's bits; only when the loaded library is 2.2.2 and its table holds one function for box-mesh and
// mesh-mesh, as 2.2.2 does.

struct mjModel_;
struct mjData_;

namespace dexsynth {

/// Switches the replacement on or off for the whole process (MuJoCo's table is global: do not switch
/// while other threads simulate). Returns whether it is now on; false when `on` is asked but it is not
/// compiled in or the self-check (run on the first such call, fast_paths.h) did not pass for it.
bool set_warm_started_convex_collision(bool on);

/// Whether the replacement is installed.
bool warm_started_convex_collision();

/// Forgets what the replacement remembers of every model (where support climbs ended, the proofs that
/// let it skip them, the hull layouts), in every thread: to be called before a model is deleted, since
/// a new one can be allocated at its address. SimScene does; so does mj_deleteModel where the link
/// order puts libdexsynth_sim.so before libmujoco.so (as it does for dexsynth's executables).
void forget_collision_memory();

/// MuJoCo's mju_sqrMatTD, mju_addToScl and mju_dot (its dense constraint projection J M^-1 J' and Newton
/// Hessian), mju_mulMatVec, mju_mulMatTVec, mju_cholFactor and mju_cholSolve (Newton's Cholesky) and
/// mj_solveM2 (the projection's back-substitution) are defined in libdexsynth_sim.so (blas.cpp) and so
/// replace the library's for MuJoCo's own calls: with AVX, every product and sum in the library's order (no
/// fused multiply-add, which rounds once), so the same bits. Compiled in only with the CMake option
/// DEXSYNTH_MUJOCO_FASTPATHS; engaged as the convex collision above (after the self-check, where the CPU
/// has AVX); off, the library's own runs. Returns whether it is now on. Process-wide: do not switch while
/// other threads simulate.
bool set_simd_blas(bool on);
bool simd_blas();
/// The library's own functions (for tests; MuJoCo's functions themselves where not compiled in).
void library_mju_addToScl(double* res, const double* vec, double scl, int n);
double library_mju_dot(const double* vec1, const double* vec2, int n);
void library_mj_solveM2(const mjModel_* m, mjData_* d, double* x, const double* y, int n);
void library_mju_sqrMatTD(double* res, const double* mat, const double* diag, int nr, int nc);
void library_mju_mulMatVec(double* res, const double* mat, const double* vec, int nr, int nc);
void library_mju_mulMatTVec(double* res, const double* mat, const double* vec, int nr, int nc);
int library_mju_cholFactor(double* mat, int n, double mindiag);
void library_mju_cholSolve(double* res, const double* mat, const double* vec, int n);

}  // namespace dexsynth
