#include "vision/tool_localization.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "render/renderer.hpp"
#include "util/checks.hpp"
#include "util/timing.hpp"

namespace needlebench::vision {
namespace {

using geometry::Pose;
using geometry::Vec3;
using Mat3 = Eigen::Matrix3d;
using Vec2 = Eigen::Vector2d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Vec8 = Eigen::Matrix<double, 8, 1>;
using Mat8 = Eigen::Matrix<double, 8, 8>;

// A geom of an arm as the robot believes it, in the believed left camera's frame.
struct Geom {
  int type = 0;
  Pose pose = Pose::Identity();
  Vec3 size = Vec3::Zero();
};

struct ArmModel {
  std::vector<int> ids;
  std::vector<Geom> geoms;
  Pose tip = Pose::Identity();  // believed tool tip frame, left frame
};

// A silhouette contour point of the model at a candidate correction.
struct ContourPoint {
  Vec3 body;   // on the believed (uncorrected) model, left frame
  Vec3 local;  // the same in its geom's frame
  Vec2 uv;
  Vec2 normal;  // outward in the image
  int view = 0;
  double weight = 1.0;
  int geom = 0;  // index into the arm model's geoms
};

// Signed distance (px) to the boundary of a mask: > 0 outside, < 0 inside, sampled bilinearly
// (pixel (col, row) covers [col, col+1) x [row, row+1)).
struct Field {
  cv::Mat sdf;  // CV_32F
  double at(double u, double v) const {
    const double x = std::clamp(u - 0.5, 0.0, static_cast<double>(sdf.cols - 1) - 1e-9);
    const double y = std::clamp(v - 0.5, 0.0, static_cast<double>(sdf.rows - 1) - 1e-9);
    const int c = static_cast<int>(x), r = static_cast<int>(y);
    const int c1 = std::min(c + 1, sdf.cols - 1), r1 = std::min(r + 1, sdf.rows - 1);
    const double fx = x - c, fy = y - r;
    const double a = sdf.at<float>(r, c), b = sdf.at<float>(r, c1);
    const double d = sdf.at<float>(r1, c), e = sdf.at<float>(r1, c1);
    return (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * d + fx * e);
  }
  Vec2 gradient(double u, double v) const {
    return 0.5 * Vec2(at(u + 1, v) - at(u - 1, v), at(u, v + 1) - at(u, v - 1));
  }
};

Field signedDistance(const cv::Mat& mask) {
  cv::Mat outside = 255 - mask, d_out, d_in;
  cv::distanceTransform(outside, d_out, cv::DIST_L2, cv::DIST_MASK_5);
  cv::distanceTransform(mask, d_in, cv::DIST_L2, cv::DIST_MASK_5);
  Field f;
  f.sdf = d_out - d_in;
  cv::Mat half(mask.size(), CV_32F, cv::Scalar(-0.5f));
  half.setTo(cv::Scalar(0.5f), mask);
  f.sdf += half;
  return f;
}

// Whether the ray from `o` along unit `d` passes within `grow` (m) of geom `g` placed at `c * g`.
bool rayHits(const Vec3& o, const Vec3& d, const Geom& g, const Pose& c, double grow) {
  const Pose pose = c * g.pose;
  if (g.type == mjGEOM_BOX) {
    // Slab test in the box's frame.
    const Vec3 lo = pose.inverse() * o, ld = pose.linear().transpose() * d;
    double t0 = 0.0, t1 = 1e9;
    for (int k = 0; k < 3; ++k) {
      const double h = g.size(k) + grow;
      if (std::abs(ld(k)) < 1e-12) {
        if (std::abs(lo(k)) > h) return false;
        continue;
      }
      double ta = (-h - lo(k)) / ld(k), tb = (h - lo(k)) / ld(k);
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      if (t0 > t1) return false;
    }
    return true;
  }
  const double r = g.size.x() + grow;
  const Vec3 centre = pose.translation();
  if (g.type == mjGEOM_SPHERE) {
    const Vec3 w = centre - o;
    return (w - std::max(0.0, w.dot(d)) * d).norm() < r;
  }
  // Capsule or cylinder (as a capsule): the closest points of the ray and the axis segment.
  const Vec3 e = pose.linear().col(2);
  const Vec3 a = centre - g.size.y() * e;
  const Vec3 w = a - o;
  const double len = 2.0 * g.size.y();
  const double de = d.dot(e), dw = d.dot(w), ew = e.dot(w);
  const double den = 1.0 - de * de;
  double t = den > 1e-12 ? (de * dw - ew) / den : 0.0;  // along the axis from a
  t = std::clamp(t, 0.0, len);
  const Vec3 p = a + t * e;
  const double s = std::max(0.0, (p - o).dot(d));
  return (o + s * d - p).norm() < r;
}

// The correction x (translation, rotation vector about `centre`) applied after `base`.
Pose correctionOf(const Vec6& x, const Vec3& centre, const Pose& base) {
  Pose delta = Pose::Identity();
  const Vec3 w = x.tail<3>();
  const double angle = w.norm();
  if (angle > 0.0) delta.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  delta.translation() = centre - delta.linear() * centre + x.head<3>();
  return delta * base;
}

bool visibleGeom(const mjModel* m, int g) {
  const int type = m->geom_type[g];
  const bool shape = type == mjGEOM_CAPSULE || type == mjGEOM_CYLINDER || type == mjGEOM_SPHERE ||
                     type == mjGEOM_BOX;
  return shape && m->geom_group[g] < 2 && m->geom_rgba[4 * g + 3] > 0.5f;
}

// Every rendered geom of the arm: on its RCM body or beyond (visual-only ones included).
std::vector<int> armGeoms(const mjModel* m, const sim::ArmIndex& arm) {
  std::vector<int> geoms;
  for (int g = 0; g < m->ngeom; ++g) {
    bool on = false;
    for (int b = m->geom_bodyid[g]; b > 0 && !on; b = m->body_parentid[b]) on = b == arm.rcm_body;
    if (on && visibleGeom(m, g)) geoms.push_back(g);
  }
  return geoms;
}

ArmModel armModel(const mjModel* m, const mjData* d, const sim::ArmIndex& arm,
                  const Pose& left_T_world) {
  ArmModel model;
  for (const int g : armGeoms(m, arm)) {
    Geom geom;
    geom.type = m->geom_type[g];
    const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> axes(d->geom_xmat + 9 * g);
    const Vec3 centre(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
    geom.pose = left_T_world * geometry::makePose(centre, Mat3(axes));
    geom.size = Vec3(m->geom_size[3 * g], m->geom_size[3 * g + 1], m->geom_size[3 * g + 2]);
    model.ids.push_back(g);
    model.geoms.push_back(geom);
  }
  const int s = arm.tip_site;
  const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> tip_axes(d->site_xmat +
                                                                                9 * s);
  model.tip = left_T_world * geometry::makePose(Vec3(d->site_xpos[3 * s], d->site_xpos[3 * s + 1],
                                                     d->site_xpos[3 * s + 2]),
                                                Mat3(tip_axes));
  return model;
}

class ArmFit {
 public:
  ArmFit(const ToolLocalizationSettings& settings, const ArmModel* model, const ArmModel& other,
         const Pose& other_correction, const std::array<render::PinholeCamera, 2>& cameras,
         const std::array<Field, 2>& fields)
      : s_(settings),
        model_(model),
        other_(other),
        other_correction_(other_correction),
        cameras_(cameras),
        fields_(fields) {}

  void setModel(const ArmModel* model) { model_ = model; }
  void setTruncation(double px) { truncate_px_ = px; }

  // The contour points of the model corrected by `c`, filtered (in view, not self-hidden, clear
  // of the other arm).
  std::vector<ContourPoint> contour(const Pose& c) const {
    std::vector<ContourPoint> points;
    const double f = cameras_[0].focalPixels();
    for (int v = 0; v < 2; ++v) {
      const render::PinholeCamera& cam = cameras_[static_cast<std::size_t>(v)];
      const std::size_t before = points.size();
      const Vec3 eye = c.inverse() * cam.world_T_camera.translation();  // in the body frame
      for (std::size_t gi = 0; gi < model_->geoms.size(); ++gi) {
        const std::size_t from = points.size();
        addGeom(model_->geoms[gi], c, eye, v, points);
        const Pose geom_T_left = model_->geoms[gi].pose.inverse();
        for (std::size_t i = from; i < points.size(); ++i) {
          points[i].geom = static_cast<int>(gi);
          points[i].local = geom_T_left * points[i].body;
        }
      }
      // Keep the points on the silhouette (just outside them, no other part of the arm), in the
      // image, clear of the other arm (grown by the margin).
      std::size_t kept = before;
      const Vec3 o = cam.world_T_camera.translation();
      for (std::size_t i = before; i < points.size(); ++i) {
        const ContourPoint& p = points[i];
        const Vec2 probe = p.uv + 1.0 * p.normal;
        if (!inside(p.uv, cam, 2.0) || !inside(probe, cam, 0.0)) continue;
        const Vec3 d = ray(cam, probe);
        bool hidden = false;
        for (std::size_t gi = 0; gi < model_->geoms.size() && !hidden; ++gi) {
          hidden = static_cast<int>(gi) != p.geom && rayHits(o, d, model_->geoms[gi], c, 0.0);
        }
        const double grow = s_.other_arm_margin_px * (c * p.body - o).norm() / f;
        const Vec3 dp = ray(cam, p.uv);
        for (std::size_t gi = 0; gi < other_.geoms.size() && !hidden; ++gi) {
          hidden = rayHits(o, dp, other_.geoms[gi], other_correction_, grow);
        }
        if (!hidden) points[kept++] = p;
      }
      points.resize(kept);
    }
    return points;
  }

  // Robust cost of the points (already at their correction), and per point residual and weight.
  double cost(const std::vector<ContourPoint>& points, std::vector<double>* residuals,
              std::vector<double>* weights) const {
    const double k = s_.huber_px / s_.pixel_sigma, t = truncate_px_ / s_.pixel_sigma;
    const auto rho = [k](double r) {
      const double a = std::abs(r);
      return a < k ? 0.5 * r * r : k * (a - 0.5 * k);
    };
    double total = 0.0;
    if (residuals) residuals->assign(points.size(), 0.0);
    if (weights) weights->assign(points.size(), 0.0);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const ContourPoint& p = points[i];
      const Field& f = fields_[static_cast<std::size_t>(p.view)];
      const double r = f.at(p.uv.x(), p.uv.y()) / s_.pixel_sigma;
      // The boundary nearest must face the same way as the model's contour.
      const bool facing = f.gradient(p.uv.x(), p.uv.y()).dot(p.normal) > 0.0;
      if (!facing || std::abs(r) >= t) {
        total += p.weight * rho(t);
        continue;
      }
      total += p.weight * rho(r);
      if (residuals) (*residuals)[i] = r;
      if (weights) (*weights)[i] = p.weight * (std::abs(r) < k ? 1.0 : k / std::abs(r));
    }
    return total;
  }

 private:
  // Unit direction (fit frame) of the ray through pixel uv.
  static Vec3 ray(const render::PinholeCamera& cam, const Vec2& uv) {
    const double f = cam.focalPixels();
    const Vec3 local((uv.x() - 0.5 * cam.width) / f, -(uv.y() - 0.5 * cam.height) / f, -1.0);
    return (cam.world_T_camera.linear() * local).normalized();
  }

  static bool inside(const Vec2& uv, const render::PinholeCamera& cam, double margin) {
    return uv.x() >= margin && uv.y() >= margin && uv.x() < cam.width - margin &&
           uv.y() < cam.height - margin;
  }

  double tipWeight(const Vec3& body) const {
    if (s_.tip_weight_length <= 0.0) return 1.0;
    const double d = (body - model_->tip.translation()).norm() / s_.tip_weight_length;
    return 1.0 / (1.0 + d * d);
  }

  // Adds a body point with its outward 3-D direction, if it projects.
  void add(const Vec3& body, const Vec3& outward, const Pose& c, int v,
           std::vector<ContourPoint>& points) const {
    const render::PinholeCamera& cam = cameras_[static_cast<std::size_t>(v)];
    const Vec3 p = c * body;
    const auto uv = cam.project(p);
    const auto uv2 = cam.project(p + 1e-4 * (c.linear() * outward));
    if (!uv || !uv2) return;
    const Vec2 n = *uv2 - *uv;
    if (n.norm() < 1e-9) return;
    points.push_back({body, body, *uv, n.normalized(), v, tipWeight(body), 0});
  }

  // The part [t0, t1] of the body segment a-b that projects into view v (grown by 20 px), and
  // the number of points along it at roughly spacing_px; 0 points when none.
  int samples(const Vec3& a, const Vec3& b, const Pose& c, int v, double* t0 = nullptr,
              double* t1 = nullptr) const {
    const render::PinholeCamera& cam = cameras_[static_cast<std::size_t>(v)];
    constexpr int kCoarse = 64;
    int first = -1, last = -1;
    for (int i = 0; i <= kCoarse; ++i) {
      const auto uv = cam.project(c * (a + (b - a) * (static_cast<double>(i) / kCoarse)));
      if (!uv || uv->x() < -20 || uv->y() < -20 || uv->x() > cam.width + 20 ||
          uv->y() > cam.height + 20) {
        continue;
      }
      if (first < 0) first = i;
      last = i;
    }
    if (first < 0) return 0;
    const double lo = std::max(0.0, (first - 1.0) / kCoarse);
    const double hi = std::min(1.0, (last + 1.0) / kCoarse);
    if (t0) *t0 = lo;
    if (t1) *t1 = hi;
    const auto ua = cam.project(c * (a + (b - a) * lo)), ub = cam.project(c * (a + (b - a) * hi));
    if (!ua || !ub) return std::max(1, static_cast<int>(kCoarse * (hi - lo)));
    const double px = std::min((*ua - *ub).norm(), 4000.0);
    return std::max(1, static_cast<int>(std::ceil(px / s_.spacing_px)));
  }

  // A sphere's silhouette circle seen from `eye` (body frame).
  void addCircle(const Vec3& centre, double r, const Pose& c, const Vec3& eye, int v,
                 std::vector<ContourPoint>& points) const {
    const Vec3 w = centre - eye;
    const double dist = w.norm();
    if (dist <= r) return;
    const Vec3 wn = w / dist;
    const Vec3 e1 = wn.unitOrthogonal(), e2 = wn.cross(e1);
    const double sin_a = r / dist, cos_a = std::sqrt(1.0 - sin_a * sin_a);
    const int n =
        std::max(8, samples(centre - r * e1, centre + r * e1, c, v) * 3);  // ~ pi * diameter
    for (int i = 0; i < n; ++i) {
      const double phi = 2.0 * M_PI * i / n;
      const Vec3 radial = std::cos(phi) * e1 + std::sin(phi) * e2;
      add(centre + r * (cos_a * radial - sin_a * wn), radial, c, v, points);
    }
  }

  void addGeom(const Geom& g, const Pose& c, const Vec3& eye, int v,
               std::vector<ContourPoint>& points) const {
    const Vec3 centre = g.pose.translation();
    const Mat3 axes = g.pose.linear();
    if (g.type == mjGEOM_SPHERE) {
      addCircle(centre, g.size.x(), c, eye, v, points);
      return;
    }
    if (g.type == mjGEOM_CAPSULE || g.type == mjGEOM_CYLINDER) {
      const double r = g.size.x(), half = g.size.y();
      const Vec3 d = axes.col(2);
      const Vec3 a = centre - half * d, b = centre + half * d;
      double t0 = 0.0, t1 = 1.0;
      const int n = samples(a, b, c, v, &t0, &t1);
      for (int i = 0; n > 0 && i <= n; ++i) {
        const Vec3 m = a + (b - a) * (t0 + (t1 - t0) * static_cast<double>(i) / n);
        const Vec3 w = m - eye;
        const Vec3 k = w - w.dot(d) * d;  // from the eye's foot on the axis to it
        const double rho = k.norm();
        if (rho <= r) continue;
        const Vec3 kn = k / rho, side = d.cross(kn);
        const double sin_a = r / rho, cos_a = std::sqrt(1.0 - sin_a * sin_a);
        for (const double sign : {-1.0, 1.0}) {
          const Vec3 out = sign * cos_a * side - sin_a * kn;
          add(m + r * out, sign * side, c, v, points);
        }
      }
      if (g.type == mjGEOM_CAPSULE) {
        addCircle(a, r, c, eye, v, points);
        addCircle(b, r, c, eye, v, points);
      }
      return;
    }
    // A box: its projected hull's edges are projections of its edges.
    std::array<Vec3, 8> corners;
    std::vector<cv::Point2f> projected;
    for (int k = 0; k < 8; ++k) {
      const Vec3 local((k & 1 ? 1 : -1) * g.size.x(), (k & 2 ? 1 : -1) * g.size.y(),
                       (k & 4 ? 1 : -1) * g.size.z());
      corners[static_cast<std::size_t>(k)] = centre + axes * local;
      const auto uv =
          cameras_[static_cast<std::size_t>(v)].project(c * corners[static_cast<std::size_t>(k)]);
      if (!uv) return;
      projected.emplace_back(static_cast<float>(uv->x()), static_cast<float>(uv->y()));
    }
    std::vector<int> hull;
    cv::convexHull(projected, hull, false, false);
    if (hull.size() < 3) return;
    Vec3 mid = Vec3::Zero();
    for (const Vec3& k : corners) mid += k / 8.0;
    for (std::size_t h = 0; h < hull.size(); ++h) {
      const Vec3& a = corners[static_cast<std::size_t>(hull[h])];
      const Vec3& b = corners[static_cast<std::size_t>(hull[(h + 1) % hull.size()])];
      double t0 = 0.0, t1 = 1.0;
      const int n = samples(a, b, c, v, &t0, &t1);
      for (int i = 0; i < n; ++i) {
        const Vec3 p = a + (b - a) * (t0 + (t1 - t0) * (i + 0.5) / n);
        // Outward: away from the box's centre, across the edge.
        const Vec3 e = (b - a).normalized();
        Vec3 out = p - mid;
        out -= out.dot(e) * e;
        add(p, out.normalized(), c, v, points);
      }
    }
  }

  const ToolLocalizationSettings& s_;
  const ArmModel* model_;
  double truncate_px_ = 8.0;
  const ArmModel& other_;
  Pose other_correction_;
  const std::array<render::PinholeCamera, 2>& cameras_;
  const std::array<Field, 2>& fields_;
};

}  // namespace

void ToolLocalizationSettings::validate() const {
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("ToolLocalizationSettings: resolution must be positive");
  }
  effects.validate();
  for (const auto& [value, name] :
       {std::pair{prior_sigma_position, "prior_sigma_position"},
        std::pair{prior_sigma_rotation, "prior_sigma_rotation"},
        std::pair{process_sigma_position, "process_sigma_position"},
        std::pair{process_sigma_rotation, "process_sigma_rotation"},
        std::pair{pixel_sigma, "pixel_sigma"}, std::pair{huber_px, "huber_px"},
        std::pair{truncate_px, "truncate_px"}, std::pair{spacing_px, "spacing_px"}}) {
    if (!std::isfinite(value) || !(value > 0.0)) {
      throw std::invalid_argument(std::string("ToolLocalizationSettings.") + name +
                                  " must be finite and > 0");
    }
  }
  util::requireNonNegative(max_chroma, "ToolLocalizationSettings.max_chroma");
  if (open_px < 0) throw std::invalid_argument("ToolLocalizationSettings.open_px must be >= 0");
  if (iterations < 1 || min_points < 1 || other_arm_margin_px < 0) {
    throw std::invalid_argument(
        "ToolLocalizationSettings: iterations and min_points >= 1, other_arm_margin_px >= 0");
  }
}

