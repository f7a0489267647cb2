#include "vision/visibility.hpp"

#include <stdexcept>
#include <string>

#include "sim/scene.hpp"

namespace needlebench::vision {

void VisibilitySettings::validate() const {
  const auto positive = [](int v, const char* name) {
    if (v <= 0) {
      throw std::invalid_argument(std::string("VisibilitySettings.") + name + " must be > 0, got " +
                                  std::to_string(v));
    }
  };
  positive(width, "width");
  positive(height, "height");
  positive(samples, "samples");
  if (grow_px < 0) throw std::invalid_argument("VisibilitySettings.grow_px must be >= 0");
}

VisibilityPredictor::VisibilityPredictor(const sim::SceneModel& scene,
                                         const VisibilitySettings& settings)
    : scene_(scene), settings_(settings), belief_(scene.model()) {
  settings_.validate();
  geoms_ = distalInstrumentGeoms(belief_.model(), scene.index());
  const sim::SceneSpec& spec = scene.spec();
  for (int v = 0; v < 2; ++v) {
    render::PinholeCamera& c = cameras_[static_cast<std::size_t>(v)];
    c.world_T_camera = sim::endoscopeCameraPose(spec, v);
    c.fovy_rad = spec.endoscope_fovy_deg * 3.14159265358979323846 / 180.0;
    c.width = settings_.width;
    c.height = settings_.height;
  }
  const geometry::NeedleShape& shape = spec.needle.shape;
  const int n = settings_.samples;
  for (int k = 0; k < n; ++k) {
    const double phi = n == 1 ? 0.5 * shape.arc : shape.arc * k / static_cast<double>(n - 1);
    arc_.push_back(geometry::arcFrame(shape, phi).translation());
  }
}

PredictedVisibility VisibilityPredictor::predict(const geometry::Pose& world_T_needle,
                                                 const ArmReadings& readings) {
  belief_.pose(scene_.index(), readings);
  PredictedVisibility out;
  for (std::size_t v = 0; v < 2; ++v) {
    const render::PinholeCamera& camera = cameras_[v];
    const cv::Mat mask =
        instrumentMask(belief_.model(), belief_.data(), geoms_, camera, settings_.grow_px);
    int seen = 0;
    for (const geometry::Vec3& p : arc_) {
      const auto uv = camera.project(world_T_needle * p);
      if (!uv || !camera.inImage(*uv)) continue;
      const int col = static_cast<int>(uv->x());
      const int row = static_cast<int>(uv->y());
      if (mask.at<unsigned char>(row, col) == 0) ++seen;
    }
    out.view_share[v] = static_cast<double>(seen) / static_cast<double>(arc_.size());
  }
  out.share = 0.5 * (out.view_share[0] + out.view_share[1]);
  return out;
}

}  // namespace needlebench::vision
