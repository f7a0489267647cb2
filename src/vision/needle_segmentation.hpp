// Segmentation of the needle in an endoscope frame by colour: the wire is light grey and
// unsaturated, the geoms of its last segment (the tip end of the arc) are a blue point. The
// colours are read from the model (geom_rgba), so a scene that paints the needle differently
// segments with its own colours.
#pragma once

#include <array>
#include <vector>

#include <mujoco/mujoco.h>
#include <opencv2/core.hpp>

#include "sim/world.hpp"

namespace needlebench::vision {

// RGB in [0, 1].
using Colour = std::array<double, 3>;

struct NeedleColours {
  Colour body{0.85, 0.85, 0.9};
  Colour tip{0.85, 0.85, 0.9};
  // Whether the tip's hue stands out from the body's: without it the fit cannot tell the
  // needle's two ends apart (the 180 degree ambiguity of the symmetric arc).
  bool distinctTip() const;
};

// The seam between scene and tracker: the point's cone (the mesh geom of the needle's last
// segment body, needle_seg{segments-1}, covering sim::needlePointArc at the arc's tip end) is the
// tip, or every geom of that body in a scene without one; the body colour is the first
// segment's.
std::vector<int> tipSegmentGeoms(const mjModel* m, const sim::SceneIndex& index);
NeedleColours needleColours(const mjModel* m, const sim::SceneIndex& index);

struct SegmentationSettings {
  // Body: grey pixels, unsaturated and bright enough (HSV saturation and value in [0, 1]).
  // Tissue is saturated (~0.36), the instrument shafts dark.
  double max_body_saturation = 0.2;
  double min_body_value = 0.4;
  // Tip: hue within this many degrees of the tip colour's, at least this saturated and bright.
  double tip_hue_tolerance_deg = 25.0;
  double min_tip_saturation = 0.3;
  double min_tip_value = 0.15;
  // Expected width of the wire in pixels. Bright regions too wide to be wire (wider than
  // `max_width_factor` times this: glare, instrument bodies) are removed. <= 0 keeps them.
  double wire_width_px = 0.0;
  double max_width_factor = 2.5;
  // Connected pieces smaller than this many pixels (noise speckle) are dropped.
  int min_component_px = 6;
};

struct NeedleMasks {
  cv::Mat wire;  // CV_8U, 255 on needle pixels (body and tip)
  cv::Mat tip;   // CV_8U, 255 on tip pixels (a subset of wire)
  int wire_pixels = 0;
  int tip_pixels = 0;
};

// Segments an RGB (R G B order) CV_8UC3 frame. Pixels where `excluded` (CV_8U, same size, may be
// empty) is nonzero are never needle: parts of the instruments projected from the kinematics.
NeedleMasks segmentNeedle(const cv::Mat& rgb, const NeedleColours& colours,
                          const SegmentationSettings& settings, const cv::Mat& excluded = {});

}  // namespace needlebench::vision
