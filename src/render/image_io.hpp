// Writing rendered frames to image files.
#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace needlebench::render {

// Writes an RGB (R G B order) CV_8UC3 image; the format follows the extension (.png, .jpg, ...).
// Throws util::InputError naming the path when it cannot be written.
void writePng(const std::string& path, const cv::Mat& rgb);

enum class DepthPngFormat {
  // 16-bit grey, one unit = 1 mm of depth along the optical axis (the ROS / RealSense
  // convention); 0 means no surface (background or beyond 65.535 m). Lossless to 1 mm.
  kMillimetres16,
  // 8-bit grey for looking at: the nearest surface white (255), the farthest dark grey (32),
  // linear in depth between them; background black. Not metric.
  kVisual8,
};

// Writes a CV_32F metric depth image (render::Frame::depth).
void writeDepthPng(const std::string& path, const cv::Mat& depth,
                   DepthPngFormat format = DepthPngFormat::kMillimetres16);

// The images writeDepthPng writes, for callers that encode them differently (e.g. video).
cv::Mat depthToMillimetres16(const cv::Mat& depth);
cv::Mat depthToVisual8(const cv::Mat& depth);

}  // namespace needlebench::render
