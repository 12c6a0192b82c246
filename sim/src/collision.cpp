// Compiled only with DEXSYNTH_MUJOCO_FASTPATHS: its mj_deleteModel takes MuJoCo's place by merely being
// linked, and the collision-table replacement is MuJoCo 2.2.2's code. fast_paths.cpp engages it after
// its self-check.
#include "dexsynth/sim/collision.h"

#include <dlfcn.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <mutex>
#include <tuple>
#include <unordered_map>
#include <utility>
#include <vector>

#include <ccd/ccd.h>
#include <ccd/vec3.h>
#include <mujoco/mujoco.h>

#include "fast_paths_internal.h"

// MuJoCo 2.2.2 exports its collision table (engine_collision_driver.h) but not its type.
using CollisionFunction = int (*)(const mjModel*, const mjData*, mjContact*, int, int, mjtNum);
extern "C" CollisionFunction mjCOLLISIONFUNC[mjNGEOMTYPES][mjNGEOMTYPES];

namespace dexsynth {
namespace {

// Support queries remembered per geom pair and side; MPR asks a few dozen at most.
constexpr int kRemembered = 96;
// Calls for which a query that tied climbs from hull vertex 0 directly.
constexpr std::uint8_t kColdCalls = 8;

struct PairMemory {
  std::array<std::array<std::int32_t, kRemembered>, 2> start{};
  std::array<std::array<std::uint8_t, kRemembered>, 2> cold{};  // calls left to climb from 0 directly
  // Per query, the proof that its end is the maximum: the local direction it was climbed for and by how
  // much that vertex beat each of its neighbours there (0: no proof).
  std::array<std::array<std::array<mjtNum, 4>, kRemembered>, 2> proof{};
  std::array<int, 2> count{0, 0};
  // The separating axis found at the last call (world frame), and where its support climbs ended.
  std::array<mjtNum, 3> axis{0, 0, 0};
  bool has_axis = false;
  std::array<int, 2> axis_start{0, 0};
};

// Models deleted so far (forget_collision_memory, called by SimScene and by mj_deleteModel below): a
// proof is about a model's meshes, and a new model can be allocated where a deleted one was.
std::atomic<std::uint64_t> g_deleted_models{0};

// What identifies a model to the memories below: its address, the deletions so far, and (should a model
// be deleted past both, by MuJoCo's own mj_deleteModel where the link order puts MuJoCo first) the sizes
// of its buffer and of its mesh data.
struct ModelKey {
  const mjModel* model = nullptr;
  std::uint64_t deleted_models = 0;
  int nbuffer = 0, nmeshvert = 0, nmeshgraph = 0;
  static ModelKey of(const mjModel* m) {
    return {m, g_deleted_models.load(std::memory_order_acquire), m->nbuffer, m->nmeshvert, m->nmeshgraph};
  }
  bool operator==(const ModelKey&) const = default;
};

// Per thread: one scene's mjData at a time (validate_batch keeps one per thread), forgotten when any
// model is deleted.
struct Memory {
  ModelKey model;
  const mjData* data = nullptr;
  std::unordered_map<std::uint64_t, PairMemory> pairs;
};
thread_local Memory t_memory;

// One mesh's hull graph (mesh_graph) laid out for the climb: each vertex's neighbours with their
// coordinates inline, in the graph's order, so that a climb reads them in sequence.
struct HullGraph {
  struct Neighbour {
    float x, y, z;
    std::int32_t id;  // local id
  };
  std::vector<std::int32_t> first;  // numvert + 1: where each vertex's neighbours begin in `next`
  std::vector<Neighbour> next;
  std::vector<Neighbour> vertex;  // per local id: its coordinates (and its own id)
  const int* global = nullptr;    // mesh_graph's local -> global vertex ids
};

// Per thread, per model: forgotten when another model is used or any model is deleted.
struct HullMemory {
  ModelKey model;
  std::vector<std::unique_ptr<HullGraph>> meshes;
};
thread_local HullMemory t_hulls;

// The climb layout of mesh `mesh` (which has a hull graph).
const HullGraph& hull_graph(const mjModel* m, int mesh) {
  HullMemory& memory = t_hulls;
  const ModelKey key = ModelKey::of(m);
  if (!(memory.model == key)) {
    memory.model = key;
    memory.meshes.clear();
    memory.meshes.resize(m->nmesh);
  }
  std::unique_ptr<HullGraph>& hull = memory.meshes[mesh];
  if (hull) return *hull;
  hull = std::make_unique<HullGraph>();
  const float* vert = m->mesh_vert + 3 * m->mesh_vertadr[mesh];
  const int graph = m->mesh_graphadr[mesh];
  const int numvert = m->mesh_graph[graph];
  const int* vert_edgeadr = m->mesh_graph + graph + 2;
  const int* vert_globalid = m->mesh_graph + graph + 2 + numvert;
  const int* edge_localid = m->mesh_graph + graph + 2 + 2 * numvert;
  auto entry = [&](int local) {
    const float* v = vert + 3 * vert_globalid[local];
    return HullGraph::Neighbour{v[0], v[1], v[2], local};
  };
  hull->global = vert_globalid;
  hull->first.reserve(numvert + 1);
  for (int local = 0; local < numvert; ++local) {
    hull->first.push_back(static_cast<std::int32_t>(hull->next.size()));
    hull->vertex.push_back(entry(local));
    for (int i = vert_edgeadr[local], id; (id = edge_localid[i]) >= 0; ++i) hull->next.push_back(entry(id));
  }
  hull->first.push_back(static_cast<std::int32_t>(hull->next.size()));
  return *hull;
}

// One side of a query: what MuJoCo's mjtCCD holds, plus where its climbs start and end.
struct Object {
  const mjModel* m;
  const mjData* d;
  int geom;
  mjtNum margin;
  std::int32_t* start;  // kRemembered entries: the end of each query at the previous call
  std::uint8_t* cold;   // kRemembered entries: calls left for which that query climbs from 0 directly
  std::array<mjtNum, 4>* proof;  // kRemembered entries: see PairMemory::proof
  int remembered;                // how many of them are valid
  const HullGraph* hull;         // the geom's mesh's hull graph, for the climb; null if none
  int query = 0;                 // queries answered in this call
  int last = 0;                  // the previous query's end, local id
};

struct Climb {
  int end;               // local id
  mjtNum top;            // dir . the end
  mjtNum neighbour_top;  // the largest value among the end's neighbours
};

// MuJoCo's climb over a hull graph: greedy over each neighbourhood (that of the vertex the pass started
// at, in the graph's order), strict improvement only, from local vertex `start` along dir (mesh frame).
// The last pass changed nothing, so its largest value is the end's neighbours' (for the tie test).
Climb climb(const HullGraph& hull, const mjtNum dir[3], int start) {
  auto dot_of = [&](const HullGraph::Neighbour& v) {
    return dir[0] * (mjtNum)v.x + dir[1] * (mjtNum)v.y + dir[2] * (mjtNum)v.z;
  };
  Climb c{start, dot_of(hull.vertex[start]), -mjMAXVAL};
  bool change = true;
  while (change) {
    change = false;
    c.neighbour_top = -mjMAXVAL;
    const HullGraph::Neighbour* end = hull.next.data() + hull.first[c.end + 1];
    for (const HullGraph::Neighbour* e = hull.next.data() + hull.first[c.end]; e != end; ++e) {
      const mjtNum dot = dot_of(*e);
      c.neighbour_top = std::max(c.neighbour_top, dot);
      if (dot > c.top) c.top = dot, c.end = e->id, change = true;
    }
  }
  return c;
}

// MuJoCo 2.2.2's mju_rotVecMat, mju_rotVecMatT, mju_dot3 and mju_sign: the same products summed in
// the same order, so the same bits (the build contracts nothing into fused multiply-adds). Inlined: the
// library's are a call through its PLT each, several per support query.
inline void rotate(mjtNum res[3], const mjtNum vec[3], const mjtNum mat[9]) {
  res[0] = mat[0] * vec[0] + mat[1] * vec[1] + mat[2] * vec[2];
  res[1] = mat[3] * vec[0] + mat[4] * vec[1] + mat[5] * vec[2];
  res[2] = mat[6] * vec[0] + mat[7] * vec[1] + mat[8] * vec[2];
}
inline void rotate_transposed(mjtNum res[3], const mjtNum vec[3], const mjtNum mat[9]) {
  res[0] = mat[0] * vec[0] + mat[3] * vec[1] + mat[6] * vec[2];
  res[1] = mat[1] * vec[0] + mat[4] * vec[1] + mat[7] * vec[2];
  res[2] = mat[2] * vec[0] + mat[5] * vec[1] + mat[8] * vec[2];
}
inline mjtNum dot3(const mjtNum a[3], const mjtNum b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline mjtNum sign_of(mjtNum x) { return x < 0 ? -1.0 : x > 0 ? 1.0 : 0.0; }

// mjccd_center of 2.2.2: the geom's position.
void center(const void* obj, ccd_vec3_t* c) {
  const Object* o = static_cast<const Object*>(obj);
  const mjtNum* p = o->d->geom_xpos + 3 * o->geom;
  c->v[0] = p[0], c->v[1] = p[1], c->v[2] = p[2];
}

// mjccd_support of 2.2.2 for boxes and meshes, the same arithmetic in the same order. For a mesh the
// greedy climb over the hull graph is MuJoCo's, from a remembered start instead of hull vertex 0.
void support(const void* obj, const ccd_vec3_t* direction, ccd_vec3_t* out) {
  Object* o = const_cast<Object*>(static_cast<const Object*>(obj));
  const mjModel* m = o->m;
  const mjData* d = o->d;
  const int g = o->geom;
  const mjtNum* size = m->geom_size + 3 * g;
  mjtNum dir[3], res[3];
  rotate_transposed(dir, direction->v, d->geom_xmat + 9 * g);
  if (m->geom_type[g] == mjGEOM_BOX) {
    for (int i = 0; i < 3; ++i) res[i] = sign_of(dir[i]) * size[i];
  } else {
    const int mesh = m->geom_dataid[g];
    const float* vert = m->mesh_vert + 3 * m->mesh_vertadr[mesh];
    const int graph = m->mesh_graphadr[mesh];
    int best = -1;
    if (graph < 0) {
      // No hull graph: MuJoCo's exhaustive search, unchanged.
      mjtNum top = -1E+10;
      for (int i = 0; i < m->mesh_vertnum[mesh]; ++i) {
        const mjtNum dot = dir[0] * (mjtNum)vert[3 * i] + dir[1] * (mjtNum)vert[3 * i + 1] +
                           dir[2] * (mjtNum)vert[3 * i + 2];
        if (dot > top) top = dot, best = i;
      }
    } else {
      const HullGraph& hull = *o->hull;
      const int numvert = static_cast<int>(hull.vertex.size());
      const int* vert_globalid = hull.global;
      const bool indexed = o->query < kRemembered;
      int start = o->query < o->remembered ? o->start[o->query] : o->last;
      if (start < 0 || start >= numvert) start = 0;
      // A query that tied recently climbs from 0 directly for a few calls (ties recur where a face
      // touches), so that ties cost MuJoCo's one climb, not two.
      if (indexed && o->cold[o->query] > 0) --o->cold[o->query], start = 0;
      // The remembered end beat each neighbour by `gap` along the direction d0 it was climbed for; along
      // dir, a neighbour w gains at most |dir - d0| |w - end| <= |dir - d0| 2 rbound on it. Still ahead
      // by more than the tie tolerance and rounding, the climb from it would stop there at once: skip it.
      // (1-norms bound the 2-norms from above, without square roots.)
      const mjtNum rbound = m->geom_rbound[g];
      if (start != 0 && o->query < o->remembered) {
        const std::array<mjtNum, 4>& proof = o->proof[o->query];
        const mjtNum drift =
            std::abs(dir[0] - proof[0]) + std::abs(dir[1] - proof[1]) + std::abs(dir[2] - proof[2]);
        const mjtNum norm = std::abs(dir[0]) + std::abs(dir[1]) + std::abs(dir[2]);
        if (proof[3] > rbound * (2 * drift + 1.01e-6 * norm + 1e-12 * (2 * norm + drift))) {
          ++o->query;
          o->last = start;
          best = vert_globalid[start];
          for (int i = 0; i < 3; ++i) res[i] = (mjtNum)vert[3 * best + i] + dir[i] * o->margin / 2;
          rotate(out->v, res, d->geom_xmat + 9 * g);
          const mjtNum* p = d->geom_xpos + 3 * g;
          for (int i = 0; i < 3; ++i) out->v[i] += p[i];
          return;
        }
      }
      Climb c = climb(hull, dir, start);
      if (start != 0) {
        const mjtNum tolerance = 1e-6 * rbound * std::sqrt(dot3(dir, dir));
        // The maximum is the same from any start unless vertices tie: MPR asks for the support along
        // normals of faces it built from earlier support points, so whole faces often tie exactly and
        // the climb's start decides which vertex wins. A neighbour within a tolerance far above rounding
        // of the end means a possible tie: then climb from hull vertex 0 as MuJoCo does.
        if (c.neighbour_top >= c.top - tolerance) {
          c = climb(hull, dir, 0);
          if (indexed) o->cold[o->query] = kColdCalls;
        }
      }
      if (indexed) {
        o->start[o->query] = c.end;
        o->proof[o->query] = {dir[0], dir[1], dir[2], c.top - c.neighbour_top};
      }
      o->last = c.end;
      best = vert_globalid[c.end];
    }
    if (best < 0) {
      mju_zero3(res);  // MuJoCo warns and does the same; cannot happen for a mesh with vertices
    } else {
      for (int i = 0; i < 3; ++i) res[i] = (mjtNum)vert[3 * best + i];
    }
  }
  ++o->query;
  for (int i = 0; i < 3; ++i) res[i] += dir[i] * o->margin / 2;
  rotate(out->v, res, d->geom_xmat + 9 * g);
  const mjtNum* p = d->geom_xpos + 3 * g;
  for (int i = 0; i < 3; ++i) out->v[i] += p[i];
}

// max over geom g of n . x (n in world), for a box or a convex mesh (`hull`: its hull graph, or null);
// `start` is where a mesh's climb begins and is left where it ended. A mesh's greedy climb can stop short
// of the maximum by float rounding of its vertices (measured: 1.3e-9 m at a 5 cm hull), far below the
// test's tolerance.
mjtNum support_value(const mjModel* m, const mjData* d, int g, const HullGraph* hull, const mjtNum n[3],
                     int& start) {
  mjtNum local[3];
  rotate_transposed(local, n, d->geom_xmat + 9 * g);
  const mjtNum* size = m->geom_size + 3 * g;
  mjtNum top;
  if (m->geom_type[g] == mjGEOM_BOX) {
    top = std::abs(local[0]) * size[0] + std::abs(local[1]) * size[1] + std::abs(local[2]) * size[2];
  } else if (hull) {
    if (start < 0 || start >= static_cast<int>(hull->vertex.size())) start = 0;
    const Climb c = climb(*hull, local, start);
    start = c.end;
    top = c.top;
  } else {
    const int mesh = m->geom_dataid[g];
    const float* vert = m->mesh_vert + 3 * m->mesh_vertadr[mesh];
    top = -mjMAXVAL;
    for (int i = 0; i < m->mesh_vertnum[mesh]; ++i)
      top = std::max(top, local[0] * vert[3 * i] + local[1] * vert[3 * i + 1] + local[2] * vert[3 * i + 2]);
  }
  return dot3(n, d->geom_xpos + 3 * g) + top;
}

// True when a plane normal to one of a few axes (the pair's last separating axis, the line between the
// geoms' centres, a box's face normals) separates the two geoms by more than `margin` plus a tolerance
// far above rounding: then MPR, which reports penetration only, finds none either, and is skipped.
bool separated(const mjModel* m, const mjData* d, int g1, int g2, const HullGraph* hull1,
               const HullGraph* hull2, mjtNum margin, PairMemory& pair) {
  const mjtNum tolerance = 1e-5 * (m->geom_rbound[g1] + m->geom_rbound[g2]);
  auto gap = [&](const mjtNum n[3]) {
    const mjtNum minus[3] = {-n[0], -n[1], -n[2]};
    return -support_value(m, d, g2, hull2, minus, pair.axis_start[1]) -
           support_value(m, d, g1, hull1, n, pair.axis_start[0]);
  };
  auto try_axis = [&](const mjtNum n[3]) {
    if (gap(n) <= margin + tolerance) return false;
    mju_copy3(pair.axis.data(), n);
    pair.has_axis = true;
    return true;
  };
  if (pair.has_axis && try_axis(pair.axis.data())) return true;
  pair.has_axis = false;
  mjtNum n[3];
  mju_sub3(n, d->geom_xpos + 3 * g2, d->geom_xpos + 3 * g1);
  if (mju_normalize3(n) < mjMINVAL) return false;
  if (try_axis(n)) return true;
  const mjtNum centre[3] = {n[0], n[1], n[2]};
  for (int side = 0; side < 2; ++side) {
    const int g = side == 0 ? g1 : g2;
    if (m->geom_type[g] != mjGEOM_BOX) continue;
    const mjtNum* R = d->geom_xmat + 9 * g;
    for (int k = 0; k < 3; ++k) {
      const mjtNum axis[3] = {R[k], R[3 + k], R[6 + k]};
      const mjtNum sign = dot3(axis, centre) >= 0 ? 1.0 : -1.0;
      const mjtNum a[3] = {sign * axis[0], sign * axis[1], sign * axis[2]};
      if (try_axis(a)) return true;
    }
  }
  return false;
}

CollisionFunction g_mujoco_convex = nullptr;  // MuJoCo's mjc_Convex, as found in its table
bool g_installed = false;
std::mutex g_mutex;
// The self-check's count of calls that reach `convex` from MuJoCo's collision driver.
std::atomic<bool> g_counting{false};
std::atomic<long> g_calls{0};

// mjc_Convex of 2.2.2 (single MPR contact; multi-CCD goes to MuJoCo's own): mjc_fixNormal, which
// follows it there, changes nothing for boxes and meshes.
int convex(const mjModel* m, const mjData* d, mjContact* con, int g1, int g2, mjtNum margin) {
  if (g_counting.load(std::memory_order_relaxed)) g_calls.fetch_add(1, std::memory_order_relaxed);
  if (m->opt.enableflags & mjENBL_MULTICCD) return g_mujoco_convex(m, d, con, g1, g2, margin);
  Memory& memory = t_memory;
  const ModelKey key = ModelKey::of(m);
  if (!(memory.model == key) || memory.data != d) {
    memory.model = key;
    memory.data = d;
    memory.pairs.clear();
  }
  PairMemory& pair = memory.pairs[(static_cast<std::uint64_t>(g1) << 32) | static_cast<std::uint32_t>(g2)];
  auto hull_of = [&](int g) -> const HullGraph* {
    if (m->geom_type[g] != mjGEOM_MESH || m->mesh_graphadr[m->geom_dataid[g]] < 0) return nullptr;
    return &hull_graph(m, m->geom_dataid[g]);
  };
  const HullGraph *hull1 = hull_of(g1), *hull2 = hull_of(g2);
  if (separated(m, d, g1, g2, hull1, hull2, margin, pair)) return 0;
  // Side k of the pair's memory for geom g.
  auto side = [&](int k, int g, const HullGraph* hull) {
    return Object{
        m,   d, g, margin, pair.start[k].data(), pair.cold[k].data(), pair.proof[k].data(), pair.count[k],
        hull};
  };
  Object obj1 = side(0, g1, hull1), obj2 = side(1, g2, hull2);

  ccd_t ccd;
  CCD_INIT(&ccd);
  ccd.first_dir = ccdFirstDirDefault;
  ccd.center1 = center;
  ccd.center2 = center;
  ccd.support1 = support;
  ccd.support2 = support;
  ccd.max_iterations = m->opt.mpr_iterations;
  ccd.mpr_tolerance = m->opt.mpr_tolerance;

  ccd_vec3_t dir, pos;
  ccd_real_t depth;
  const int hit = ccdMPRPenetration(&obj1, &obj2, &ccd, &depth, &dir, &pos);
  pair.count[0] = std::min(obj1.query, kRemembered);
  pair.count[1] = std::min(obj2.query, kRemembered);
  if (hit != 0 || ccdVec3Eq(&dir, ccd_vec3_origin)) return 0;
  con->dist = margin - depth;
  mju_copy3(con->frame, dir.v);
  mju_copy3(con->pos, pos.v);
  mju_zero3(con->frame + 3);
  return 1;
}

}  // namespace

namespace internal {

bool engage_convex_collision(Engage mode) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_calls = 0;
  g_counting = mode == Engage::kCounting;
  if ((mode != Engage::kOff) == g_installed) return g_installed;
  if (mode != Engage::kOff) {
    CollisionFunction box_mesh = mjCOLLISIONFUNC[mjGEOM_BOX][mjGEOM_MESH];
    if (mj_version() != 222 || !box_mesh || box_mesh != mjCOLLISIONFUNC[mjGEOM_MESH][mjGEOM_MESH]) {
      g_counting = false;
      return false;
    }
    g_mujoco_convex = box_mesh;
    mjCOLLISIONFUNC[mjGEOM_BOX][mjGEOM_MESH] = convex;
    mjCOLLISIONFUNC[mjGEOM_MESH][mjGEOM_MESH] = convex;
    g_installed = true;
  } else {
    mjCOLLISIONFUNC[mjGEOM_BOX][mjGEOM_MESH] = g_mujoco_convex;
    mjCOLLISIONFUNC[mjGEOM_MESH][mjGEOM_MESH] = g_mujoco_convex;
    g_installed = false;
  }
  return g_installed;
}

bool convex_collision_engaged() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_installed;
}

long convex_collision_calls() { return g_calls.load(std::memory_order_relaxed); }

}  // namespace internal

void forget_collision_memory() { g_deleted_models.fetch_add(1, std::memory_order_release); }

}  // namespace dexsynth

// Takes the place of MuJoCo's (as blas.cpp's functions do, where the link order puts this library first)
// to count deletions of models made by anyone, then calls it.
extern "C" void mj_deleteModel(mjModel* m) {
  using DeleteModel = void (*)(mjModel*);
  static const DeleteModel library = reinterpret_cast<DeleteModel>(dlsym(RTLD_NEXT, "mj_deleteModel"));
  dexsynth::forget_collision_memory();
  library(m);
}
