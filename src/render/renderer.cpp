#include "render/renderer.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "render/camera.hpp"
#include "render/offscreen_context.hpp"
#include "util/error.hpp"

namespace needlebench::render {

Renderer::Renderer(const mjModel* m, int width, int height, const RenderOptions& options)
    : width_(width),
      height_(height),
      read_depth_(options.read_depth),
      cull_(options.cull_outside_view) {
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
  // mjr_makeContext reads the offscreen buffer's size and samples and the shadow map's size
  // from the model; give it a copy that differs only there (the context keeps nothing of the
  // model but uploaded assets). A buffer of exactly the frame's size: software GL clears all of
  // it every frame, and the model's 1280x1024 costs a few ms more than 640x480.
  mjModel* copy = mj_copyModel(nullptr, m);
  copy->vis.global.offwidth = width;
  copy->vis.global.offheight = height;
  if (options.multisamples >= 0) copy->vis.quality.offsamples = options.multisamples;
  if (options.shadow_size > 0) copy->vis.quality.shadowsize = options.shadow_size;
  if (options.slices > 0) copy->vis.quality.numslices = options.slices;
  if (options.stacks > 0) copy->vis.quality.numstacks = options.stacks;
  mjr_makeContext(copy, &context_, mjFONTSCALE_100);
  mj_deleteModel(copy);
  if (options.shadow_clip > 0.0) context_.shadowClip = static_cast<float>(options.shadow_clip);
  scene_.flags[mjRND_SHADOW] = options.shadows ? 1 : 0;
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
  return render(m, d, camera_id, cv::Rect(0, 0, width_, height_));
}

Frame Renderer::render(const mjModel* m, mjData* d, int camera_id, const cv::Rect& window) {
  if (camera_id < 0 || camera_id >= m->ncam) {
    throw util::InputError("camera id " + std::to_string(camera_id) +
                           " out of range (cameras: " + cameraNames(m) + ")");
  }
  if (window.width <= 0 || window.height <= 0 ||
      (window & cv::Rect(0, 0, width_, height_)) != window) {
    throw std::invalid_argument("Renderer::render: window outside the " + std::to_string(width_) +
                                "x" + std::to_string(height_) + " image");
  }
  camera_.type = mjCAMERA_FIXED;
  camera_.fixedcamid = camera_id;
  mjv_updateScene(m, d, &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
  applySurfaceFinishes();
  appendOverlay();
  if (window != cv::Rect(0, 0, width_, height_)) {
    // The window's part of the full image's frustum (MuJoCo's is centred, bottom = -top; the
    // left and right planes follow the viewport's aspect about frustum_center).
    for (mjvGLCamera& c : scene_.camera) {
      const double top = c.frustum_top;
      const double per_pixel = 2.0 * top / height_;
      const double left = -top * width_ / height_;
      c.frustum_center = static_cast<float>(left + (window.x + 0.5 * window.width) * per_pixel);
      c.frustum_top = static_cast<float>(top - window.y * per_pixel);
      c.frustum_bottom = static_cast<float>(top - (window.y + window.height) * per_pixel);
    }
  }

  const int w = window.width;
  const int h = window.height;
  if (cull_) cullOutsideView(m, static_cast<double>(w) / h);
  const mjrRect viewport{0, 0, w, h};
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  mjr_render(viewport, &scene_, &context_);

  const auto pixels = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  std::vector<unsigned char> rgb(3 * pixels);
  std::vector<float> depth(read_depth_ ? pixels : 0);
  mjr_readPixels(rgb.data(), read_depth_ ? depth.data() : nullptr, viewport, &context_);

  // The clip planes mjv_updateScene gave GL: znear, zfar times the model extent.
  const double znear = scene_.camera[0].frustum_near;
  const double zfar = scene_.camera[0].frustum_far;

  Frame frame;
  frame.width = w;
  frame.height = h;
  frame.window = window;
  frame.rgb.create(h, w, CV_8UC3);
  if (read_depth_) frame.depth.create(h, w, CV_32F);
  for (int row = 0; row < h; ++row) {
    // GL rows run bottom-up.
    const auto src = static_cast<std::size_t>(h - 1 - row) * static_cast<std::size_t>(w);
    std::copy(rgb.begin() + static_cast<std::ptrdiff_t>(3 * src),
              rgb.begin() + static_cast<std::ptrdiff_t>(3 * (src + w)),
              frame.rgb.ptr<unsigned char>(row));
    if (!read_depth_) continue;
    auto* out = frame.depth.ptr<float>(row);
    for (int col = 0; col < w; ++col) {
      const double value = depth[src + static_cast<std::size_t>(col)];
      out[col] = value >= 1.0 ? std::numeric_limits<float>::infinity()
                              : static_cast<float>(linearDepth(value, znear, zfar));
    }
  }
  return frame;
}

void Renderer::cullOutsideView(const mjModel* m, double aspect) {
  // A geom outside the frustum draws no pixel, but software GL still transforms, clips and
  // sets up every one of its triangles: most of a small window's cost. Only without shadows
  // (a geom out of view may shadow one in view) and reflections (it may be mirrored into view).
  if (scene_.flags[mjRND_SHADOW] != 0) return;
  for (int i = 0; i < scene_.ngeom; ++i) {
    if (scene_.geoms[i].reflectance > 0.0f) return;
  }
  // The view's frustum, as mjr_render sets it for a mono view: the mean of the two cameras
  // (equal for a fixed camera); in eye coordinates x right, y up, z along `forward`.
  const mjvGLCamera& c = scene_.camera[0];
  Eigen::Vector3d eye, forward, up;
  for (int k = 0; k < 3; ++k) {
    eye(k) = 0.5 * (static_cast<double>(c.pos[k]) + scene_.camera[1].pos[k]);
    forward(k) = 0.5 * (static_cast<double>(c.forward[k]) + scene_.camera[1].forward[k]);
    up(k) = 0.5 * (static_cast<double>(c.up[k]) + scene_.camera[1].up[k]);
  }
  const Eigen::Vector3d right = forward.cross(up);
  const double n = c.frustum_near;
  const double half_width = 0.5 * aspect * (c.frustum_top - c.frustum_bottom);
  // Inward normals of the side planes through the eye: x n >= left z, ...
  const double left = c.frustum_center - half_width, right_edge = c.frustum_center + half_width;
  const std::array<Eigen::Vector3d, 4> sides{
      Eigen::Vector3d(n, 0.0, -left).normalized(),
      Eigen::Vector3d(-n, 0.0, right_edge).normalized(),
      Eigen::Vector3d(0.0, n, -c.frustum_bottom).normalized(),
      Eigen::Vector3d(0.0, -n, c.frustum_top).normalized()};
  int kept = 0;
  for (int i = 0; i < scene_.ngeom; ++i) {
    const mjvGeom& g = scene_.geoms[i];
    bool outside = false;
    // Model geoms only (their bounding sphere is the model's); planes may be infinite.
    if (g.objtype == mjOBJ_GEOM && g.objid >= 0 && g.objid < m->ngeom && g.type != mjGEOM_PLANE) {
      const Eigen::Vector3d d = Eigen::Vector3d(g.pos[0], g.pos[1], g.pos[2]) - eye;
      const Eigen::Vector3d p(d.dot(right), d.dot(up), d.dot(forward));
      // A margin of a sphere's 1 % and 0.1 mm: float rounding in GL never draws a pixel of it.
      const double r = 1.01 * m->geom_rbound[g.objid] + 1e-4;
      outside = p.z() < n - r || p.z() > c.frustum_far + r;
      for (const Eigen::Vector3d& s : sides) outside = outside || s.dot(p) < -r;
    }
    if (!outside) scene_.geoms[kept++] = g;
  }
  scene_.ngeom = kept;
}

void Renderer::setSurfaceFinish(int geom, const SurfaceFinish& finish) {
  for (auto& [id, f] : finishes_) {
    if (id == geom) {
      f = finish;
      return;
    }
  }
  finishes_.emplace_back(geom, finish);
}

void Renderer::applySurfaceFinishes() {
  if (finishes_.empty()) return;
  for (int i = 0; i < scene_.ngeom; ++i) {
    mjvGeom& g = scene_.geoms[i];
    if (g.objtype != mjOBJ_GEOM) continue;
    for (const auto& [id, f] : finishes_) {
      if (g.objid == id) {
        g.specular = f.specular;
        g.shininess = f.shininess;
      }
    }
  }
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
