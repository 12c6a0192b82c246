#include "dexsynth/sim/fast_paths.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "dexsynth/sim/collision.h"

#if DEXSYNTH_MUJOCO_FASTPATHS
#include "fast_paths_internal.h"
#endif

namespace dexsynth {
namespace {

std::mutex g_mutex;
bool g_decided = false;  // set_* or the first SimScene::build has decided
std::string g_off_why;   // why parts that passed the self-check are off

// The self-check's verdict per part ("" where it passed).
struct Check {
  bool ran = false;
  std::string blas_why, collision_why;
  std::vector<std::pair<std::string, long>> calls;
};
Check g_check;

#if DEXSYNTH_MUJOCO_FASTPATHS
using internal::Engage;

// Two convex meshes (a cube with a roof: 9 hull vertices, flat faces whose support queries tie) dropped
// on a box and on each other: box-mesh and mesh-mesh collisions, with the protocols' solver settings
// (Newton, dense, elliptic cones with condim 4, noslip), so that mj_step calls every replaced function.
constexpr const char* kCheckScene = R"(<mujoco model="dexsynth_fast_path_check">
  <option timestep="0.004" cone="elliptic" impratio="10" noslip_iterations="2" solver="Newton"
          jacobian="dense" iterations="50" tolerance="1e-10"/>
  <size nconmax="100" njmax="400"/>
  <asset>
    <mesh name="hull" vertex="-.02 -.02 -.02  .02 -.02 -.02  -.02 .02 -.02  .02 .02 -.02
                              -.02 -.02 .02  .02 -.02 .02  -.02 .02 .02  .02 .02 .02  .005 .003 .035"/>
  </asset>
  <worldbody>
    <geom name="table" type="box" size=".2 .2 .02" pos="0 0 -.02" condim="4" friction="1 .02 .001"/>
    <body pos="0 0 .03" euler="10 20 30">
      <freejoint/>
      <geom type="mesh" mesh="hull" condim="4" friction="1 .02 .001" density="500"/>
    </body>
    <body pos=".012 .006 .1" euler="30 10 20">
      <freejoint/>
      <geom type="mesh" mesh="hull" condim="4" friction="1 .02 .001" density="500"/>
    </body>
  </worldbody>
</mujoco>
)";
constexpr int kCheckSteps = 150;  // 0.6 s: both fall, touch and settle

// MuJoCo's handlers during the check: errors throw, warnings are failures too.
void check_error(const char* message) { throw std::runtime_error(std::string("MuJoCo: ") + message); }
void check_warning(const char* message) {
  throw std::runtime_error(std::string("MuJoCo warned: ") + message);
}

mjModel* compile_check_scene() {
  auto vfs = std::make_unique<mjVFS>();  // megabytes: not on the stack
  mj_defaultVFS(vfs.get());
  const char* name = "dexsynth_fast_path_check.xml";
  const int size = static_cast<int>(std::strlen(kCheckScene));
  if (mj_makeEmptyFileVFS(vfs.get(), name, size) != 0)
    throw std::runtime_error("MuJoCo VFS: cannot make a file");
  std::memcpy(vfs->filedata[vfs->nfile - 1], kCheckScene, size);
  char error[1024] = "";
  mjModel* m = mj_loadXML(name, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (!m) throw std::runtime_error(std::string("the check's scene did not compile: ") + error);
  return m;
}

// qpos, qvel and the contact count after every step, as bits.
std::vector<mjtNum> simulate(const mjModel* m, int& contacts) {
  mjData* d = mj_makeData(m);
  std::vector<mjtNum> trajectory;
  trajectory.reserve(static_cast<size_t>(kCheckSteps) * (m->nq + m->nv + 1));
  for (int step = 0; step < kCheckSteps; ++step) {
    mj_step(m, d);
    trajectory.insert(trajectory.end(), d->qpos, d->qpos + m->nq);
    trajectory.insert(trajectory.end(), d->qvel, d->qvel + m->nv);
    trajectory.push_back(d->ncon);
    contacts += d->ncon;
  }
  mj_deleteData(d);
  return trajectory;
}

bool same_bits(const std::vector<mjtNum>& a, const std::vector<mjtNum>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(mjtNum)) == 0;
}

// Steps the check's scene with MuJoCo's own code, then with each part on alone (counting the calls that
// reach it) and with both, leaving both off. Fills the parts' verdicts.
void run_check(Check& check, mjModel* m) {
  int contacts = 0;
  internal::engage_simd_blas(Engage::kOff);
  internal::engage_convex_collision(Engage::kOff);
  const std::vector<mjtNum> own = simulate(m, contacts);
  if (contacts == 0) throw std::runtime_error("the check's scene made no contacts");
  const std::string steps = " in " + std::to_string(kCheckSteps) + " steps of the check's scene";

  if (check.blas_why.empty()) {
    internal::engage_simd_blas(Engage::kCounting);
    const std::vector<mjtNum> fast = simulate(m, contacts);
    const std::array<long, internal::kBlasFunctions> calls = internal::simd_blas_calls();
    internal::engage_simd_blas(Engage::kOff);
    for (int f = 0; f < internal::kBlasFunctions; ++f)
      check.calls.emplace_back(internal::kBlasNames[f], calls[f]);
    for (int f = 0; f < internal::kBlasFunctions && check.blas_why.empty(); ++f)
      if (calls[f] == 0)
        check.blas_why = std::string("MuJoCo's mj_step never reached dexsynth's ") + internal::kBlasNames[f] +
                         steps + " (MuJoCo binds its calls internally: -Bsymbolic, LTO or a static build?)";
    if (check.blas_why.empty() && !same_bits(own, fast))
      check.blas_why = "the AVX linear algebra changed qpos/qvel bits" + steps;
  }
  if (check.collision_why.empty()) {
    if (!internal::engage_convex_collision(Engage::kCounting)) {
      check.collision_why = "MuJoCo's collision table does not hold one function for box-mesh and mesh-mesh";
    } else {
      const std::vector<mjtNum> fast = simulate(m, contacts);
      const long calls = internal::convex_collision_calls();
      internal::engage_convex_collision(Engage::kOff);
      check.calls.emplace_back("convex collision", calls);
      if (calls == 0)
        check.collision_why =
            "MuJoCo's collision driver never called the replacement written into "
            "mjCOLLISIONFUNC" +
            steps;
      else if (!same_bits(own, fast))
        check.collision_why = "the warm-started convex collision changed qpos/qvel bits" + steps;
    }
  }
  if (check.blas_why.empty() && check.collision_why.empty()) {
    internal::engage_simd_blas(Engage::kOn);
    internal::engage_convex_collision(Engage::kOn);
    const std::vector<mjtNum> fast = simulate(m, contacts);
    internal::engage_simd_blas(Engage::kOff);
    internal::engage_convex_collision(Engage::kOff);
    if (!same_bits(own, fast))
      check.blas_why = check.collision_why = "both together changed qpos/qvel bits" + steps;
  }
}
#endif

std::string part_why(bool engaged, const std::string& check_why) {
  if (engaged) return "";
  if (!check_why.empty()) return check_why;
  return g_off_why.empty() ? "not switched on yet" : g_off_why;
}

MujocoFastPaths state_locked() {
  MujocoFastPaths state;
#if DEXSYNTH_MUJOCO_FASTPATHS
  state.compiled_in = true;
  state.checked = g_check.ran;
  state.check_calls = g_check.calls;
  state.simd_blas = internal::simd_blas_engaged();
  state.convex_collision = internal::convex_collision_engaged();
  const std::string blas = part_why(state.simd_blas, g_check.blas_why),
                    collision = part_why(state.convex_collision, g_check.collision_why);
  if (blas == collision)
    state.reason = blas;
  else if (blas.empty())
    state.reason = "convex collision: " + collision;
  else if (collision.empty())
    state.reason = "linear algebra: " + blas;
  else
    state.reason = "linear algebra: " + blas + "; convex collision: " + collision;
#else
  state.reason = "built with DEXSYNTH_MUJOCO_FASTPATHS=OFF";
#endif
  return state;
}

// Runs the self-check once; one line on stderr where a part failed it.
void ensure_checked_locked() {
  if (g_check.ran) return;
  g_check.ran = true;
#if DEXSYNTH_MUJOCO_FASTPATHS
  Check& check = g_check;
  if (mj_version() != 222 || mjVERSION_HEADER != 222) {
    check.blas_why = check.collision_why = "MuJoCo " + std::to_string(mj_version()) + " (headers " +
                                           std::to_string(mjVERSION_HEADER) +
                                           ") is not the 2.2.2 they reproduce";
  } else {
    if (!internal::cpu_has_avx())
      check.blas_why = "the CPU has no AVX";
    else if (const char* missing = internal::missing_library_function())
      check.blas_why = std::string("dlsym(RTLD_NEXT) finds no ") + missing + " after libdexsynth_sim.so";
    void (*const old_error)(const char*) = mju_user_error;
    void (*const old_warning)(const char*) = mju_user_warning;
    mju_user_error = check_error;
    mju_user_warning = check_warning;
    mjModel* m = nullptr;
    try {
      m = compile_check_scene();
      run_check(check, m);
    } catch (const std::exception& e) {
      internal::engage_simd_blas(Engage::kOff);
      internal::engage_convex_collision(Engage::kOff);
      check.blas_why = check.collision_why = std::string("the self-check failed: ") + e.what();
    }
    if (m) mj_deleteModel(m);
    mju_user_error = old_error;
    mju_user_warning = old_warning;
  }
  if (!check.blas_why.empty() || !check.collision_why.empty()) {
    // part_why of a part that passed is "" while both are off here: report only the failures.
    std::string line;
    if (check.blas_why == check.collision_why)
      line = check.blas_why;
    else if (check.blas_why.empty())
      line = "convex collision: " + check.collision_why;
    else if (check.collision_why.empty())
      line = "linear algebra: " + check.blas_why;
    else
      line = "linear algebra: " + check.blas_why + "; convex collision: " + check.collision_why;
    std::fprintf(stderr, "dexsynth: MuJoCo fast paths left off (MuJoCo's own code runs): %s\n", line.c_str());
  }
#endif
}

bool engage_blas_locked(bool on) {
#if DEXSYNTH_MUJOCO_FASTPATHS
  if (!on) return internal::engage_simd_blas(Engage::kOff);
  ensure_checked_locked();
  return g_check.blas_why.empty() && internal::engage_simd_blas(Engage::kOn);
#else
  (void)on;
  return false;
#endif
}

bool engage_collision_locked(bool on) {
#if DEXSYNTH_MUJOCO_FASTPATHS
  if (!on) return internal::engage_convex_collision(Engage::kOff);
  ensure_checked_locked();
  return g_check.collision_why.empty() && internal::engage_convex_collision(Engage::kOn);
#else
  (void)on;
  return false;
#endif
}

constexpr const char* kSwitchedOff = "switched off (set_mujoco_fast_paths(false) or --no-fastpaths)";

}  // namespace

