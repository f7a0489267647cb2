// A needle tracker that looks: at every observation it renders the stereo endoscope (endo_left,
// endo_right) off-screen from the current physics state, applies the camera realism knobs,
// segments the needle by colour, fits the known arc's 6-DoF pose to both images
// (fitNeedle) and reports it in the robot (world) frame through the camera-to-robot
// (hand-eye) transform it believes, which is off by a calibration error drawn once per tracker.
//
// Each tracker renders through a render::RenderRig (GL context, renderer, scratch copy of the
// world's state): its own, made on the first observation in the thread that observes, or one a
// worker shares among its trials' trackers. A context is current on one thread at a time; the
// rig makes its own current before each render. The tracker never changes the simulated needle.
//
// Draws from the generator passed in, in this order: at construction the hand-eye error (seven
// standard normals: axis 3, angle, translation 3, whatever the sigmas, so that the draws that
// follow do not depend on them) and one 64-bit seed of the fit's generator; per observation,
// each view's image noise (one draw each, only when noise is on). The particle filter restarts
// from that seed at every fit, so that an estimate is a function of the images and the seeds
// alone: with the noise off, the same scene and hint give the same estimate.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <mujoco/mujoco.h>

#include "render/image_effects.hpp"
#include "render/render_rig.hpp"
#include "render/renderer.hpp"
#include "sim/scene.hpp"
#include "util/timing.hpp"
#include "vision/instrument_mask.hpp"
#include "vision/needle_fit.hpp"
#include "vision/needle_segmentation.hpp"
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
  render::ImageEffects effects;  // blur and sensor noise of both views
  // The needle's surface when rendered: a polished steel wire's highlights. Empty: the scene's.
  std::optional<render::SurfaceFinish> needle_finish;
  // Camera-to-robot calibration error, drawn once per tracker: a rotation of N(0, sigma) about
  // a uniformly random axis and N(0, sigma) along each axis of the left camera.
  double hand_eye_sigma_rotation = 0.0;     // rad
  double hand_eye_sigma_translation = 0.0;  // m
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
  // Renders through `rig` (e.g. the worker's, shared by its trials' trackers and used from that
  // worker's thread only) instead of making its own GL context on the first observation.
  StereoTracker(const StereoTrackerSettings& settings, const geometry::NeedleShape& shape,
                util::Rng& rng, std::shared_ptr<render::RenderRig> rig);
  StereoTracker(const StereoTracker&) = delete;
  StereoTracker& operator=(const StereoTracker&) = delete;

  // track() without a hint; the estimate even when the track is lost.
  geometry::Pose observe(const sim::World& world) override;
  // Seeds the fit with, in turn, the hint's prior, the last estimate carried along with the
  // holding arm's tool tip, and the last estimate as it was; with none of them, from the images
  // alone.
  NeedleObservation track(const sim::World& world, const TrackingHint& hint = {}) override;

  // One look, seeded from `seeds` (guesses of world_T_needle, best first) and with `prior` (in
  // the world) in the fit's cost; the estimate even when lost (with nothing to fit: the first
  // seed, or the identity). Leaves track()'s memory of the last estimate alone: for trackers
  // that keep their own (vision::FusedTracker).
  NeedleObservation look(const sim::World& world, const std::vector<geometry::Pose>& seeds,
                         const std::optional<geometry::Pose>& prior);

  // Forgets the last estimate (e.g. before an unrelated scene); the next observation starts from
  // the hint or the images alone.
  void forget() {
    last_world_.reset();
    last_arm_ = -1;
  }

  const StereoObservationDetail& lastDetail() const { return detail_; }
  // Left camera's believed pose times its true one's inverse: the calibration error.
  const geometry::Pose& handEyeError() const { return hand_eye_error_; }

 private:
  // The rig ready for this world (state copied in) with this tracker's surface finishes.
  render::Renderer& prepareRenderer(const sim::World& world);
  // Renders `windows` of both views, segments and fits; fills detail_. `cameras` are in the fit
  // frame (the believed left camera's).
  NeedleObservation lookAndFit(const sim::World& world, render::Renderer& renderer,
                               const std::array<cv::Rect, 2>& windows,
                               const std::array<render::PinholeCamera, 2>& cameras,
                               const std::vector<geometry::Pose>& seeds,
                               const std::optional<geometry::Pose>& prior,
                               util::WallClock::time_point t0);

  StereoTrackerSettings settings_;
  geometry::NeedleShape shape_;
  util::Rng& rng_;
  geometry::Pose hand_eye_error_ = geometry::Pose::Identity();  // left_true_T_left_believed
  std::uint64_t fit_seed_ = 0;  // the particle filter's generator starts here at every fit

  // Last good estimate: in the world, and relative to the holding arm's tool tip.
  std::optional<geometry::Pose> last_world_;
  int last_arm_ = -1;
  std::optional<geometry::Pose> last_tip_T_needle_;  // against the believed holding tip

  std::shared_ptr<render::RenderRig> rig_;
  const mjModel* model_ = nullptr;  // the model the indices below belong to
  // The arms as the robot believes them (readings through the nominal model) for the mask.
  std::unique_ptr<BelievedArms> belief_;
  std::array<int, 2> camera_ids_{};
  std::vector<int> instrument_geoms_;
  NeedleColours colours_;
  NeedleFitSettings fit_settings_;  // settings_.fit with the model's needle pieces
  double nominal_depth_ = 0.13;     // m, endoscope to workspace centre
  StereoObservationDetail detail_;
};

}  // namespace needlebench::vision
