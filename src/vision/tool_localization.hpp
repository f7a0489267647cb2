// Tool localization: where each arm's instrument really is, from the endoscope images, as one
// lumped rigid correction per arm (the lumped-error trackers of the literature: Richter et al.,
// TRO 2021, one 6-DoF transform absorbing the hand-eye error and every joint error before the
// visible part; here it absorbs the wrist offsets too, to first order about the tool tip).
//
//   left_T_tool_seen = correction * left_T_tool_believed
//
// in the left endoscope camera's frame, where left_T_tool_believed is the joint readings through
// the nominal kinematics on the nominal base, seen from where the robot believes the camera is
// (the SensorView's believed cameras: the same hand-eye error as the needle tracker's). In the
// world as the robot knows it (the frame its needle estimates are in) the tool is then
// worldCorrection(arm) * believed: the corrected tool tip.
//
// A look renders both views (the same image knobs as the needle tracker), segments the
// instruments by colour (grey steel and black shaft on tissue: low chroma; the needle's wire
// too, which the robust cost copes with), takes the signed distance to the segmented
// silhouettes' boundary, and fits each arm's correction by Levenberg-Marquardt: the silhouette
// contour of the arm's believed geoms (shaft, wrist, clevis, jaw blades; capsules' tangent lines
// and caps, boxes' hull edges, both views) should lie on that boundary, with a robust (Huber,
// truncated) cost, coarse to fine (the truncation 4x, 2x, 1x), a Gaussian prior on the correction,
// and the contour parts that the arm hides itself or that the other arm covers left out. Besides
// the rigid correction the fit has the wrist pitch and yaw offsets (a rigid transform cannot bend
// the wrist); they are folded into the tool frame's lumped correction at the look's joints.
//
// Accuracy (needlebench bench --tools 30, clean 640x480 images): median residual tool-tip error
// 0.13 / 0.32 / 0.46 / 0.53 / 0.78 mm at 0 / 0.5 / 1 / 2 / 3 mm of calibration error (p95 up to
// 2.5 mm at 2-3 mm: a fit caught in a wrong minimum); 0.05-0.15 mm of it across the camera's axis,
// the rest along it: depth comes from the silhouettes' size (the 8 mm shaft is ~50 px wide at
// 13 cm, 0.35 px per mm) and the 5 mm stereo baseline (0.2 px per mm), so a tenth of a pixel of
// bias in the segmented boundary is a millimetre. With image noise 10 and blur 1.2 px the depth
// error grows to 1.3-2.6 mm (the chroma threshold sits off the blurred edge's middle; across the
// axis 0.2-0.6 mm).
//
// It learns the arms only from the SensorView's images, believed cameras and joint and jaw
// readings (the nominal model posed at them, vision/instrument_mask.hpp).
//
// Draws: per look, each view's image noise (one draw each, only when noise is on), from the
// generator passed in; nothing else.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "geometry/pose.hpp"
#include "render/camera.hpp"
#include "render/image_effects.hpp"
#include "sim/world.hpp"
#include "util/seed.hpp"
#include "vision/instrument_mask.hpp"
#include "vision/sensor_view.hpp"

namespace needlebench::vision {

struct ToolLocalizationSettings {
  int width = 640;  // rendered resolution of each view (the needle tracker's)
  int height = 480;
  int multisamples = 0;
  bool shadows = false;
  render::ImageEffects effects;  // blur and sensor noise of both views
  // The needle's surface as rendered (the needle tracker's); empty: the scene's.
  std::optional<render::SurfaceFinish> needle_finish;
  // The first look's prior on the correction (1 sigma, per axis; rotation about the believed
  // tool tip), and the drift allowed between looks.
  double prior_sigma_position = 0.005;  // m
  double prior_sigma_rotation = 0.05;   // rad
  double process_sigma_position = 0.001;
  double process_sigma_rotation = 0.01;
  // The same of the wrist pitch and yaw offsets (rad), fitted with the rigid correction and
  // folded into it at the look's configuration.
  double prior_sigma_wrist = 0.05;
  double process_sigma_wrist = 0.01;
  // A look whose fit leaves the tool tip's 1-sigma above this (m) does not update the arm (a
  // tool mostly out of view or hidden).
  double max_sigma_tip = 0.0005;
  // Instrument pixels: chroma (max - min channel) at most this fraction of the brightest
  // channel, plus 3 grey levels; then opened and closed with a disc this wide (px; <= 1: not),
  // which removes specks and fills pinholes. The needle's wire (~4-5 px) stays: wider openings
  // take the jaw blades (0.8 mm thick) with it and bias the fit (measured).
  double max_chroma = 0.2;
  int open_px = 3;
  // The segmented silhouettes come out this much (px) wider than the geoms' projections: added
  // to the signed distance. Calibrated with needlebench bench --tools 8 (0 / 0.1 / 0.15 / 0.2 /
  // 0.3 px: median residual at 3 mm of calibration error 0.98 / 0.53 / 0.59 / 0.51 / 0.47 mm, at
  // 0.5 mm 0.46 / 0.31 / 0.19 / 0.17 / 0.46 mm, exact 0.20 / 0.14 / 0.22 / 0.35 / 0.81 mm); the
  // silhouettes' size is the depth cue, so a tenth of a pixel matters.
  double boundary_bias_px = 0.1;
  double pixel_sigma = 1.0;  // px, of a contour point's distance to the boundary
  double huber_px = 1.5;     // robust cost: quadratic below, linear above ...
  double truncate_px = 8.0;  // ... constant beyond (an occluded or unmatched contour point)
  double spacing_px = 3.0;   // between contour points
  int iterations = 12;       // Levenberg-Marquardt
  int min_points = 60;       // of both views; fewer: the arm is not localized at this look
  // Contour points closer than this to where the other arm is (grown) are left out.
  int other_arm_margin_px = 4;
  // Weight of a contour point against its distance from the tool tip (m): 1 / (1 + (d/L)^2),
  // so that the lumped correction fits the distal part best. <= 0: all weigh 1.
  double tip_weight_length = 0.1;