MujocoFastPaths mujoco_fast_paths() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return state_locked();
}

MujocoFastPaths set_mujoco_fast_paths(bool on) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_decided = true;
  if (!on) g_off_why = kSwitchedOff;
  engage_blas_locked(on);
  engage_collision_locked(on);
  return state_locked();
}

void use_default_mujoco_fast_paths() {
  std::lock_guard<std::mutex> lock(g_mutex);
  if (g_decided) return;
  g_decided = true;
  const char* no_fast_paths = std::getenv("DEXSYNTH_NO_FASTPATHS");
  const bool on = !no_fast_paths || !*no_fast_paths || std::strcmp(no_fast_paths, "0") == 0;
  if (!on) g_off_why = std::string("DEXSYNTH_NO_FASTPATHS=") + no_fast_paths;
  engage_blas_locked(on);
  engage_collision_locked(on);
}

bool set_simd_blas(bool on) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_decided = true;
  if (!on) g_off_why = kSwitchedOff;
  return engage_blas_locked(on);
}

bool simd_blas() { return mujoco_fast_paths().simd_blas; }

bool set_warm_started_convex_collision(bool on) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_decided = true;
  if (!on) g_off_why = kSwitchedOff;
  return engage_collision_locked(on);
}

bool warm_started_convex_collision() { return mujoco_fast_paths().convex_collision; }

