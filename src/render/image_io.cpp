#include "render/image_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "util/error.hpp"

namespace needlebench::render {
namespace {

void write(const std::string& path, const cv::Mat& image) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    // OpenCV throws for an unknown extension; report it as the user's input.
    throw util::InputError(path + ": cannot write image (" + e.err + ")");
  }
  if (!ok) throw util::InputError(path + ": cannot write image");
}

}  // namespace

void writePng(const std::string& path, const cv::Mat& rgb) {
  if (rgb.type() != CV_8UC3) throw std::invalid_argument("writePng: expected a CV_8UC3 image");
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);  // imwrite expects OpenCV's BGR order
  write(path, bgr);
}

cv::Mat depthToMillimetres16(const cv::Mat& depth) {
  if (depth.type() != CV_32F) throw std::invalid_argument("depth image must be CV_32F");
  cv::Mat out(depth.rows, depth.cols, CV_16U);
  for (int r = 0; r < depth.rows; ++r) {
    const float* in = depth.ptr<float>(r);
    auto* o = out.ptr<std::uint16_t>(r);
    for (int c = 0; c < depth.cols; ++c) {
      const double mm = std::round(1000.0 * static_cast<double>(in[c]));
      const bool valid = std::isfinite(mm) && mm > 0.0 && mm <= 65535.0;
      o[c] = valid ? static_cast<std::uint16_t>(mm) : std::uint16_t{0};
    }
  }
  return out;
}

cv::Mat depthToVisual8(const cv::Mat& depth) {
  if (depth.type() != CV_32F) throw std::invalid_argument("depth image must be CV_32F");
  float lo = std::numeric_limits<float>::infinity();
  float hi = -std::numeric_limits<float>::infinity();
  for (int r = 0; r < depth.rows; ++r) {
    const float* in = depth.ptr<float>(r);
    for (int c = 0; c < depth.cols; ++c) {
      if (std::isfinite(in[c])) {
        lo = std::min(lo, in[c]);
        hi = std::max(hi, in[c]);
      }
    }
  }
  cv::Mat out(depth.rows, depth.cols, CV_8U, cv::Scalar(0));
  if (!(lo <= hi)) return out;  // nothing but background
  const double span = std::max(static_cast<double>(hi - lo), 1e-9);
  for (int r = 0; r < depth.rows; ++r) {
    const float* in = depth.ptr<float>(r);
    auto* o = out.ptr<unsigned char>(r);
    for (int c = 0; c < depth.cols; ++c) {
      if (!std::isfinite(in[c])) continue;
      // Near is bright; keep the farthest surface at 32 so it differs from background.
      const double t = (static_cast<double>(hi) - static_cast<double>(in[c])) / span;
      o[c] = static_cast<unsigned char>(std::lround(32.0 + 223.0 * t));
    }
  }
  return out;
}

void writeDepthPng(const std::string& path, const cv::Mat& depth, DepthPngFormat format) {
  write(path, format == DepthPngFormat::kMillimetres16 ? depthToMillimetres16(depth)
                                                       : depthToVisual8(depth));
}

}  // namespace needlebench::render
