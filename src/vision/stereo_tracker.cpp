#include "vision/stereo_tracker.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "render/camera.hpp"
#include "util/checks.hpp"
#include "util/timing.hpp"
#include "vision/instrument_mask.hpp"

namespace needlebench::vision {
namespace {

using geometry::Pose;
using geometry::Vec3;

// Bounding box of the seeds' projected arcs, grown by `margin` px, within the image.
cv::Rect seedWindow(const render::PinholeCamera& camera, const geometry::NeedleShape& shape,
                    const std::vector<Pose>& seeds, int margin) {
  double x0 = camera.width, y0 = camera.height, x1 = 0.0, y1 = 0.0;
  for (const Pose& seed : seeds) {
    for (int i = 0; i <= 12; ++i) {
      const Vec3 point = geometry::arcFrame(shape, shape.arc * i / 12).translation();
      const auto uv = camera.project(seed * point);
      if (!uv) continue;
      x0 = std::min(x0, uv->x());
      y0 = std::min(y0, uv->y());
      x1 = std::max(x1, uv->x());
      y1 = std::max(y1, uv->y());
    }
  }
  const cv::Rect image(0, 0, camera.width, camera.height);
  if (x1 < x0 || y1 < y0) return image;
  const cv::Rect box(cv::Point(static_cast<int>(std::floor(x0)) - margin,
                               static_cast<int>(std::floor(y0)) - margin),
                     cv::Point(static_cast<int>(std::ceil(x1)) + margin + 1,
                               static_cast<int>(std::ceil(y1)) + margin + 1));
  const cv::Rect window = box & image;
  return window.area() > 0 ? window : image;
}

// Whether the needle may lie beyond the windows: nothing seen in one of them, or wire pixels at
// a window edge that is not the image's. Otherwise a lost track stays lost in the whole image.
bool maySpillOver(const StereoObservationDetail& d, const cv::Rect& image) {
  constexpr int kEdge = 2;
  for (std::size_t v = 0; v < 2; ++v) {
    const cv::Rect& w = d.windows[v];
    if (d.masks[v].wire_pixels == 0) return true;
    const cv::Rect inner(w.x + (w.x > 0 ? kEdge : 0), w.y + (w.y > 0 ? kEdge : 0),
                         w.width - (w.x > 0 ? kEdge : 0) - (w.br().x < image.width ? kEdge : 0),
                         w.height - (w.y > 0 ? kEdge : 0) - (w.br().y < image.height ? kEdge : 0));
    if (cv::countNonZero(d.masks[v].wire(w)) != cv::countNonZero(d.masks[v].wire(inner))) {
      return true;
    }
  }
  return false;
}

}  // namespace

void StereoTrackerSettings::validate() const {
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("StereoTrackerSettings: resolution must be positive, got " +
                                std::to_string(width) + "x" + std::to_string(height));
  }
  effects.validate();
  if (fit.particles < 1 || fit.filter_rounds < 1 || fit.lm_iterations < 1) {
    throw std::invalid_argument(
        "StereoTrackerSettings.fit: particles, filter_rounds and lm_iterations must be >= 1");
  }
  if ((render_slices != 0 && render_slices < 3) || (render_stacks != 0 && render_stacks < 2)) {
    throw std::invalid_argument(
        "StereoTrackerSettings: render_slices must be 0 or >= 3, render_stacks 0 or >= 2");
  }
}

StereoTracker::StereoTracker(const StereoTrackerSettings& settings,
                             const geometry::NeedleShape& shape, util::Rng& rng)
    : settings_(settings), shape_(shape), rng_(rng) {
  settings_.validate();
  fit_seed_ = rng_();
}

RenderRequest StereoTracker::request() const {
  return RenderRequest{settings_.width,        settings_.height,        settings_.multisamples,
                       settings_.shadows,      settings_.needle_finish, settings_.render_slices,
                       settings_.render_stacks};
}

void StereoTracker::prepareScene(const SensorView& view) {
  const sim::SceneModel& scene = view.nominal();
  if (scene_ == &scene) return;
  scene_ = &scene;
  const sim::SceneSpec& spec = scene.spec();
  nominal_depth_ = (spec.workspace_centre - spec.endoscope_position).norm();
  // The instruments are masked where the robot believes them: its readings on the nominal
  // model (nominal bases and kinematics).
  belief_ = std::make_unique<BelievedArms>(scene.model());
  instrument_geoms_ = distalInstrumentGeoms(belief_->model(), scene.index());
  fit_settings_ = settings_.fit;
}

