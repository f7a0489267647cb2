// A needle tracker that looks: at every observation it asks its SensorView for the stereo
// endoscope's images (endo_left, endo_right) of the current state, applies the camera realism
// knobs, segments the needle by colour, fits the known arc's 6-DoF pose to both images
// (fitNeedle) and reports it in the robot (world) frame through the camera-to-robot (hand-eye)
// transform the view says the robot believes (the runner's calibration error included).
//
// The view renders (through the runner's render::RenderRig, or its own); the tracker never sees
// the physics state and never changes the simulated needle.
//
// Draws from the generator passed in, in this order: at construction one 64-bit seed of the
// fit's generator; per observation, each view's image noise (one draw each, only when noise is
// on). (The hand-eye error that the tracker drew itself before it was given a view, seven draws
// before the seed, is now the runner's: experiment::makeTracker draws it from the same stream
// first, so that a trial's draws are unchanged.) The particle filter restarts from that seed at
// every fit, so that an estimate is a function of the images and the seeds alone: with the noise
// off, the same scene and hint give the same estimate.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <mujoco/mujoco.h>

#include "render/image_effects.hpp"
#include "render/renderer.hpp"
#include "sim/scene.hpp"
#include "util/timing.hpp"
#include "vision/instrument_mask.hpp"
#include "vision/needle_fit.hpp"
#include "vision/needle_segmentation.hpp"
#include "vision/sensor_view.hpp"
#include "vision/tracker.hpp"

namespace needlebench::vision {

struct StereoTrackerSettings {
  int width = 640;  // rendered resolution of each view
  int height = 480;
  // Anti-aliasing of the rendered frames: multisamples, -1 keeps the model's (4). Costs ~3x the
  // frame in software GL.
  int multisamples = 0;
  // Shadows of the instruments and needle on the table; costly in software GL (~5 ms a view).
  bool shadows = false;
  // Facets of the rendered capsules, cylinders and spheres around and along their axis
  // (render::RenderOptions::slices, stacks; 0: the model's 28 and 16). At 16 x 8
  // a wire 2 px across is a polygon within 0.04 px of its circle; the windows' renders cost
  // 2.4x less.
  int render_slices = 28;
  int render_stacks = 6;
  render::ImageEffects effects;  // blur and sensor noise of both views
  // The needle's surface when rendered: a polished steel wire's highlights. Empty: the scene's.
  std::optional<render::SurfaceFinish> needle_finish;
  // Blank out the instruments' wrists and jaws before segmenting, where the robot believes them
  // (joint readings through the nominal kinematics and bases, vision/instrument_mask.hpp);
  // grown by this many pixels. < 0: do not.
  int instrument_margin_px = 3;
  // Render and segment only around the seeds' projections, grown by this many pixels (the whole
  // image when there are no seeds or the track is lost there). < 0: always the whole image.
  int window_margin_px = 40;
  SegmentationSettings segmentation;  // wire_width_px is set per observation
  NeedleFitSettings fit;

  // Throws std::invalid_argument naming the field.
  void validate() const;
};

// What one observation took and saw, for benchmarks, overlays and tests.
struct StereoObservationDetail {
  // Wall time of the renders and image effects, and of segmentation, distance maps and fit
  // (over both attempts when the windowed one was lost); the latter's CPU time on this thread.
  double render_s = 0.0;
  double vision_s = 0.0;
  double vision_cpu_s = 0.0;
  // CPU time of the renders and image effects, of every thread of the process (software GL
  // rasterizes on threads of its own).
  double render_cpu_s = 0.0;
  // What the tracker saw (effects applied), full size; black beyond the rendered windows.
  std::array<render::Frame, 2> frames;
  std::array<cv::Rect, 2> windows;
  std::array<NeedleMasks, 2> masks;
  std::array<cv::Mat, 2> excluded;  // instrument masks (empty when not masking)
  std::array<render::PinholeCamera, 2> believed_cameras;  // in the world, hand-eye error included
  std::vector<ViewEvidence> views;  // what the fit saw, in the left camera frame
  NeedleFit fit;                    // in the left camera frame
};

class StereoTracker : public NeedleTracker {
 public:
  StereoTracker(const StereoTrackerSettings& settings, const geometry::NeedleShape& shape,
                util::Rng& rng);
  StereoTracker(const StereoTracker&) = delete;
  StereoTracker& operator=(const StereoTracker&) = delete;

  // track() without a hint; the estimate even when the track is lost.
  geometry::Pose observe(const SensorView& view) override;
  // Seeds the fit with, in turn, the hint's prior, the last estimate carried along with the
  // holding arm's tool tip, and the last estimate as it was; with none of them, from the images
  // alone.
  NeedleObservation track(const SensorView& view, const TrackingHint& hint = {}) override;

  // One look, seeded from `seeds` (guesses of world_T_needle, best first) and with `prior` (in
  // the world) in the fit's cost; the estimate even when lost (with nothing to fit: the first
  // seed, or the identity). Leaves track()'s memory of the last estimate alone: for trackers
  // that keep their own (vision::FusedTracker).
  NeedleObservation look(const SensorView& view, const std::vector<geometry::Pose>& seeds,
                         const std::optional<geometry::Pose>& prior);

  // Forgets the last estimate (e.g. before an unrelated scene); the next observation starts from
  // the hint or the images alone.
  void forget() {
    last_world_.reset();
    last_arm_ = -1;
  }

  const StereoObservationDetail& lastDetail() const { return detail_; }

 private:
  // What this tracker asks the view for.
  RenderRequest request() const;
  // The nominal scene's masks, colours and depth, when the view's scene is new to it.
  void prepareScene(const SensorView& view);
  // Renders `windows` of both views, segments and fits; fills detail_. `cameras` are in the fit
  // frame (the believed left camera's).
  NeedleObservation lookAndFit(const SensorView& view, const std::array<cv::Rect, 2>& windows,
                               const std::array<render::PinholeCamera, 2>& cameras,
                               const std::vector<geometry::Pose>& seeds,
                               const std::optional<geometry::Pose>& prior,
                               util::WallClock::time_point t0);

  StereoTrackerSettings settings_;
  geometry::NeedleShape shape_;
  util::Rng& rng_;
  std::uint64_t fit_seed_ = 0;  // the particle filter's generator starts here at every fit

  // Last good estimate: in the world, and relative to the holding arm's tool tip.
  std::optional<geometry::Pose> last_world_;
  int last_arm_ = -1;
  std::optional<geometry::Pose> last_tip_T_needle_;  // against the believed holding tip

  const sim::SceneModel* scene_ = nullptr;  // the nominal scene the indices below belong to
  // The arms as the robot believes them (readings through the nominal model) for the mask.
  std::unique_ptr<BelievedArms> belief_;
  std::vector<int> instrument_geoms_;
  NeedleColours colours_;
  NeedleFitSettings fit_settings_;  // settings_.fit with the model's needle pieces
  double nominal_depth_ = 0.13;     // m, endoscope to workspace centre
  StereoObservationDetail detail_;
};

}  // namespace needlebench::vision