  // Throws std::invalid_argument naming the field.
  void validate() const;
};

// One arm's estimate.
struct ToolEstimate {
  // left_T_tool_seen * left_T_tool_believed^-1 (identity until the first localized look).
  geometry::Pose correction = geometry::Pose::Identity();
  bool localized = false;  // at least one look localized it
  // The last look: contour points used (both views), their RMS distance to the boundary (px),
  // the 1-sigma of the tool tip from the fit (m, largest axis), and why not, when not.
  int points = 0;
  double rms_px = 0.0;
  double sigma_tip = 0.0;
  std::string why;
};

// What one look took and saw, for the bench, overlays and tests.
struct ToolLookDetail {
  double render_s = 0.0;          // wall time of the renders and image effects
  double fit_s = 0.0;             // wall time of segmentation, distance maps and fits
  double fit_cpu_s = 0.0;         // CPU time of the same on this thread
  std::array<cv::Mat, 2> frames;  // RGB, effects applied
  std::array<cv::Mat, 2> masks;   // the segmented instruments (CV_8U, 255)
  // Per arm and view: the fitted model's contour points that counted (px).
  std::array<std::array<std::vector<cv::Point2f>, 2>, sim::kArms> contours;
};

// The instrument pixels of an RGB frame (see ToolLocalizationSettings::max_chroma), with
// structures thinner than `thin_px` (the needle's wire) opened away.
cv::Mat segmentInstruments(const cv::Mat& rgb, double max_chroma, int thin_px);

class ToolLocalizer {
 public:
  // The tools are corrected in the frame the view's believed cameras put the world in: the one
  // the needle tracker reports the needle in, given the same view.
  ToolLocalizer(const ToolLocalizationSettings& settings, util::Rng& rng);
  ToolLocalizer(const ToolLocalizer&) = delete;
  ToolLocalizer& operator=(const ToolLocalizer&) = delete;

  // One look: both views of the current state from `view`, and both arms localized in them.
  void localize(const SensorView& view);
  // The same from frames already rendered (RGB, full size, effects applied), the cameras where
  // the robot believes them (world frame, hand-eye error included), the nominal scene and the
  // readings: nothing of the true world.
  void localizeFrames(const std::array<cv::Mat, 2>& rgb,
                      const std::array<render::PinholeCamera, 2>& believed_cameras,
                      const sim::SceneModel& nominal, const ArmReadings& readings);

  const ToolEstimate& estimate(int arm) const { return estimates_[static_cast<std::size_t>(arm)]; }
  // The correction in the world as the robot knows it: the seen tool is worldCorrection * the
  // believed one (world_T_tool). Identity until the arm is localized.
  geometry::Pose worldCorrection(int arm) const;
  const ToolLookDetail& lastDetail() const { return detail_; }
  const ToolLocalizationSettings& settings() const { return settings_; }

 private:
  ToolLocalizationSettings settings_;
  util::Rng& rng_;
  std::unique_ptr<BelievedArms> belief_;
  const mjModel* belief_of_ = nullptr;                        // the nominal model belief_ copies
  geometry::Pose world_T_left_ = geometry::Pose::Identity();  // believed, at the last look
  std::array<ToolEstimate, sim::kArms> estimates_;
  // The filter's state per arm: the rigid correction and the wrist pitch and yaw offsets.
  std::array<geometry::Pose, sim::kArms> rigid_{geometry::Pose::Identity(),
                                                geometry::Pose::Identity()};
  std::array<Eigen::Vector2d, sim::kArms> wrist_{Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  ToolLookDetail detail_;
};

}  // namespace needlebench::vision