Pose StereoTracker::observe(const SensorView& view) { return track(view).needle; }

NeedleObservation StereoTracker::track(const SensorView& view, const TrackingHint& hint) {
  // Seeds, in the world: the prior, the last estimate carried along with the holding tip, the
  // last estimate as it was.
  std::vector<Pose> seeds;
  if (hint.prior) seeds.push_back(*hint.prior);
  if (last_world_ && last_tip_T_needle_ && hint.holding_tip && hint.holding_arm >= 0 &&
      hint.holding_arm == last_arm_) {
    seeds.push_back(*hint.holding_tip * *last_tip_T_needle_);
  }
  if (last_world_) seeds.push_back(*last_world_);
  NeedleObservation o = look(view, seeds, hint.prior);
  // Nothing to fit: the best guess there is.
  if (detail_.fit.evaluations == 0) {
    o.needle = last_world_ ? *last_world_ : (hint.prior ? *hint.prior : Pose::Identity());
  }
  if (!o.lost) {
    last_world_ = o.needle;
    last_arm_ = hint.holding_arm;
    last_tip_T_needle_.reset();
    if (hint.holding_arm >= 0 && hint.holding_tip) {
      last_tip_T_needle_ = hint.holding_tip->inverse() * o.needle;
    }
  }
  return o;
}

NeedleObservation StereoTracker::look(const SensorView& view, const std::vector<Pose>& seeds_world,
                                      const std::optional<Pose>& prior_world) {
  const auto t0 = util::WallClock::now();
  prepareScene(view);
  colours_ = needleColours(view.nominal().model(), view.nominal().index());

  // The fit works in the left camera's frame; the stereo pair's relative pose is calibrated
  // exactly, the pair's pose in the robot frame (hand-eye) is not.
  StereoObservationDetail& d = detail_;
  d.render_s = d.vision_s = d.vision_cpu_s = d.render_cpu_s = 0.0;
  const StereoCameras cameras = view.cameras(request());
  const std::array<render::PinholeCamera, 2>& in_fit_frame = cameras.in_left;
  const Pose& world_T_left = cameras.world_T_left;
  for (std::size_t v = 0; v < 2; ++v) {
    d.believed_cameras[v] = in_fit_frame[v];
    d.believed_cameras[v].world_T_camera = world_T_left * in_fit_frame[v].world_T_camera;
  }

  // Seeds, in the left camera frame.
  const Pose left_T_world = world_T_left.inverse();
  std::vector<Pose> seeds;
  for (const Pose& seed : seeds_world) seeds.push_back(left_T_world * seed);

  // Look where the seeds say first; the whole image when there are none, or when the track is
  // lost and the needle may reach beyond the windows.
  const cv::Rect full(0, 0, settings_.width, settings_.height);
  std::array<cv::Rect, 2> windows{full, full};
  if (!seeds.empty() && settings_.window_margin_px >= 0) {
    for (std::size_t v = 0; v < 2; ++v) {
      windows[v] = seedWindow(in_fit_frame[v], shape_, seeds, settings_.window_margin_px);
    }
  }
  const std::optional<Pose> prior =
      prior_world ? std::optional<Pose>(left_T_world * *prior_world) : std::nullopt;
  NeedleObservation o = lookAndFit(view, windows, in_fit_frame, seeds, prior, t0);
  if (o.lost && (windows[0] != full || windows[1] != full) && maySpillOver(d, full)) {
    o = lookAndFit(view, {full, full}, in_fit_frame, seeds, prior, util::WallClock::now());
  }
  if (d.fit.evaluations > 0) {
    o.needle = world_T_left * d.fit.pose;
    o.sigma_position = std::max(d.fit.sigma_depth, d.fit.sigma_lateral);
    o.sigma_rotation = d.fit.sigma_rotation;
  } else {
    o.needle = seeds_world.empty() ? Pose::Identity() : seeds_world.front();
  }
  return o;
}

