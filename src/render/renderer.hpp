// Off-screen rendering of a MuJoCo scene from a named camera into OpenCV images: colour (RGB,
// top row first) and metric depth. Needs a current GL context (render::OffscreenContext) on the
// calling thread; a Renderer is bound to that context, must not be used from another thread, and
// must be destroyed before the context (it frees GL objects).
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include <mujoco/mujoco.h>
#include <opencv2/core.hpp>

#include "geometry/pose.hpp"

namespace needlebench::render {

struct Frame {
  int width = 0;  // of this image (the window's size)
  int height = 0;
  // Where the image lies in the renderer's full width x height image (all of it, unless
  // rendered through a window).
  cv::Rect window;
  cv::Mat rgb;    // CV_8UC3, R G B order, row 0 is the top of the image
  cv::Mat depth;  // CV_32F, metres along the optical axis; +inf where nothing is within zfar
                  // (empty when RenderOptions::read_depth is off)
};

// Extra geometry drawn on top of the model (not part of the physics), e.g. a "ghost" needle
// showing a planned or tracked pose.
struct OverlayCapsule {
  geometry::Vec3 from;
  geometry::Vec3 to;
  double radius = 0.0;
  std::array<float, 4> rgba{};
};

struct RenderOptions {
  int max_geoms = 2000;  // capacity of the abstract scene (model geoms, decor, overlay)
  // Half-size (m) of the square a directional light's shadow map covers. MuJoCo's default,
  // stat.extent * vis.map.shadowclip, spans the whole arms (~0.75 m here), i.e. ~0.7 mm per
  // shadow texel: coarser than the needle. 0.15 m covers the table at ~0.15 mm per texel; 0
  // keeps the model's value.
  double shadow_clip = 0.15;
  // Multisamples of the offscreen buffer; -1 keeps the model's <quality offsamples> (4 by
  // default). With multisampling the colour is the average of the samples but the depth comes
  // from one sample, up to ~0.4 px off the pixel centre (measured 0.37 px toward the image
  // bottom with Mesa llvmpipe): a depth error of that fraction of the per-pixel depth gradient
  // (~0.1 mm on the table here). 0 gives depth exactly at pixel centres, with aliased edges.
  int multisamples = -1;
  // Hide geom and site group 2 (the scene's debug markers: RCM spheres, tool-tip and needle
  // centre sites).
  bool hide_markers = true;
  // Read back the depth buffer into Frame::depth; without it Frame::depth is empty (a tracker
  // that only looks at colour saves the readback and linearisation).
  bool read_depth = true;
  // Shadows (MuJoCo's shadow-map pass per light). In software GL the pass costs about as much
  // as a 640x480 frame (measured ~11 ms of ~18 ms at the model's 2048 shadow map, ~6 ms at 1024).
  bool shadows = true;
  int shadow_size =
      0;  // texels per side of the shadow map; 0 keeps the model's <quality shadowsize>
  // Facets of MuJoCo's built-in shapes (capsules, cylinders, spheres) around their axis and
  // along it; 0 keeps the model's <quality numslices numstacks> (28 and 16 by default). In
  // software GL a small window's cost is mostly the triangles of the needle's 38 capsules
  // (~2 px wide), not its pixels.
  int slices = 0;
  int stacks = 0;
  // Leave out of the scene the model geoms wholly outside the view (the window's): the same
  // pixels, fewer triangles. Only when shadows are off (see cullOutsideView).
  bool cull_outside_view = true;

  // What a tracker's views take: colour only (no depth read-back), with its multisamples and
  // shadows, the rest as above.
  static RenderOptions colourOnly(int multisamples, bool shadows) {
    RenderOptions o;
    o.multisamples = multisamples;
    o.read_depth = false;
    o.shadows = shadows;
    return o;
  }
};

// Surface of a geom as the renderer lights it (MuJoCo's mjvGeom coefficients, each in [0, 1]).
// A geom without a material gets specular 0.5, shininess 0.5.
struct SurfaceFinish {
  float specular = 0.5f;
  float shininess = 0.5f;
};

class Renderer {
 public:
  // Offscreen buffer of width x height pixels; both are capped by the model's
  // <visual><global offwidth offheight> (util::InputError beyond). Needs a current GL context
  // (std::logic_error otherwise).
  Renderer(const mjModel* m, int width, int height, const RenderOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders model `m` (the one given to the constructor or a copy of it, e.g. sim::World's) in
  // state `d` from a fixed camera. `d` must be up to date (mj_forward). The overlay geoms are
  // drawn too.
  Frame render(const mjModel* m, mjData* d, const std::string& camera);
  Frame render(const mjModel* m, mjData* d, int camera_id);
  // Only `window` (inside the full image) of the same view, at the same pixel scale: the pixels
  // of the full frame's crop, at a fraction of the cost (a tracker's region of interest).
  Frame render(const mjModel* m, mjData* d, int camera_id, const cv::Rect& window);

  // Overlays persist across render() calls until clearOverlay().
  void addOverlayCapsule(const OverlayCapsule& capsule);
  // A ghost needle: one capsule per segment, segment i starting at segment_poses[i] and running
  // `chord` metres along its x axis (the sim's needle segment convention). Pale and
  // transparent by default.
  void addGhostNeedle(const std::vector<geometry::Pose>& segment_poses, double radius, double chord,
                      const std::array<float, 4>& rgba = {0.6f, 0.9f, 1.0f, 0.4f});
  void clearOverlay() { overlay_.clear(); }

  // Draws model geom `geom` with this finish instead of its material's (e.g. a polished steel
  // needle's highlights); persists across render() calls.
  void setSurfaceFinish(int geom, const SurfaceFinish& finish);
  void clearSurfaceFinishes() { finishes_.clear(); }

  int width() const { return width_; }
  int height() const { return height_; }
  mjvOption& option() { return option_; }  // e.g. to show site groups or contact points

 private:
  void appendOverlay();
  // Drops the model geoms wholly outside the view's frustum (window aspect `aspect`) from the
  // scene, when that cannot change a pixel.
  void cullOutsideView(const mjModel* m, double aspect);
  void applySurfaceFinishes();
  int width_;
  int height_;
  bool read_depth_;
  bool cull_;
  mjvScene scene_;
  mjvCamera camera_;
  mjvOption option_;
  mjrContext context_;
  std::vector<OverlayCapsule> overlay_;
  std::vector<std::pair<int, SurfaceFinish>> finishes_;
};

// Linear depth (m along the optical axis) from a GL depth-buffer value in [0, 1] of a standard
// perspective projection with clip planes znear, zfar (m): z = n f / (f - d (f - n)).
double linearDepth(double buffer_depth, double znear, double zfar);

// Text onto an RGB frame (cv::putText, anti-aliased, with a dark outline so it reads on any
// background). `origin` is the bottom-left of the text; rgb is in R G B order.
void drawText(cv::Mat& rgb, const std::string& text, cv::Point origin,
              cv::Scalar rgb_colour = cv::Scalar(255, 255, 255), double scale = 0.5);

}  // namespace needlebench::render