cv::Mat segmentInstruments(const cv::Mat& rgb, double max_chroma, int thin_px) {
  cv::Mat smooth;
  cv::medianBlur(rgb, smooth, 3);
  std::vector<cv::Mat> ch;
  cv::split(smooth, ch);
  cv::Mat hi, lo;
  cv::max(ch[0], ch[1], hi);
  cv::max(hi, ch[2], hi);
  cv::min(ch[0], ch[1], lo);
  cv::min(lo, ch[2], lo);
  cv::Mat chroma, limit;
  cv::subtract(hi, lo, chroma, cv::noArray(), CV_32F);
  hi.convertTo(limit, CV_32F, max_chroma, 3.0);
  cv::Mat mask = chroma <= limit;
  if (thin_px > 1) {
    const cv::Mat k = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(thin_px, thin_px));
    cv::morphologyEx(mask, mask, cv::MORPH_OPEN, k);
    cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, k);
  }
  return mask;
}

ToolLocalizer::ToolLocalizer(const ToolLocalizationSettings& settings, util::Rng& rng)
    : settings_(settings), rng_(rng) {
  settings_.validate();
}

Pose ToolLocalizer::worldCorrection(int arm) const {
  const ToolEstimate& e = estimate(arm);
  if (!e.localized) return Pose::Identity();
  return world_T_left_ * e.correction * world_T_left_.inverse();
}

