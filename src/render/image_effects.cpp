#include "render/image_effects.hpp"

#include <opencv2/imgproc.hpp>

#include "util/checks.hpp"

namespace needlebench::render {

void ImageEffects::validate() const {
  util::requireNonNegative(blur_sigma_px, "ImageEffects.blur_sigma_px");
  util::requireNonNegative(noise_sigma, "ImageEffects.noise_sigma");
}

void applyImageEffects(cv::Mat& rgb, const ImageEffects& effects, util::Rng& rng) {
  effects.validate();
  CV_Assert(rgb.type() == CV_8UC3);
  if (effects.blur_sigma_px > 0.0) {
    cv::GaussianBlur(rgb, rgb, cv::Size(0, 0), effects.blur_sigma_px);
  }
  if (effects.noise_sigma > 0.0) {
    // A local cv::RNG seeded from our stream: OpenCV's cv::theRNG() is per-thread global state.
    cv::RNG noise_rng(static_cast<std::uint64_t>(rng()));
    cv::Mat noise(rgb.size(), CV_16SC3);
    noise_rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0.0),
                   cv::Scalar::all(effects.noise_sigma));
    cv::Mat sum;
    cv::add(rgb, noise, sum, cv::noArray(), CV_16SC3);
    sum.convertTo(rgb, CV_8UC3);  // saturates to 0..255
  }
}

}  // namespace needlebench::render
