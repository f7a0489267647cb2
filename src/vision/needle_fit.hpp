// Fitting the 6-DoF pose of the known needle arc (radius, arc angle, wire diameter) to its
// segmentation in one or more calibrated views.
//
// The model is a set of points along the arc (those of the last segment marked as the tip),
// projected with each view's pinhole camera. The cost, per view, is a truncated chamfer term
// (each model point's signed distance to the wire mask's centreline, read from a
// cv::distanceTransform; tip points against the tip mask) plus a coverage term that keeps the
// fit from shrinking or sliding along the wire: each centreline pixel of the masks is pulled
// toward the projected model. A small particle filter around the seeds (or, without seeds,
// around random orientations at the triangulated centroid of the masks) finds the basin;
// cv::LMSolver refines it. The 180 degree ambiguity of the symmetric arc is settled by the tip
// term: the pose turned end for end is refined too and the cheaper one is kept.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "geometry/needle_arc.hpp"
#include "geometry/pose.hpp"
#include "render/camera.hpp"
#include "util/seed.hpp"
#include "vision/needle_segmentation.hpp"

namespace needlebench::vision {

// Points along the needle in the needle frame: `wire` spans it base to tip, `tip` its point
// (the last sim::needlePointArc of the arc). With `as_drawn` the points lie
// on the simulation's pieces (sim::needleContactPieces: sub-capsules, then the point's cone
// along its chord), each with the drawn width there as a fraction of the wire's; otherwise on
// the true arc at full width.
struct NeedleModelPoints {
  std::vector<geometry::Vec3> wire;
  std::vector<geometry::Vec3> tip;
  std::vector<double> wire_width;  // per point: the drawn width over the wire's, in [0, 1]
  std::vector<double> tip_width;
  geometry::Vec3 centroid = geometry::Vec3::Zero();  // of the wire points
};
NeedleModelPoints sampleNeedle(const geometry::NeedleShape& shape, int wire_points, int tip_points,
                               bool as_drawn = false);

// The pose turned end for end: the arc maps onto itself with base and tip swapped (a half turn
// about the arc's axis of symmetry in the needle plane).
geometry::Pose flipNeedle(const geometry::Pose& world_T_needle, const geometry::NeedleShape& shape);

// The pose whose plane is tilted the other way about the line of sight from `eye` through the
// arc's centroid (centroid_local, in the needle frame), through the same angle: in an
// orthographic view both project onto the same pixels (the two-fold ambiguity of a circle's
// image); perspective and stereo disparity tell them apart.
geometry::Pose mirrorNeedle(const geometry::Pose& fit_T_needle,
                            const geometry::Vec3& centroid_local, const geometry::Vec3& eye);

// What one camera saw, ready for the fit. Distance maps cover `roi` only (around the mask);
// beyond it a model point counts as far from the needle.
struct ViewEvidence {
  render::PinholeCamera camera;  // world_T_camera is the camera's pose in the fit frame
  cv::Rect roi;                  // part of the image the distance maps cover; empty: nothing seen
  cv::Mat wire_distance;         // CV_32F, signed distance (px) to the wire mask's edge, < 0 inside
  cv::Mat tip_distance;          // the same for the tip mask; empty when the tip is not told apart
  cv::Mat excluded;  // CV_8U full frame, nonzero where instruments hide the view; may be empty
  std::vector<Eigen::Vector2d> wire_samples;  // centreline pixels (pixel centre coordinates)
  std::vector<Eigen::Vector2d> tip_samples;
  // Measured half widths of the masks (median distance from centreline to edge), px.
  double wire_half_width_px = 0.0;
  double tip_half_width_px = 0.0;
  int wire_pixels = 0;
};

// `margin_px` of image around the mask get distances (at least the fit's truncation); at most
// `max_samples` centreline pixels of each mask are kept, evenly spread. The distance maps are
// smoothed by a Gaussian of `smoothing_px` (0: not).
ViewEvidence makeViewEvidence(const NeedleMasks& masks, const render::PinholeCamera& camera,
                              const cv::Mat& excluded, int margin_px, int max_samples,
                              double smoothing_px = 1.0);

struct NeedleFitSettings {
  int wire_points = 48;  // model points along the arc
  // The model follows the needle as the simulation draws it (see sampleNeedle) rather than
  // the true arc: an 18 degree chord sits 0.15 mm inside the arc, and the point's cone thins
  // to nothing; fitted as a full-width arc these read as ~1 mm of depth error.
  bool as_drawn = true;
  int tip_points = 8;         // model points on the tip segment
  int samples_per_view = 96;  // centreline pixels per mask for the coverage term
  // Particle filter: rounds of weigh, resample and jitter, the jitter shrinking each round.
  int particles = 24;
  int filter_rounds = 3;
  double seed_sigma_position = 0.002;  // m, first round's jitter about the seeds
  double seed_sigma_rotation = 0.12;   // rad
  double round_shrink = 0.5;
  int acquisition_particles = 384;            // without seeds: random orientations at the centroid
  double acquisition_sigma_position = 0.004;  // m, about the centroid, and the jitter after
  double acquisition_sigma_rotation = 0.4;    // rad, jitter after the first round
  int lm_iterations = 20;
  // LM runs from this many of the cheapest particles that differ by more than the distances
  // below; the cheapest result wins.
  int refine_starts = 3;
  double distinct_position = 0.001;  // m
  double distinct_rotation = 0.05;   // rad
  // A result turned more than this from every seed must cost `far_margin` less (relative) than
  // the best one near them to be kept.
  double seed_trust_rotation = 0.6;  // rad
  double far_margin = 0.15;
  // The prior's sigmas (of its arc centroid and its orientation): broad, so that it decides
  // only what the images leave open.
  double prior_sigma_position = 0.01;  // m
  double prior_sigma_rotation = 0.5;   // rad
  double truncation_px = 8.0;          // chamfer residuals are capped here (occlusion, clutter)
  // LM runs first with residuals capped here (a wider basin), then with truncation_px.
  double coarse_truncation_px = 24.0;
  double coverage_weight = 1.0;  // coverage term against the chamfer term
  double tip_weight = 1.5;       // tip chamfer and tip coverage against the wire's
  // Confidence: the fraction of model points within this of the mask, of centreline pixels
  // within it of the model, and of the tip's visible points on the tip mask, whichever is
  // smallest, averaged over the views. Below `lost_below` the track is lost.
  double inlier_px = 1.5;
  double lost_below = 0.5;
  double pixel_sigma = 0.5;  // px, for the predicted deviations
};

struct NeedleFit {
  geometry::Pose pose = geometry::Pose::Identity();  // fit_T_needle
  double cost = 0.0;                                 // 0.5 * sum of squared weighted residuals
  double confidence = 0.0;                           // in [0, 1]
  bool lost = true;
  double support = 0.0;    // mean over views of the model points on the mask
  double explained = 0.0;  // mean over views of the centreline pixels near the model
  // Predicted standard deviations of the circle centre along the first view's depth axis and
  // across it, and of the orientation, for independent pixel noise of `pixel_sigma`.
  double sigma_depth = 0.0;     // m
  double sigma_lateral = 0.0;   // m
  double sigma_rotation = 0.0;  // rad
  int evaluations = 0;          // cost evaluations (particles, LM)
  bool flipped = false;         // the end-for-end pose won over the seeds' orientation
  bool mirrored = false;        // the mirror pose (mirrorNeedle) won
};

// Fits the needle. `seeds` are guesses of fit_T_needle to start from (previous estimate,
// prior); without any, it starts from the masks alone. `prior`, when given, also enters the cost
// as a broad Gaussian (prior_sigma_*): it keeps a needle mostly out of sight from being fitted
// far away or turned over. Every random draw comes from `rng`.
NeedleFit fitNeedle(const std::vector<ViewEvidence>& views, const geometry::NeedleShape& shape,
                    const std::vector<geometry::Pose>& seeds, const NeedleFitSettings& settings,
                    util::Rng& rng, const std::optional<geometry::Pose>& prior = std::nullopt);

// Confidence and support of a given pose, as fitNeedle reports them (e.g. of the truth).
NeedleFit scoreNeedle(const std::vector<ViewEvidence>& views, const geometry::NeedleShape& shape,
                      const geometry::Pose& pose, const NeedleFitSettings& settings);

}  // namespace needlebench::vision