void ToolLocalizer::localize(const SensorView& view) {
  const auto t0 = util::WallClock::now();
  const RenderRequest request{settings_.width, settings_.height, settings_.multisamples,
                              settings_.shadows, settings_.needle_finish};
  const StereoCameras seen = view.cameras(request);
  std::array<render::Frame, 2> frames = view.render(request);
  std::array<render::PinholeCamera, 2> cameras = seen.in_left;
  std::array<cv::Mat, 2> rgb;
  for (std::size_t v = 0; v < 2; ++v) {
    render::applyImageEffects(frames[v].rgb, settings_.effects, rng_);
    rgb[v] = frames[v].rgb;
  }
  // In the world as the robot believes it: the pair's pose in the robot frame from the view.
  const Pose left_T_right = cameras[1].world_T_camera;
  cameras[0].world_T_camera = seen.world_T_left;
  cameras[1].world_T_camera = cameras[0].world_T_camera * left_T_right;
  const double render_s = util::secondsSince(t0);
  localizeFrames(rgb, cameras, view.nominal(), view.readings());
  detail_.render_s = render_s;
}

void ToolLocalizer::localizeFrames(const std::array<cv::Mat, 2>& rgb,
                                   const std::array<render::PinholeCamera, 2>& believed_cameras,
                                   const sim::SceneModel& nominal, const ArmReadings& readings) {
  const auto t0 = util::WallClock::now();
  const double cpu0 = util::threadCpuSeconds();
  if (belief_of_ != nominal.model()) {
    belief_ = std::make_unique<BelievedArms>(nominal.model());
    belief_of_ = nominal.model();
  }
  belief_->pose(nominal.index(), readings);
  const mjModel* bm = belief_->model();
  const mjData* bd = belief_->data();
  world_T_left_ = believed_cameras[0].world_T_camera;
  const Pose left_T_world = world_T_left_.inverse();
  std::array<render::PinholeCamera, 2> cameras = believed_cameras;  // in the left frame
  for (auto& cam : cameras) cam.world_T_camera = left_T_world * cam.world_T_camera;

  // Instruments in both views.
  std::array<Field, 2> fields;
  for (std::size_t v = 0; v < 2; ++v) {
    detail_.frames[v] = rgb[v];
    detail_.masks[v] = segmentInstruments(rgb[v], settings_.max_chroma, settings_.open_px);
    fields[v] = signedDistance(detail_.masks[v]);
    fields[v].sdf += settings_.boundary_bias_px;
  }

  // An arm's model with its wrist pitch and yaw readings off by `dq` (the other arm as read).
  const auto modelAt = [&](int arm, const Eigen::Vector2d& dq) {
    ArmReadings r = readings;
    r.q[static_cast<std::size_t>(arm)](4) += dq(0);
    r.q[static_cast<std::size_t>(arm)](5) += dq(1);
    belief_->pose(nominal.index(), r);
    return armModel(bm, bd, nominal.index().arm[static_cast<std::size_t>(arm)], left_T_world);
  };
  std::array<ArmModel, sim::kArms> models;
  for (int arm = 0; arm < sim::kArms; ++arm) {
    models[static_cast<std::size_t>(arm)] = modelAt(arm, wrist_[static_cast<std::size_t>(arm)]);
  }
  for (int arm = 0; arm < sim::kArms; ++arm) {
    const auto a = static_cast<std::size_t>(arm);
    const auto o = static_cast<std::size_t>(1 - arm);
    ToolEstimate& e = estimates_[a];
    // The other arm where this look knows it: at its last correction.
    ArmFit fit(settings_, &models[a], models[o], rigid_[o], cameras, fields);
    const Pose base = rigid_[a];
    const Eigen::Vector2d wrist0 = wrist_[a];
    const Vec3 centre = base * models[a].tip.translation();
    Vec8 sigma;
    const bool first = !e.localized;
    const double sp = first ? settings_.prior_sigma_position : settings_.process_sigma_position;
    const double sr = first ? settings_.prior_sigma_rotation : settings_.process_sigma_rotation;
    const double sw = first ? settings_.prior_sigma_wrist : settings_.process_sigma_wrist;
    sigma << sp, sp, sp, sr, sr, sr, sw, sw;
    const Vec8 wrist_free = sigma.cwiseInverse().cwiseAbs2();
    Vec8 prior_weight = wrist_free;

    // x: the rigid correction's translation and rotation (about the tool tip) after `base`, and
    // the wrist pitch and yaw offsets after wrist0.
    Vec8 x = Vec8::Zero();
    ArmModel current = models[a];
    const auto evaluate = [&](const Vec8& at, ArmModel& model, std::vector<ContourPoint>& points,
                              std::vector<double>* r, std::vector<double>* w) {
      model = modelAt(arm, wrist0 + at.tail<2>());
      fit.setModel(&model);
      points = fit.contour(correctionOf(at.head<6>(), centre, base));
      return fit.cost(points, r, w) + 0.5 * at.cwiseAbs2().dot(prior_weight);
    };
    std::vector<ContourPoint> points;
    std::vector<double> residuals, weights;
    double cost = evaluate(x, current, points, &residuals, &weights);
    Mat8 hessian = prior_weight.asDiagonal();
    // Coarse to fine: a wide capture range first (a few mm of error are tens of pixels), then
    // the truncation that leaves occluded or unmatched points out.
    // The first stage is rigid (the wrist held), the wrist joins once the tool is caught.
    for (const double widen : {4.0, 2.0, 1.0}) {
      prior_weight = wrist_free;
      if (widen > 2.0) prior_weight.tail<2>().setConstant(1e10);
      fit.setTruncation(widen * settings_.truncate_px);
      cost = evaluate(x, current, points, &residuals, &weights);
      double lambda = 1e-3;
      for (int it = 0; it < settings_.iterations && !points.empty(); ++it) {
        // Gauss-Newton over the points' image positions, each point held on its geom.
        const Pose c = correctionOf(x.head<6>(), centre, base);
        Mat8 h = prior_weight.asDiagonal();
        Vec8 g = prior_weight.cwiseProduct(x);
        std::array<Pose, 6> moved;
        std::array<double, 8> step{1e-5, 1e-5, 1e-5, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4};
        for (int k = 0; k < 6; ++k) {
          Vec6 xk = x.head<6>();
          xk(k) += step[static_cast<std::size_t>(k)];
          moved[static_cast<std::size_t>(k)] = correctionOf(xk, centre, base);
        }
        std::array<ArmModel, 2> bent;
        for (int k = 0; k < 2; ++k) {
          Eigen::Vector2d dq = wrist0 + x.tail<2>();
          dq(k) += step[static_cast<std::size_t>(6 + k)];
          bent[static_cast<std::size_t>(k)] = modelAt(arm, dq);
        }
        for (std::size_t i = 0; i < points.size(); ++i) {
          if (weights[i] == 0.0) continue;
          const ContourPoint& p = points[i];
          const render::PinholeCamera& cam = cameras[static_cast<std::size_t>(p.view)];
          const Field& f = fields[static_cast<std::size_t>(p.view)];
          const Vec2 grad = f.gradient(p.uv.x(), p.uv.y()) / settings_.pixel_sigma;
          const auto u0 = cam.project(c * p.body);
          if (!u0) continue;
          Vec8 j;
          bool ok = true;
          for (int k = 0; k < 8 && ok; ++k) {
            const Vec3 moved_point = k < 6 ? moved[static_cast<std::size_t>(k)] * p.body
                                           : c * (bent[static_cast<std::size_t>(k - 6)]
                                                      .geoms[static_cast<std::size_t>(p.geom)]
                                                      .pose *
                                                  p.local);
            const auto uk = cam.project(moved_point);
            ok = uk.has_value();
            if (ok) j(k) = grad.dot(*uk - *u0) / step[static_cast<std::size_t>(k)];
          }
          if (!ok) continue;
          h += weights[i] * j * j.transpose();
          g += weights[i] * residuals[i] * j;
        }
        hessian = h;
        bool accepted = false;
        for (int tries = 0; tries < 6 && !accepted; ++tries) {
          Mat8 damped = h;
          damped.diagonal() *= 1.0 + lambda;
          const Vec8 dx = -damped.ldlt().solve(g);
          ArmModel m2;
          std::vector<ContourPoint> p2;
          std::vector<double> r2, w2;
          const double c2 = evaluate(x + dx, m2, p2, &r2, &w2);
          if (c2 < cost) {
            x += dx;
            cost = c2;
            current = std::move(m2);
            points.swap(p2);
            residuals.swap(r2);
            weights.swap(w2);
            lambda = std::max(1e-6, lambda * 0.3);
            accepted = true;
            if (dx.head<3>().norm() < 2e-6 && dx.tail<5>().norm() < 2e-5) it = settings_.iterations;
          } else {
            lambda *= 10.0;
          }
        }
        if (!accepted) break;
      }
    }
    int used = 0;
    double sq = 0.0;
    for (auto& view : detail_.contours[a]) view.clear();
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (weights[i] == 0.0) continue;
      detail_.contours[a][static_cast<std::size_t>(points[i].view)].emplace_back(
          static_cast<float>(points[i].uv.x()), static_cast<float>(points[i].uv.y()));
      ++used;
      sq += residuals[i] * residuals[i];
    }
    e.points = used;
    e.rms_px = used > 0 ? settings_.pixel_sigma * std::sqrt(sq / used) : 0.0;
    const Mat8 covariance = hessian.inverse();
    e.sigma_tip = std::sqrt(std::max(
        0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(covariance.topLeftCorner<3, 3>())
                 .eigenvalues()
                 .maxCoeff()));
    if (used < settings_.min_points || e.sigma_tip > settings_.max_sigma_tip) {
      char why[120];
      std::snprintf(why, sizeof(why), "%d contour points on the boundary, tip sigma %.2f mm", used,
                    1e3 * e.sigma_tip);
      e.why = why;
      continue;
    }
    e.why.clear();
    rigid_[a] = correctionOf(x.head<6>(), centre, base);
    wrist_[a] = wrist0 + x.tail<2>();
    // The wrist offsets folded in at this configuration: the tool frame's lumped correction.
    e.correction = rigid_[a] * current.tip * modelAt(arm, Eigen::Vector2d::Zero()).tip.inverse();
    e.localized = true;
    models[a] = current;
  }
  detail_.fit_s = util::secondsSince(t0);
  detail_.fit_cpu_s = util::threadCpuSeconds() - cpu0;
}

}  // namespace needlebench::vision