NeedleObservation StereoTracker::lookAndFit(const SensorView& view,
                                            const std::array<cv::Rect, 2>& windows,
                                            const std::array<render::PinholeCamera, 2>& cameras,
                                            const std::vector<Pose>& seeds,
                                            const std::optional<Pose>& prior,
                                            util::WallClock::time_point t0) {
  StereoObservationDetail& d = detail_;
  const double render_cpu0 = util::processCpuSeconds();
  std::array<render::Frame, 2> frames = view.render(request(), windows);
  for (std::size_t v = 0; v < 2; ++v) {
    render::Frame& frame = frames[v];
    render::applyImageEffects(frame.rgb, settings_.effects, rng_);
    // The full image with only the window rendered (black beyond it), for overlays.
    d.frames[v].width = settings_.width;
    d.frames[v].height = settings_.height;
    d.frames[v].window = windows[v];
    d.frames[v].rgb = cv::Mat::zeros(settings_.height, settings_.width, CV_8UC3);
    frame.rgb.copyTo(d.frames[v].rgb(windows[v]));
    d.frames[v].depth = cv::Mat();
  }
  d.windows = windows;
  d.render_s += util::secondsSince(t0);
  d.render_cpu_s += util::processCpuSeconds() - render_cpu0;
  const auto t1 = util::WallClock::now();
  const double cpu1 = util::threadCpuSeconds();

  // Expected wire width, for telling wire from wider bright things: at the first seed's depth,
  // or the workspace centre's.
  const double depth = seeds.empty() ? nominal_depth_ : -(seeds.front().translation().z());
  SegmentationSettings segmentation = settings_.segmentation;
  segmentation.wire_width_px = cameras[0].focalPixels() * 2.0 * shape_.wire_radius / depth;

  std::vector<ViewEvidence> views;
  const int margin = static_cast<int>(std::ceil(settings_.fit.truncation_px)) + 2;
  if (settings_.instrument_margin_px >= 0) {
    belief_->pose(view.nominal().index(), view.readings());
  }
  for (std::size_t v = 0; v < 2; ++v) {
    cv::Mat excluded;
    if (settings_.instrument_margin_px >= 0) {
      excluded = instrumentMask(belief_->model(), belief_->data(), instrument_geoms_,
                                d.believed_cameras[v], settings_.instrument_margin_px);
    }
    d.excluded[v] = excluded;
    const NeedleMasks in_window =
        segmentNeedle(d.frames[v].rgb(windows[v]), colours_, segmentation,
                      excluded.empty() ? cv::Mat() : excluded(windows[v]));
    NeedleMasks& masks = d.masks[v];
    masks.wire = cv::Mat::zeros(settings_.height, settings_.width, CV_8U);
    masks.tip = cv::Mat::zeros(settings_.height, settings_.width, CV_8U);
    in_window.wire.copyTo(masks.wire(windows[v]));
    in_window.tip.copyTo(masks.tip(windows[v]));
    masks.wire_pixels = in_window.wire_pixels;
    masks.tip_pixels = in_window.tip_pixels;
    views.push_back(
        makeViewEvidence(masks, cameras[v], excluded, margin, settings_.fit.samples_per_view));
  }

  NeedleObservation o;
  d.fit = NeedleFit{};
  if (d.masks[0].wire_pixels == 0 || d.masks[1].wire_pixels == 0) {
    const bool left = d.masks[0].wire_pixels == 0, right = d.masks[1].wire_pixels == 0;
    o.confidence = 0.0;
    o.lost = true;
    o.why = std::string("needle not seen in ") + (left ? "endo_left" : "") +
            (left && right ? " and " : "") + (right ? "endo_right" : "");
    d.vision_s += util::secondsSince(t1);
    d.vision_cpu_s += util::threadCpuSeconds() - cpu1;
    return o;
  }
  util::Rng fit_rng(fit_seed_);
  d.fit = fitNeedle(views, shape_, seeds, fit_settings_, fit_rng, prior);
  d.views = views;
  o.confidence = d.fit.confidence;
  o.lost = d.fit.lost;
  if (o.lost) {
    char why[160];
    std::snprintf(why, sizeof(why),
                  "poor fit: confidence %.2f (%.0f%% of the arc on the masks, %.0f%% of the "
                  "masks explained)",
                  d.fit.confidence, 100.0 * d.fit.support, 100.0 * d.fit.explained);
    o.why = why;
  }
  d.vision_s += util::secondsSince(t1);
  d.vision_cpu_s += util::threadCpuSeconds() - cpu1;
  return o;
}

}  // namespace needlebench::vision
