#include "render/needle_overlay.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "sim/scene.hpp"

namespace needlebench::render {
namespace {

// Sub-pixel precision of the drawn polyline (cv::polylines' shift).
constexpr int kShift = 4;
constexpr double kScale = 1 << kShift;
constexpr int kContourPoints = 60;  // 3 deg apart on the 180 deg needle

}  // namespace

void drawNeedleContour(cv::Mat& rgb, const PinholeCamera& camera,
                       const geometry::NeedleShape& shape, const geometry::Pose& world_T_needle,
                       const cv::Scalar& rgb_colour, int thickness) {
  const int n = kContourPoints;
  // The point's stretch (sim::needlePointArc) is drawn thicker, as the tracker tells it apart.
  const int tip_start = static_cast<int>(
      std::floor(n * (shape.arc - sim::needlePointArc(shape)) / std::max(shape.arc, 1e-12)));
  std::vector<std::optional<cv::Point>> pixels;
  for (int i = 0; i <= n; ++i) {
    const double phi = shape.arc * i / n;
    const auto uv = camera.project(world_T_needle * geometry::arcFrame(shape, phi).translation());
    if (uv) {
      pixels.emplace_back(cv::Point(static_cast<int>(std::lround(uv->x() * kScale)),
                                    static_cast<int>(std::lround(uv->y() * kScale))));
    } else {
      pixels.emplace_back(std::nullopt);
    }
  }
  for (int i = 0; i < n; ++i) {
    if (!pixels[static_cast<std::size_t>(i)] || !pixels[static_cast<std::size_t>(i + 1)]) continue;
    const int width = i >= tip_start ? thickness + 1 : thickness;
    cv::line(rgb, *pixels[static_cast<std::size_t>(i)], *pixels[static_cast<std::size_t>(i + 1)],
             rgb_colour, width, cv::LINE_AA, kShift);
  }
  if (pixels.back()) {
    cv::circle(rgb, *pixels.back(), static_cast<int>((thickness + 2) * kScale), rgb_colour,
               cv::FILLED, cv::LINE_AA, kShift);
  }
}

}  // namespace needlebench::render
