// Built when DEXSYNTH_WITH_RENDERING is off (no OSMesa or libpng found).
#include "dexsynth/core/error.h"
#include "dexsynth/sim/render.h"

namespace dexsynth {

bool rendering_available() { return false; }

Image render_grasp(const HandModel&, const SimObject&, const Protocol&, const Eigen::VectorXd&,
                   const RenderOptions&, GraspResult*) {
  throw InputError(
      "render: dexsynth was built without rendering (install libosmesa6-dev and libpng-dev, then "
      "configure with -DDEXSYNTH_WITH_RENDERING=ON)");
}

void write_png(const std::filesystem::path&, const Image&) {
  throw InputError("write_png: dexsynth was built without rendering (libpng)");
}

}  // namespace dexsynth