#if !DEXSYNTH_MUJOCO_FASTPATHS
// Not compiled in: nothing replaces MuJoCo's functions, so they are the library's.
void forget_collision_memory() {}
void library_mju_addToScl(mjtNum* res, const mjtNum* vec, mjtNum scl, int n) {
  mju_addToScl(res, vec, scl, n);
}
mjtNum library_mju_dot(const mjtNum* vec1, const mjtNum* vec2, int n) { return mju_dot(vec1, vec2, n); }
void library_mj_solveM2(const mjModel* m, mjData* d, mjtNum* x, const mjtNum* y, int n) {
  mj_solveM2(m, d, x, y, n);
}
void library_mju_sqrMatTD(mjtNum* res, const mjtNum* mat, const mjtNum* diag, int nr, int nc) {
  mju_sqrMatTD(res, mat, diag, nr, nc);
}
void library_mju_mulMatVec(mjtNum* res, const mjtNum* mat, const mjtNum* vec, int nr, int nc) {
  mju_mulMatVec(res, mat, vec, nr, nc);
}
void library_mju_mulMatTVec(mjtNum* res, const mjtNum* mat, const mjtNum* vec, int nr, int nc) {
  mju_mulMatTVec(res, mat, vec, nr, nc);
}
int library_mju_cholFactor(mjtNum* mat, int n, mjtNum mindiag) { return mju_cholFactor(mat, n, mindiag); }
void library_mju_cholSolve(mjtNum* res, const mjtNum* mat, const mjtNum* vec, int n) {
  mju_cholSolve(res, mat, vec, n);
}
#endif

}  // namespace dexsynth
