#include "render/renderer.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "render/camera.hpp"
#include "render/offscreen_context.hpp"
#include "util/error.hpp"

namespace needlebench::render {

Renderer::Renderer(const mjModel* m, int width, int height, const RenderOptions& options)
    : width_(width), height_(height) {
  if (width <= 0 || height <= 0) {
    throw util::InputError("render size " + std::to_string(width) + "x" + std::to_string(height) +
                           ": width and height must be positive");
  }
  const int max_width = m->vis.global.offwidth;
  const int max_height = m->vis.global.offheight;
  if (width > max_width || height > max_height) {
    throw util::InputError("render size " + std::to_string(width) + "x" + std::to_string(height) +
                           " exceeds the model's offscreen buffer " + std::to_string(max_width) +
                           "x" + std::to_string(max_height) +
                           " (<visual><global offwidth offheight>)");
  }
  if (!hasCurrentContext()) {
    // mjr_makeContext would abort the process through mju_error; fail as an exception instead.
    throw std::logic_error("render::Renderer needs a current GL context (OffscreenContext)");
  }
  mjv_defaultScene(&scene_);
  mjv_defaultCamera(&camera_);
  mjv_defaultOption(&option_);
  mjr_defaultContext(&context_);
  mjv_makeScene(m, &scene_, options.max_geoms);
  if (options.multisamples >= 0 && options.multisamples != m->vis.quality.offsamples) {
    // mjr_makeContext reads the sample count from the model; give it a copy that differs only
    // there (the context keeps nothing of the model but uploaded assets).
    mjModel* copy = mj_copyModel(nullptr, m);
    copy->vis.quality.offsamples = options.multisamples;
    mjr_makeContext(copy, &context_, mjFONTSCALE_100);
    mj_deleteModel(copy);
  } else {
    mjr_makeContext(m, &context_, mjFONTSCALE_100);
  }
  if (options.shadow_clip > 0.0) context_.shadowClip = static_cast<float>(options.shadow_clip);
  if (options.hide_markers) {
    option_.geomgroup[2] = 0;
    option_.sitegroup[2] = 0;
  }
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  if (context_.currentBuffer != mjFB_OFFSCREEN) {
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
    throw std::runtime_error("MuJoCo offscreen framebuffer not available in this GL context");
  }
}

Renderer::~Renderer() {
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
}

Frame Renderer::render(const mjModel* m, mjData* d, const std::string& camera) {
  return render(m, d, cameraId(m, camera));
}

Frame Renderer::render(const mjModel* m, mjData* d, int camera_id) {
  if (camera_id < 0 || camera_id >= m->ncam) {
    throw util::InputError("camera id " + std::to_string(camera_id) +
                           " out of range (cameras: " + cameraNames(m) + ")");
  }
  camera_.type = mjCAMERA_FIXED;
  camera_.fixedcamid = camera_id;
  mjv_updateScene(m, d, &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
  appendOverlay();

  const mjrRect viewport{0, 0, width_, height_};
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  mjr_render(viewport, &scene_, &context_);

  const auto pixels = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  std::vector<unsigned char> rgb(3 * pixels);
  std::vector<float> depth(pixels);
  mjr_readPixels(rgb.data(), depth.data(), viewport, &context_);

  // The clip planes mjv_updateScene gave GL: znear, zfar times the model extent.
  const double znear = scene_.camera[0].frustum_near;
  const double zfar = scene_.camera[0].frustum_far;

  Frame frame;
  frame.width = width_;
  frame.height = height_;
  frame.rgb.create(height_, width_, CV_8UC3);
  frame.depth.create(height_, width_, CV_32F);
  for (int row = 0; row < height_; ++row) {
    // GL rows run bottom-up.
    const auto src = static_cast<std::size_t>(height_ - 1 - row) * static_cast<std::size_t>(width_);
    std::copy(rgb.begin() + static_cast<std::ptrdiff_t>(3 * src),
              rgb.begin() + static_cast<std::ptrdiff_t>(3 * (src + width_)),
              frame.rgb.ptr<unsigned char>(row));
    auto* out = frame.depth.ptr<float>(row);
    for (int col = 0; col < width_; ++col) {
      const double value = depth[src + static_cast<std::size_t>(col)];
      out[col] = value >= 1.0 ? std::numeric_limits<float>::infinity()
                              : static_cast<float>(linearDepth(value, znear, zfar));
    }
  }
  return frame;
}

void Renderer::addOverlayCapsule(const OverlayCapsule& capsule) { overlay_.push_back(capsule); }

void Renderer::addGhostNeedle(const std::vector<geometry::Pose>& segment_poses, double radius,
                              double chord, const std::array<float, 4>& rgba) {
  for (const geometry::Pose& pose : segment_poses) {
    addOverlayCapsule({pose.translation(), pose * geometry::Vec3(chord, 0.0, 0.0), radius, rgba});
  }
}

void Renderer::appendOverlay() {
  const geometry::Vec3 eye(scene_.camera[0].pos[0], scene_.camera[0].pos[1],
                           scene_.camera[0].pos[2]);
  for (const OverlayCapsule& c : overlay_) {
    if (scene_.ngeom >= scene_.maxgeom) break;  // scene full: drop the rest, as MuJoCo does
    const geometry::Vec3 axis = c.to - c.from;
    const double length = axis.norm();
    // Capsule axis is the geom's local z.
    const geometry::Vec3 z = length > 0.0 ? geometry::Vec3(axis / length) : geometry::Vec3::UnitZ();
    const geometry::Vec3 x = z.unitOrthogonal();
    geometry::Mat3 r;
    r.col(0) = x;
    r.col(1) = z.cross(x);
    r.col(2) = z;
    const geometry::Vec3 centre = 0.5 * (c.from + c.to);
    const mjtNum size[3] = {c.radius, 0.5 * length, 0.0};
    const mjtNum pos[3] = {centre.x(), centre.y(), centre.z()};
    mjtNum mat[9];
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) mat[3 * i + j] = r(i, j);  // row-major
    }
    mjvGeom* g = scene_.geoms + scene_.ngeom;
    mjv_initGeom(g, mjGEOM_CAPSULE, size, pos, mat, c.rgba.data());
    g->category = mjCAT_DECOR;
    g->objtype = mjOBJ_UNKNOWN;
    g->objid = -1;
    g->segid = -1;
    g->transparent = c.rgba[3] < 1.0f;
    g->camdist = static_cast<float>((centre - eye).norm());  // transparent geoms sort by it
    ++scene_.ngeom;
  }
}

double linearDepth(double buffer_depth, double znear, double zfar) {
  return znear * zfar / (zfar - buffer_depth * (zfar - znear));
}

void drawText(cv::Mat& rgb, const std::string& text, cv::Point origin, cv::Scalar rgb_colour,
              double scale) {
  constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
  cv::putText(rgb, text, origin, kFont, scale, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(rgb, text, origin, kFont, scale, rgb_colour, 1, cv::LINE_AA);
}

}  // namespace needlebench::render
