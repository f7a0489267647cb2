// 2-D overlays of needle poses on rendered frames: the projected arc as a thin contour, its tip
// end marked, so that a tracker's estimate reads beside the true needle and the planned ghost.
#pragma once

#include <opencv2/core.hpp>

#include "geometry/needle_arc.hpp"
#include "geometry/pose.hpp"
#include "render/camera.hpp"

namespace needlebench::render {

// Draws the arc of the needle at world_T_needle as seen by `camera` onto an RGB frame of the
// camera's size (anti-aliased polyline; the last segment, the tip end, drawn thicker and ended
// with a dot). Parts behind the camera are left out. rgb_colour is in R G B order.
void drawNeedleContour(cv::Mat& rgb, const PinholeCamera& camera,
                       const geometry::NeedleShape& shape, const geometry::Pose& world_T_needle,
                       const cv::Scalar& rgb_colour, int thickness = 1);

}  // namespace needlebench::render
