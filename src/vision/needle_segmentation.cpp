#include "vision/needle_segmentation.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace needlebench::vision {
namespace {

struct Hsv {
  double hue_deg = 0.0;  // [0, 360)
  double saturation = 0.0;
  double value = 0.0;
};

Hsv toHsv(const Colour& rgb) {
  const double hi = std::max({rgb[0], rgb[1], rgb[2]});
  const double lo = std::min({rgb[0], rgb[1], rgb[2]});
  Hsv hsv;
  hsv.value = hi;
  hsv.saturation = hi > 0.0 ? (hi - lo) / hi : 0.0;
  if (hi > lo) {
    double h = 0.0;
    if (hi == rgb[0]) {
      h = (rgb[1] - rgb[2]) / (hi - lo);
    } else if (hi == rgb[1]) {
      h = 2.0 + (rgb[2] - rgb[0]) / (hi - lo);
    } else {
      h = 4.0 + (rgb[0] - rgb[1]) / (hi - lo);
    }
    hsv.hue_deg = std::fmod(60.0 * h + 360.0, 360.0);
  }
  return hsv;
}

Colour rgbaOf(const mjModel* m, int geom) {
  const float* c = m->geom_rgba + 4 * geom;
  return {c[0], c[1], c[2]};
}

// The geoms of `body` the endoscope sees: MuJoCo draws groups 0-2 by default (the needle's
// collision hull is in group 3).
constexpr int kFirstHiddenGroup = 3;

std::vector<int> geomsOfBody(const mjModel* m, int body) {
  std::vector<int> geoms;
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_bodyid[g] == body && m->geom_group[g] < kFirstHiddenGroup) geoms.push_back(g);
  }
  return geoms;
}

// Keeps the pixels of `mask` that lie in some connected piece of at least `min_px` pixels.
cv::Mat dropSpeckle(const cv::Mat& mask, int min_px) {
  if (min_px <= 1) return mask;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  std::vector<unsigned char> keep(static_cast<std::size_t>(n), 0);
  for (int i = 1; i < n; ++i) {
    keep[static_cast<std::size_t>(i)] = stats.at<int>(i, cv::CC_STAT_AREA) >= min_px ? 255 : 0;
  }
  cv::Mat out(mask.size(), CV_8U);
  for (int r = 0; r < mask.rows; ++r) {
    const int* l = labels.ptr<int>(r);
    unsigned char* o = out.ptr<unsigned char>(r);
    for (int c = 0; c < mask.cols; ++c) o[c] = keep[static_cast<std::size_t>(l[c])];
  }
  return out;
}

}  // namespace

bool NeedleColours::distinctTip() const {
  const Hsv b = toHsv(body);
  const Hsv t = toHsv(tip);
  const double hue_gap = std::abs(std::remainder(t.hue_deg - b.hue_deg, 360.0));
  return t.saturation >= 0.3 && (b.saturation < 0.15 || hue_gap > 30.0);
}

std::vector<int> tipSegmentGeoms(const mjModel* m, const sim::SceneIndex& index) {
  if (index.segment_body.empty()) return {};
  std::vector<int> point;
  for (const int g : geomsOfBody(m, index.segment_body.back())) {
    if (m->geom_type[g] == mjGEOM_MESH) point.push_back(g);
  }
  // A hand-made scene without the cone: the whole last segment.
  return point.empty() ? geomsOfBody(m, index.segment_body.back()) : point;
}

NeedleColours needleColours(const mjModel* m, const sim::SceneIndex& index) {
  NeedleColours colours;
  if (index.segment_body.empty()) return colours;
  const std::vector<int> base = geomsOfBody(m, index.segment_body.front());
  const std::vector<int> tip = tipSegmentGeoms(m, index);
  if (!base.empty()) colours.body = rgbaOf(m, base.front());
  colours.tip = tip.empty() ? colours.body : rgbaOf(m, tip.front());
  return colours;
}

NeedleMasks segmentNeedle(const cv::Mat& rgb, const NeedleColours& colours,
                          const SegmentationSettings& settings, const cv::Mat& excluded) {
  CV_Assert(rgb.type() == CV_8UC3);
  cv::Mat hsv;
  cv::cvtColor(rgb, hsv, cv::COLOR_RGB2HSV_FULL);  // hue 0..255 for 0..360 degrees
  const bool with_tip = colours.distinctTip();
  const double tip_hue_deg = toHsv(colours.tip).hue_deg;
  const auto byte = [](double fraction) { return static_cast<int>(std::lround(255.0 * fraction)); };
  const int max_s = byte(settings.max_body_saturation);
  const int min_v = byte(settings.min_body_value);
  const int tip_min_s = byte(settings.min_tip_saturation);
  const int tip_min_v = byte(settings.min_tip_value);

  // Whether each 8-bit hue is near the tip's, looked up rather than computed per pixel.
  std::array<bool, 256> tip_hue{};
  for (int h = 0; h < 256; ++h) {
    const double gap = std::abs(std::remainder(h * (360.0 / 256.0) - tip_hue_deg, 360.0));
    tip_hue[static_cast<std::size_t>(h)] = gap <= settings.tip_hue_tolerance_deg;
  }

  NeedleMasks masks;
  masks.wire = cv::Mat::zeros(rgb.size(), CV_8U);
  masks.tip = cv::Mat::zeros(rgb.size(), CV_8U);
  for (int r = 0; r < rgb.rows; ++r) {
    const cv::Vec3b* p = hsv.ptr<cv::Vec3b>(r);
    const unsigned char* ex = excluded.empty() ? nullptr : excluded.ptr<unsigned char>(r);
    unsigned char* w = masks.wire.ptr<unsigned char>(r);
    unsigned char* t = masks.tip.ptr<unsigned char>(r);
    for (int c = 0; c < rgb.cols; ++c) {
      if (ex != nullptr && ex[c] != 0) continue;
      const int h = p[c][0], s = p[c][1], v = p[c][2];
      if (s <= max_s && v >= min_v) {
        w[c] = 255;
      } else if (with_tip && s >= tip_min_s && v >= tip_min_v &&
                 tip_hue[static_cast<std::size_t>(h)]) {
        w[c] = t[c] = 255;
      }
    }
  }
  if (settings.wire_width_px > 0.0) {
    // An opening keeps only what a disc wider than the wire fits into; those regions (grown by
    // a pixel to take their anti-aliased rims) are not wire.
    const int d = std::max(3, 2 * static_cast<int>(std::ceil(0.5 * settings.max_width_factor *
                                                             settings.wire_width_px)) +
                                  1);
    cv::Mat wide;
    cv::morphologyEx(masks.wire, wide, cv::MORPH_OPEN,
                     cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(d, d)));
    cv::dilate(wide, wide, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
    masks.wire.setTo(0, wide);
  }
  masks.wire = dropSpeckle(masks.wire, settings.min_component_px);
  if (with_tip) {
    // The tip's highlight (white, unsaturated) runs along its middle: take the wire pixels
    // across the tip's width from blue ones, so that the tip mask is whole, not two edges.
    const int k = 2 * std::max(1, static_cast<int>(std::ceil(0.5 * settings.wire_width_px))) + 1;
    cv::dilate(masks.tip, masks.tip, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k)));
  }
  cv::bitwise_and(masks.tip, masks.wire, masks.tip);
  masks.wire_pixels = cv::countNonZero(masks.wire);
  masks.tip_pixels = cv::countNonZero(masks.tip);
  return masks;
}

}  // namespace needlebench::vision
