#pragma once
// The MuJoCo fast paths: MuJoCo 2.2.2's own algorithms evaluated faster, with the same bits
// (dexsynth/sim/collision.h; docs/SIMULATION.md, "Speed"). They reach into MuJoCo's internals: blas.cpp
// defines MuJoCo API functions again (mju_sqrMatTD, mj_solveM2, ...) so that MuJoCo's own calls reach
// them, and collision.cpp writes into MuJoCo's collision table (mjCOLLISIONFUNC). Hence:
// - compiled in only with the CMake option DEXSYNTH_MUJOCO_FASTPATHS (default ON only where the MuJoCo
//   found is exactly 2.2.2); OFF, neither the definitions nor the table write exist;
// - engaged by the first SimScene::build only after a self-check at run time: mj_version() == 222, then
//   a small built-in scene (two convex meshes on a box; Newton, elliptic cones, noslip) stepped by MuJoCo
//   with the fast paths off, with each part on alone and with both on, counting the calls that reach
//   the replacements: every replaced function must be called from inside mj_step and every step's qpos,
//   qvel and contact count must equal MuJoCo's own to the bit. A part that fails stays off (MuJoCo's own
//   code runs) and one line on stderr says which check failed;
// - off where DEXSYNTH_NO_FASTPATHS is set (and not "0") when SimScene::build first runs, or by
//   set_mujoco_fast_paths(false) (`--no-fastpaths` of dexsynth validate, render, dataset filter).

#include <string>
#include <utility>
#include <vector>

namespace dexsynth {

struct MujocoFastPaths {
  bool compiled_in = false;       // built with DEXSYNTH_MUJOCO_FASTPATHS
  bool checked = false;           // the self-check has run (it runs once per process)
  bool simd_blas = false;         // the AVX linear algebra is engaged now
  bool convex_collision = false;  // the warm-started convex collision is engaged now
  /// Why a part is not engaged ("" when both are): not compiled in, DEXSYNTH_NO_FASTPATHS, switched
  /// off, or the self-check that failed.
  std::string reason;
  /// What the self-check saw: per replaced function (and "convex collision"), the calls from inside
  /// MuJoCo's mj_step that reached it (empty where that part's run did not take place).
  std::vector<std::pair<std::string, long>> check_calls;
  bool engaged() const { return simd_blas && convex_collision; }
};

/// The fast paths' state now (runs nothing).
MujocoFastPaths mujoco_fast_paths();

/// Switches both fast paths on (each only where the self-check, run on the first such call, passes for
/// it) or off, for the whole process: do not switch while other threads simulate. Either way the first
/// SimScene::build no longer decides. Returns the new state.
MujocoFastPaths set_mujoco_fast_paths(bool on);

/// What the first SimScene::build does (later calls do nothing): unless set_mujoco_fast_paths or the
/// switches of collision.h were called first, turns the fast paths on after the self-check, or leaves
/// them off where DEXSYNTH_NO_FASTPATHS is set and not "0".
void use_default_mujoco_fast_paths();

}  // namespace dexsynth
