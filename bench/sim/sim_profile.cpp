// Where a validation's time goes inside MuJoCo: stage timers (mjcb_time), collision calls per geom-type
// pair (counted and timed by wrapping MuJoCo's collision table), contacts and constraint rows per step.
//
// Run: sim_profile HAND.urdf OBJECT [GRASPS.h5] [--protocol paper|strict] [--max N] [--compare]
//                  [--dump FILE]
//   without GRASPS.h5: place_and_close at 8 seeded orientations, as sim_bench.
//   --compare [--repeat K]: validate every grasp with MuJoCo's own convex collision and BLAS and with
//     the faster ones (dexsynth/sim/collision.h), alternating, K times each; report every grasp whose
//     results differ in any bit, and the CPU time of each (least of the K runs per grasp).
//   --dump: every grasp's results, full precision, one line each (to compare builds with diff).

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "dexsynth/core/random.h"
#include "dexsynth/sim/closing.h"
#include "dexsynth/sim/collision.h"
#include "dexsynth/io/grasp_file.h"
#include "dexsynth/sim/validator.h"

// MuJoCo 2.2.2 exports its collision table (engine_collision_driver.h), not its type.
using CollisionFunction = int (*)(const mjModel*, const mjData*, mjContact*, int, int, mjtNum);
extern "C" CollisionFunction mjCOLLISIONFUNC[mjNGEOMTYPES][mjNGEOMTYPES];

namespace {

struct PairStats {
  long calls = 0, hits = 0, contacts = 0;
  double seconds = 0.0;
};
PairStats g_stats[mjNGEOMTYPES][mjNGEOMTYPES];
CollisionFunction g_original[mjNGEOMTYPES][mjNGEOMTYPES];

template <int A, int B>
int counted(const mjModel* m, const mjData* d, mjContact* con, int g1, int g2, mjtNum margin) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = g_original[A][B](m, d, con, g1, g2, margin);
  PairStats& s = g_stats[A][B];
  s.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ++s.calls;
  s.hits += n > 0;
  s.contacts += n;
  return n;
}

template <int A, int B>
void wrap_one() {
  g_original[A][B] = mjCOLLISIONFUNC[A][B];
  if (g_original[A][B]) mjCOLLISIONFUNC[A][B] = counted<A, B>;
}
template <int A, int... B>
void wrap_row(std::integer_sequence<int, B...>) {
  (wrap_one<A, B>(), ...);
}
template <int... A>
void wrap_all(std::integer_sequence<int, A...>) {
  (wrap_row<A>(std::make_integer_sequence<int, mjNGEOMTYPES>{}), ...);
}

double thread_seconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

mjtNum now_us() {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::string describe(const dexsynth::GraspResult& r) {
  std::string out;
  char buffer[64];
  auto add = [&](double v) {
    std::snprintf(buffer, sizeof buffer, " %.17g", v);
    out += buffer;
  };
  out += std::to_string(r.success) + " " + std::to_string(r.filter_success) + " '" + r.failure + "'";
  for (double v : r.displacement) add(v);
  for (double v : r.rotation) add(v);
  add(r.final_distance);
  add(r.grasp_penetration);
  add(r.initial_penetration);
  out += " " + std::to_string(r.contacts_after_closing) + " " + std::to_string(r.links_in_contact);
  for (Eigen::Index i = 0; i < r.q_final.size(); ++i) add(r.q_final[i]);
  for (const std::string& w : r.warnings) out += " " + w;
  return out;
}

const char* type_name(int t) {
  static const char* names[] = {"plane",     "hfield",   "sphere", "capsule",
                                "ellipsoid", "cylinder", "box",    "mesh"};
  return names[t];
}

}  // namespace

