// Camera realism applied to rendered frames: optical blur and Gaussian sensor noise. (The
// needle's specular highlights come from its material at render time: Renderer::setMaterial.)
#pragma once

#include <opencv2/core.hpp>

#include "util/seed.hpp"

namespace needlebench::render {

struct ImageEffects {
  double blur_sigma_px = 0.0;  // Gaussian blur of the optics, px; 0: none
  double noise_sigma = 0.0;    // sensor noise, grey levels (0..255) per channel and pixel; 0: none

  // Throws std::invalid_argument naming the field: each finite and >= 0.
  void validate() const;
  bool none() const { return blur_sigma_px == 0.0 && noise_sigma == 0.0; }
};

// Blurs, then adds noise to an RGB CV_8UC3 frame in place. With noise, one 64-bit draw from
// `rng` seeds the noise image, whatever its size; without, nothing is drawn.
void applyImageEffects(cv::Mat& rgb, const ImageEffects& effects, util::Rng& rng);

}  // namespace needlebench::render
