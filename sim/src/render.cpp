#include "dexsynth/sim/render.h"

#include <cstdio>
#include <memory>
#include <stdexcept>

#include <GL/osmesa.h>
#include <mujoco/mujoco.h>
#include <png.h>

#include "dexsynth/core/error.h"
#include "dexsynth/io/hdf5_table.h"

namespace dexsynth {
namespace {

// One OSMesa context with its colour buffer, current while it lives.
class OffscreenContext {
 public:
  OffscreenContext(int width, int height) : buffer_(static_cast<size_t>(width) * height * 4) {
    context_ = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
    require_input(context_ != nullptr, "render: OSMesa could not create a context");
    require_input(OSMesaMakeCurrent(context_, buffer_.data(), GL_UNSIGNED_BYTE, width, height),
                  "render: OSMesa could not make its context current");
  }
  ~OffscreenContext() { OSMesaDestroyContext(context_); }
  OffscreenContext(const OffscreenContext&) = delete;
  OffscreenContext& operator=(const OffscreenContext&) = delete;

 private:
  OSMesaContext context_ = nullptr;
  std::vector<unsigned char> buffer_;
};

void set_state(const SimScene& scene, mjData* d, const Eigen::VectorXd& q_world, const Eigen::Vector3d& p_WO,
               const Eigen::Vector4d& quat_WO) {
  mj_resetData(scene.model(), d);
  for (int i = 0; i < q_world.size(); ++i) d->qpos[scene.qpos_address(i)] = q_world[i];
  mjtNum* object = d->qpos + scene.object_qpos();
  for (int k = 0; k < 3; ++k) object[k] = p_WO[k];
  for (int k = 0; k < 4; ++k) object[3 + k] = quat_WO[k];
  mj_forward(scene.model(), d);
}

}  // namespace

bool rendering_available() { return true; }

Image render_grasp(const HandModel& hand, const SimObject& object, const Protocol& protocol,
                   const Eigen::VectorXd& q_full, const RenderOptions& options, GraspResult* result,
                   const ControllerTargets* poses) {
  require_input(!options.views.empty(), "render: no views");
  require_input(options.view_width > 0 && options.view_height > 0 && options.view_width <= 4096 &&
                    options.view_height <= 4096,
                "render: view size must be 1..4096 pixels");
  SceneOptions scene_options;
  scene_options.for_rendering = true;
  scene_options.offscreen_width = options.view_width;
  scene_options.offscreen_height = options.view_height;
  const SimScene scene = SimScene::build(hand, object, protocol, scene_options);
  SimData data(scene);
  const mjModel* m = scene.model();
  mjData* d = data.get();

  struct State {
    Eigen::VectorXd q_world;
    Eigen::Vector3d p_WO;
    Eigen::Vector4d quat_WO;
  };
  std::vector<State> states = {{q_full, Eigen::Vector3d::Zero(), Eigen::Vector4d(1, 0, 0, 0)}};
  if (options.after || result) {
    const FinalState final = simulate_grasp(scene, data, q_full, {}, poses);
    if (result) *result = final.result;
    if (options.after) states.push_back({final.q_world, final.p_WO, final.quat_WO});
  }

  // Camera distance from the size of the hand and object at the grasp.
  set_state(scene, d, q_full, Eigen::Vector3d::Zero(), Eigen::Vector4d(1, 0, 0, 0));
  const Eigen::Vector3d centre = scene.object_mass().p_OCm;
  double radius = 0.05;
  for (int g = 0; g < m->ngeom; ++g) {
    const Eigen::Vector3d p(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
    radius = std::max(radius, (p - centre).norm() + m->geom_rbound[g] * 0.5);
  }
  const double distance = options.distance > 0.0 ? options.distance : 2.6 * radius;

  OffscreenContext gl(options.view_width, options.view_height);
  mjvScene vscene;
  mjvOption vopt;
  mjvCamera camera;
  mjrContext context;
  mjv_defaultScene(&vscene);
  mjv_defaultOption(&vopt);
  mjv_defaultCamera(&camera);
  mjr_defaultContext(&context);
  mjv_makeScene(m, &vscene, 2000);
  mjr_makeContext(m, &context, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &context);
  const mjrRect viewport = {0, 0, options.view_width, options.view_height};
  require_input(context.offWidth >= options.view_width && context.offHeight >= options.view_height,
                "render: offscreen buffer too small");

  Image image;
  const int columns = static_cast<int>(options.views.size()), rows = static_cast<int>(states.size());
  image.width = columns * options.view_width;
  image.height = rows * options.view_height;
  image.rgb.assign(static_cast<size_t>(image.width) * image.height * 3, 255);
  std::vector<unsigned char> tile(static_cast<size_t>(options.view_width) * options.view_height * 3);
  for (int r = 0; r < rows; ++r) {
    set_state(scene, d, states[r].q_world, states[r].p_WO, states[r].quat_WO);
    for (int c = 0; c < columns; ++c) {
      camera.type = mjCAMERA_FREE;
      for (int k = 0; k < 3; ++k) camera.lookat[k] = centre[k];
      camera.distance = distance;
      camera.azimuth = options.views[c].first;
      camera.elevation = options.views[c].second;
      mjv_updateScene(m, d, &vopt, nullptr, &camera, mjCAT_ALL, &vscene);
      mjr_render(viewport, &vscene, &context);
      mjr_readPixels(tile.data(), nullptr, viewport, &context);
      // MuJoCo reads bottom-up.
      for (int y = 0; y < options.view_height; ++y) {
        const unsigned char* source =
            tile.data() + static_cast<size_t>(options.view_height - 1 - y) * options.view_width * 3;
        unsigned char* target =
            image.rgb.data() +
            (static_cast<size_t>(r * options.view_height + y) * image.width + c * options.view_width) * 3;
        std::copy(source, source + options.view_width * 3, target);
      }
    }
  }
  mjr_freeContext(&context);
  mjv_freeScene(&vscene);
  return image;
}

void write_png(const std::filesystem::path& path, const Image& image) {
  require_input(image.width > 0 && image.height > 0 &&
                    image.rgb.size() == static_cast<size_t>(image.width) * image.height * 3,
                "write_png: empty or inconsistent image");
  // Through a temporary renamed into place: a killed render leaves the old image or the whole new one.
  write_atomically(path, [&](const std::filesystem::path& temporary) {
    std::FILE* file = std::fopen(temporary.string().c_str(), "wb");
    require_input(file != nullptr, "cannot write PNG '" + path.string() + "'");
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info || setjmp(png_jmpbuf(png))) {
      png_destroy_write_struct(&png, &info);
      std::fclose(file);
      throw std::runtime_error("libpng failed writing '" + path.string() + "'");
    }
    png_init_io(png, file);
    png_set_IHDR(png, info, image.width, image.height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < image.height; ++y)
      png_write_row(png, const_cast<png_bytep>(image.rgb.data() + static_cast<size_t>(y) * image.width * 3));
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    require_input(std::fclose(file) == 0, "writing PNG '" + path.string() + "' failed");
  });
}

}  // namespace dexsynth