int main(int argc, char** argv) {
  using namespace dexsynth;
  if (argc < 3) {
    std::fprintf(stderr, "usage: sim_profile HAND.urdf OBJECT [GRASPS.h5] [--protocol P] [--max N]\n");
    return 2;
  }
  std::string grasps_path, protocol = "paper", dump;
  int max_grasps = 1 << 30;
  bool compare = false;
  int repeat = 1;
  for (int i = 3; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--compare"))
      compare = true;
    else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc)
      repeat = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--dump") && i + 1 < argc)
      dump = argv[++i];
    else if (!std::strcmp(argv[i], "--protocol") && i + 1 < argc)
      protocol = argv[++i];
    else if (!std::strcmp(argv[i], "--max") && i + 1 < argc)
      max_grasps = std::atoi(argv[++i]);
    else
      grasps_path = argv[i];
  }
  const HandModel hand = HandModel::from_urdf(argv[1]);
  const SimObject object = load_sim_object(argv[2]);
  const SimScene scene = SimScene::build(hand, object, Protocol::preset(protocol));
  const mjModel* m = scene.model();

  std::vector<Eigen::VectorXd> grasps;
  if (!grasps_path.empty()) {
    const GraspSet set = read_grasp_file(grasps_path);
    for (Eigen::Index i = 0; i < set.q.rows() && i < max_grasps; ++i)
      grasps.push_back(set.q.row(i).transpose());
  } else {
    Random random(2024);
    for (int g = 0; g < 8; ++g) {
      const Eigen::Vector3d angles(random.uniform(-3.1, 3.1), random.uniform(-1.5, 1.5),
                                   random.uniform(-3.1, 3.1));
      grasps.push_back(place_and_close(scene, hand.canonical_full_configuration(), angles));
    }
  }

  std::printf("model: nbody %d ngeom %d nv %d nmesh %d nmeshvert %d\n", m->nbody, m->ngeom, m->nv, m->nmesh,
              m->nmeshvert);
  int hand_geoms[mjNGEOMTYPES] = {}, object_geoms[mjNGEOMTYPES] = {};
  long hand_verts = 0, object_verts = 0;
  for (int g = 0; g < m->ngeom; ++g) {
    const int verts = m->geom_type[g] == mjGEOM_MESH ? m->mesh_vertnum[m->geom_dataid[g]] : 0;
    if (scene.is_object_geom(g))
      ++object_geoms[m->geom_type[g]], object_verts += verts;
    else
      ++hand_geoms[m->geom_type[g]], hand_verts += verts;
  }
  for (int t = 0; t < mjNGEOMTYPES; ++t)
    if (hand_geoms[t] || object_geoms[t])
      std::printf("  %-9s hand %3d object %3d\n", type_name(t), hand_geoms[t], object_geoms[t]);
  std::printf("  mesh vertices: hand %ld object %ld\n", hand_verts, object_verts);
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_type[g] != mjGEOM_MESH) continue;
    const int mesh = m->geom_dataid[g];
    const int graph = m->mesh_graphadr[mesh];
    std::printf("  geom %2d body %2d %s: %5d vertices, hull %5d vertices %5d faces, rbound %.4f\n", g,
                m->geom_bodyid[g], scene.is_object_geom(g) ? "object" : "hand  ", m->mesh_vertnum[mesh],
                graph >= 0 ? m->mesh_graph[graph] : -1, graph >= 0 ? m->mesh_graph[graph + 1] : -1,
                m->geom_rbound[g]);
  }

  if (compare) {
    // Alternating per grasp, `repeat` times each, the least thread CPU time of each kept: the machine
    // is shared, and a burst of load then slows one run, not one variant.
    SimData data(scene);
    int differ = 0, held[2] = {0, 0};
    double seconds[2] = {0, 0};
    for (size_t i = 0; i < grasps.size(); ++i) {
      std::string text[2];
      double best[2] = {1e30, 1e30};
      for (int k = 0; k < repeat; ++k)
        for (int on = 0; on < 2; ++on) {
          set_warm_started_convex_collision(on);
          set_simd_blas(on);
          const double t0 = thread_seconds();
          const GraspResult r = validate_grasp(scene, data, grasps[i]);
          best[on] = std::min(best[on], thread_seconds() - t0);
          const std::string t = describe(r);
          if (k == 0) {
            held[on] += r.success;
            text[on] = t;
          } else if (t != text[on]) {
            std::printf("grasp %zu: a repeated run differs\n", i);
            ++differ;
          }
        }
      seconds[0] += best[0];
      seconds[1] += best[1];
      if (text[0] != text[1]) {
        ++differ;
        std::printf("grasp %zu differs:\n  mujoco: %s\n  faster: %s\n", i, text[0].c_str(), text[1].c_str());
      }
    }
    std::printf(
        "compare %s: %zu grasps, %d differ; held %d (MuJoCo's own) %d (faster); CPU %.3f s vs %.3f s, "
        "%.2f vs %.2f validations/s (%.2fx)\n",
        protocol.c_str(), grasps.size(), differ, held[0], held[1], seconds[0], seconds[1],
        grasps.size() / seconds[0], grasps.size() / seconds[1], seconds[0] / seconds[1]);
    return differ ? 1 : 0;
  }
  if (!dump.empty()) {
    SimData data(scene);
    std::FILE* out = std::fopen(dump.c_str(), "w");
    for (const Eigen::VectorXd& q : grasps)
      std::fprintf(out, "%s\n", describe(validate_grasp(scene, data, q)).c_str());
    std::fclose(out);
    return 0;
  }

  wrap_all(std::make_integer_sequence<int, mjNGEOMTYPES>{});
  mjcb_time = now_us;

  SimData data(scene);
  double timers[mjNTIMER] = {};
  long steps = 0, ncon = 0, nefc = 0, solver_iterations = 0;
  int held = 0;
  const auto t0 = std::chrono::steady_clock::now();
  // Accumulate per step: validate_grasp resets the mjData per grasp, so sum the timers it leaves and
  // count steps from the timer counts.
  for (const Eigen::VectorXd& q : grasps) {
    const GraspResult r = validate_grasp(scene, data, q);
    held += r.success;
    mjData* d = data.get();
    for (int t = 0; t < mjNTIMER; ++t) timers[t] += d->timer[t].duration;
    steps += d->timer[mjTIMER_STEP].number;
    std::printf("grasp: success %d failure '%s' final %.6f steps %d ncon(last) %d nefc(last) %d\n", r.success,
                r.failure.c_str(), r.final_distance, d->timer[mjTIMER_STEP].number, d->ncon, d->nefc);
    ncon += d->ncon;
    nefc += d->nefc;
    solver_iterations += d->solver_iter;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("grasps %zu held %d wall %.3f s (%.2f validations/s), steps %ld, %.1f us/step\n", grasps.size(),
              held, wall, grasps.size() / wall, steps, 1e6 * wall / steps);
  const char* names[mjNTIMER] = {"step",      "forward", "inverse",    "position",   "velocity",
                                 "actuation", "accel",   "constraint", "kinematics", "inertia",
                                 "collision", "make",    "project"};
  for (int t = 0; t < mjNTIMER; ++t)
    std::printf("  %-11s %8.1f us/step %5.1f %%\n", names[t], timers[t] / steps,
                100.0 * timers[t] / timers[mjTIMER_STEP]);
  std::printf("collision calls per step (type pair: calls, with contacts, contacts, us per call):\n");
  for (int a = 0; a < mjNGEOMTYPES; ++a)
    for (int b = 0; b < mjNGEOMTYPES; ++b) {
      const PairStats& s = g_stats[a][b];
      if (!s.calls) continue;
      std::printf("  %-8s %-8s %8.2f %8.2f %8.2f %8.2f us  (%.1f us/step)\n", type_name(a), type_name(b),
                  double(s.calls) / steps, double(s.hits) / steps, double(s.contacts) / steps,
                  1e6 * s.seconds / s.calls, 1e6 * s.seconds / steps);
    }
  return 0;
}
