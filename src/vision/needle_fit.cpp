#include "vision/needle_fit.hpp"

#include "sim/scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <random>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace needlebench::vision {
namespace {

using geometry::Mat3;
using geometry::Pose;
using geometry::Vec3;
using Vec2 = Eigen::Vector2d;
using Mat23 = Eigen::Matrix<double, 2, 3>;
using Mat26 = Eigen::Matrix<double, 2, 6>;

constexpr double kPi = 3.14159265358979323846;
// Margin added to the mask's half width (px) in the chamfer residual: the residual
// S + h + margin stays positive across the wire, so its square is least on the centreline.
constexpr double kHalfWidthMargin = 1.0;

Mat3 skew(const Vec3& v) {
  Mat3 s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

// Pinhole projection of one view with its derivative, in the fit frame.
struct ViewProjector {
  explicit ViewProjector(const render::PinholeCamera& cam)
      : camera_T_fit(cam.world_T_camera.inverse()),
        f(cam.focalPixels()),
        cx(0.5 * cam.width),
        cy(0.5 * cam.height),
        width(cam.width),
        height(cam.height) {}

  // False when the point is not in front of the camera.
  bool project(const Vec3& x, Vec2& uv, Mat23* d_uv_dx, double* depth) const {
    const Vec3 l = camera_T_fit * x;
    const double z = -l.z();
    if (!(z > 1e-6)) return false;
    uv = Vec2(cx + f * l.x() / z, cy - f * l.y() / z);
    if (depth != nullptr) *depth = z;
    if (d_uv_dx != nullptr) {
      Mat23 d_uv_dl;
      d_uv_dl << f / z, 0.0, f * l.x() / (z * z), 0.0, -f / z, -f * l.y() / (z * z);
      *d_uv_dx = d_uv_dl * camera_T_fit.linear();
    }
    return true;
  }
  bool inImage(const Vec2& uv) const {
    return uv.x() >= 0.0 && uv.y() >= 0.0 && uv.x() < width && uv.y() < height;
  }

  Pose camera_T_fit;
  double f, cx, cy;
  int width, height;
};

// Bilinear value and gradient of a distance map at image point uv (pixel centre convention).
bool sampleMap(const cv::Mat& map, const cv::Rect& roi, const Vec2& uv, double& value,
               Vec2& gradient) {
  const double x = uv.x() - 0.5 - roi.x;
  const double y = uv.y() - 0.5 - roi.y;
  if (!(x >= 0.0 && y >= 0.0 && x < map.cols - 1 && y < map.rows - 1)) return false;
  const int c = static_cast<int>(x);
  const int r = static_cast<int>(y);
  const double a = x - c;
  const double b = y - r;
  const float* row0 = map.ptr<float>(r);
  const float* row1 = map.ptr<float>(r + 1);
  const double s00 = row0[c], s10 = row0[c + 1], s01 = row1[c], s11 = row1[c + 1];
  value = (1 - a) * (1 - b) * s00 + a * (1 - b) * s10 + (1 - a) * b * s01 + a * b * s11;
  gradient = Vec2((1 - b) * (s10 - s00) + b * (s11 - s01), (1 - a) * (s01 - s00) + a * (s11 - s10));
  return true;
}

bool isExcluded(const cv::Mat& excluded, const Vec2& uv) {
  if (excluded.empty()) return false;
  const int c = static_cast<int>(uv.x());
  const int r = static_cast<int>(uv.y());
  return excluded.at<unsigned char>(r, c) != 0;
}

// A model point as one view sees it.
struct Projected {
  bool valid = false;  // in front of the camera
  Vec2 uv = Vec2::Zero();
  Mat26 d_uv = Mat26::Zero();  // d uv / d (rotation, translation) parameters
};

// Residuals of a pose. Parameters of the local update: a rotation vector w about `centre` and
// a translation t, x -> centre + t + R(w) (x - centre). Its derivative at a point x is
// [-(x - centre - t)^, I]: exact at w = 0 and otherwise the exact one times an invertible
// matrix, so LM's stationary points are the cost's.
class Objective {
 public:
  Objective(const std::vector<ViewEvidence>& views, const geometry::NeedleShape& shape,
            const NeedleFitSettings& settings, const std::optional<Pose>& prior = std::nullopt)
      : views_(views),
        prior_(prior),
        shape_(shape),
        settings_(settings),
        model_(sampleNeedle(shape, settings.wire_points, settings.tip_points, settings.as_drawn)) {
    for (const ViewEvidence& v : views_) projectors_.emplace_back(v.camera);
    const double n_wire = static_cast<double>(model_.wire.size());
    const double n_tip = static_cast<double>(std::max<std::size_t>(1, model_.tip.size()));
    w_wire_ = 1.0 / std::sqrt(n_wire);
    w_tip_ = std::sqrt(settings.tip_weight / n_tip);
    residual_count_ = 0;
    for (const ViewEvidence& v : views_) {
      residual_count_ += static_cast<int>(model_.wire.size());
      if (!v.tip_distance.empty()) residual_count_ += static_cast<int>(model_.tip.size());
      residual_count_ += static_cast<int>(v.wire_samples.size() + v.tip_samples.size());
    }
    if (prior_) residual_count_ += 6;
  }

  int residualCount() const { return residual_count_; }
  const NeedleModelPoints& model() const { return model_; }

  // Weighted residuals at `pose` (fit_T_needle), written to r; with J, their derivatives (rows
  // of 6); with `weights`, each residual's weight (r = weight * pixels). `centre` and `shift`
  // define the local parameterisation (see the class comment).
  void evaluate(const Pose& pose, const Vec3& centre, const Vec3& shift, double* r,
                double* jacobian, double* weights = nullptr) const {
    const double tau = settings_.truncation_px;
    int k = 0;
    // value and row in pixels; row null: no derivative (truncated, hidden, outside).
    const auto put = [&](double weight, double value, const Eigen::Matrix<double, 1, 6>* row) {
      r[k] = weight * value;
      if (jacobian != nullptr) {
        for (int j = 0; j < 6; ++j) jacobian[6 * k + j] = row != nullptr ? weight * (*row)(j) : 0.0;
      }
      if (weights != nullptr) weights[k] = weight;
      ++k;
    };
    for (std::size_t v = 0; v < views_.size(); ++v) {
      const ViewEvidence& view = views_[v];
      project(projectors_[v], pose, model_.wire, centre, shift, jacobian != nullptr, wire_);
      chamfer(view, projectors_[v], view.wire_distance, view.wire_half_width_px, wire_,
              model_.wire_width, w_wire_, tau, put);
      if (!view.tip_distance.empty()) {
        project(projectors_[v], pose, model_.tip, centre, shift, jacobian != nullptr, tip_);
        // The tip mask is as wide as the wire where the point's cone starts.
        chamfer(view, projectors_[v], view.tip_distance, view.wire_half_width_px, tip_,
                model_.tip_width, w_tip_, tau, put);
      }
      const double n_samples =
          static_cast<double>(std::max<std::size_t>(1, view.wire_samples.size()));
      coverage(view.wire_samples, wire_, std::sqrt(settings_.coverage_weight / n_samples), tau,
               put);
      if (!view.tip_samples.empty()) {
        if (view.tip_distance.empty()) {
          project(projectors_[v], pose, model_.tip, centre, shift, jacobian != nullptr, tip_);
        }
        const double n_tip = static_cast<double>(view.tip_samples.size());
        coverage(view.tip_samples, tip_,
                 std::sqrt(settings_.coverage_weight * settings_.tip_weight / n_tip), tau, put);
      }
    }
    if (prior_) {
      // A broad Gaussian prior: the centroid's offset from the prior's and the rotation between
      // them, each component over its sigma. Derivatives at w = 0 (the prior is weak).
      const Vec3 offset = pose * model_.centroid - *prior_ * model_.centroid;
      const Eigen::AngleAxisd turn(Mat3(pose.linear() * prior_->linear().transpose()));
      const Vec3 rotation = turn.angle() * turn.axis();
      const Vec3 lever = pose * model_.centroid - centre - shift;
      for (int a = 0; a < 3; ++a) {
        Eigen::Matrix<double, 1, 6> row = Eigen::Matrix<double, 1, 6>::Zero();
        row.leftCols<3>() = -skew(lever).row(a);
        row(3 + a) = 1.0;
        put(1.0 / settings_.prior_sigma_position, offset(a), &row);
      }
      for (int a = 0; a < 3; ++a) {
        Eigen::Matrix<double, 1, 6> row = Eigen::Matrix<double, 1, 6>::Zero();
        row(a) = 1.0;
        put(1.0 / settings_.prior_sigma_rotation, rotation(a), &row);
      }
    }
  }

  double cost(const Pose& pose) const {
    residuals_.resize(static_cast<std::size_t>(residual_count_));
    evaluate(pose, Vec3::Zero(), Vec3::Zero(), residuals_.data(), nullptr);
    double sum = 0.0;
    for (const double x : residuals_) sum += x * x;
    return 0.5 * sum;
  }

  // Pose covariance (rotation about the centroid, translation; fit frame) if every active
  // residual were off by independent noise of sigma_px pixels: how well the evidence pins the
  // pose down (an optimistic figure: pixel errors along the wire are correlated).
  Eigen::Matrix<double, 6, 6> covariance(const Pose& pose, double sigma_px) const {
    const auto n = static_cast<std::size_t>(residual_count_);
    std::vector<double> r(n), j(6 * n), w(n);
    evaluate(pose, pose * model_.centroid, Vec3::Zero(), r.data(), j.data(), w.data());
    Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();
    const std::size_t pixel_residuals = prior_ ? n - 6 : n;  // the prior's rows come last
    for (std::size_t k = 0; k < pixel_residuals; ++k) {
      if (w[k] <= 0.0) continue;
      const Eigen::Map<const Eigen::Matrix<double, 6, 1>> row(j.data() + 6 * k);
      information += (row / w[k]) * (row / w[k]).transpose();
    }
    information += 1e-12 * Eigen::Matrix<double, 6, 6>::Identity();
    return sigma_px * sigma_px * information.inverse();
  }

  // The confidence figures of a pose (see NeedleFitSettings).
  void score(const Pose& pose, NeedleFit& fit) const {
    double support = 0.0, explained = 0.0, confidence = 0.0;
    for (std::size_t v = 0; v < views_.size(); ++v) {
      const ViewEvidence& view = views_[v];
      project(projectors_[v], pose, model_.wire, Vec3::Zero(), Vec3::Zero(), false, wire_);
      // Points where the drawn needle is thinner than half the wire (the end of the point's
      // cone) may fall off the masks at the truth, so they are not scored.
      constexpr double kScoredWidth = 0.5;
      int on = 0, scored = 0;
      for (std::size_t k = 0; k < wire_.size(); ++k) {
        const Projected& p = wire_[k];
        if (model_.wire_width[k] < kScoredWidth) continue;
        ++scored;
        double s = 0.0;
        Vec2 g;
        if (!p.valid || !projectors_[v].inImage(p.uv) || isExcluded(view.excluded, p.uv)) continue;
        if (sampleMap(view.wire_distance, view.roi, p.uv, s, g) && s <= settings_.inlier_px) ++on;
      }
      int near = 0;
      indexLine(wire_, line_index_);
      for (const Vec2& q : view.wire_samples) {
        if (nearestOnPolyline(q, wire_, line_index_).distance <= settings_.inlier_px) ++near;
      }
      const double s_v = static_cast<double>(on) / static_cast<double>(std::max(1, scored));
      const double e_v =
          view.wire_samples.empty()
              ? 0.0
              : static_cast<double>(near) / static_cast<double>(view.wire_samples.size());
      // The tip's points that are in view and not hidden should lie on the tip mask: a pose
      // turned end for end puts them on grey wire.
      double t_v = 1.0;
      if (!view.tip_distance.empty()) {
        project(projectors_[v], pose, model_.tip, Vec3::Zero(), Vec3::Zero(), false, tip_);
        int seen = 0, on_tip = 0;
        for (std::size_t k = 0; k < tip_.size(); ++k) {
          const Projected& p = tip_[k];
          if (model_.tip_width[k] < kScoredWidth) continue;
          double s = 0.0;
          Vec2 g;
          if (!p.valid || !projectors_[v].inImage(p.uv) || isExcluded(view.excluded, p.uv)) {
            continue;
          }
          ++seen;
          if (sampleMap(view.tip_distance, view.roi, p.uv, s, g) && s <= settings_.inlier_px) {
            ++on_tip;
          }
        }
        if (seen > 0) t_v = static_cast<double>(on_tip) / seen;
      }
      support += s_v;
      explained += e_v;
      confidence += std::min({s_v, e_v, t_v});
    }
    const double n = static_cast<double>(std::max<std::size_t>(1, views_.size()));
    fit.support = support / n;
    fit.explained = explained / n;
    fit.confidence = confidence / n;
    // How well the evidence pins the needle's origin (the circle's centre) and orientation.
    const Eigen::Matrix<double, 6, 6> cov = covariance(pose, settings_.pixel_sigma);
    Eigen::Matrix<double, 3, 6> centre_of;
    centre_of.leftCols<3>() = -skew(pose.translation() - pose * model_.centroid);
    centre_of.rightCols<3>() = Mat3::Identity();
    const Mat3 centre_cov = centre_of * cov * centre_of.transpose();
    fit.sigma_depth = std::sqrt(std::max(0.0, centre_cov(2, 2)));
    fit.sigma_lateral = std::sqrt(std::max(0.0, centre_cov(0, 0) + centre_cov(1, 1)));
    fit.sigma_rotation = std::sqrt(std::max(0.0, cov.topLeftCorner<3, 3>().trace()));
    fit.lost = fit.confidence < settings_.lost_below;
  }

 private:
  struct Nearest {
    double distance = std::numeric_limits<double>::infinity();
    std::size_t segment = 0;
    double t = 0.0;
    Vec2 point = Vec2::Zero();
  };

  // The valid vertices of a projected polyline in order of u, so that a nearest-vertex query
  // looks only at those within the best distance so far in u (a handful of the 48) instead of
  // all: the coverage term asks for every centreline sample at every evaluation.
  using LineIndex = std::vector<std::pair<double, std::size_t>>;
  static void indexLine(const std::vector<Projected>& line, LineIndex& index) {
    index.clear();
    for (std::size_t i = 0; i < line.size(); ++i) {
      if (line[i].valid) index.emplace_back(line[i].uv.x(), i);
    }
    std::sort(index.begin(), index.end());
  }

  // Nearest point of the polyline: on one of the two pieces at its nearest vertex (the
  // vertices are a few pixels apart on a smooth curve), which is much cheaper than trying
  // every piece. The nearest vertex is the first (lowest index) of the least squared distance,
  // as a scan of all of them finds it: a vertex farther in u alone than the best cannot be
  // nearer (du^2 <= du^2 + dv^2 in floating point too).
  static Nearest nearestOnPolyline(const Vec2& q, const std::vector<Projected>& line,
                                   const LineIndex& index) {
    Nearest best;
    std::size_t nearest = line.size();
    double nearest_d2 = std::numeric_limits<double>::infinity();
    const auto consider = [&](std::size_t i) {
      const double d2 = (q - line[i].uv).squaredNorm();
      if (d2 < nearest_d2 || (d2 == nearest_d2 && i < nearest)) {
        nearest_d2 = d2;
        nearest = i;
      }
    };
    const auto start =
        std::lower_bound(index.begin(), index.end(), std::make_pair(q.x(), std::size_t{0}));
    for (auto it = start; it != index.end(); ++it) {
      const double du = it->first - q.x();
      if (du * du > nearest_d2) break;
      consider(it->second);
    }
    for (auto it = start; it != index.begin();) {
      --it;
      const double du = q.x() - it->first;
      if (du * du > nearest_d2) break;
      consider(it->second);
    }
    if (nearest == line.size()) return best;
    best = {std::sqrt(nearest_d2), nearest, 0.0, line[nearest].uv};
    for (std::size_t i = nearest > 0 ? nearest - 1 : 0; i <= nearest && i + 1 < line.size(); ++i) {
      if (!line[i].valid || !line[i + 1].valid) continue;
      const Vec2 a = line[i].uv;
      const Vec2 ab = line[i + 1].uv - a;
      const double len2 = ab.squaredNorm();
      const double t = len2 > 0.0 ? std::clamp((q - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
      const Vec2 c = a + t * ab;
      const double d = (q - c).norm();
      if (d <= best.distance) best = {d, i, t, c};
    }
    return best;
  }

  void project(const ViewProjector& proj, const Pose& pose, const std::vector<Vec3>& points,
               const Vec3& centre, const Vec3& shift, bool with_jacobian,
               std::vector<Projected>& out) const {
    out.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Vec3 x = pose * points[i];
      Projected& p = out[i];
      Mat23 d_uv_dx;
      p.valid = proj.project(x, p.uv, with_jacobian ? &d_uv_dx : nullptr, nullptr);
      if (!p.valid) continue;
      if (with_jacobian) {
        p.d_uv.leftCols<3>() = -d_uv_dx * skew(x - centre - shift);
        p.d_uv.rightCols<3>() = d_uv_dx;
      }
    }
  }

  template <typename Put>
  void chamfer(const ViewEvidence& view, const ViewProjector& projector, const cv::Mat& map,
               double half_width, const std::vector<Projected>& points,
               const std::vector<double>& widths, double full_weight, double tau,
               const Put& put) const {
    for (std::size_t k = 0; k < points.size(); ++k) {
      const Projected& p = points[k];
      // Constant over the fit: were it the model's projected width, moving away (thinner) would
      // lower every residual and bias the depth. Scaled where the drawn needle is thinner.
      const double offset = half_width * widths[k] + kHalfWidthMargin;
      // A thin piece (the point's cone) rasterises to a line whose sub-pixel placement differs
      // between the two views; at full weight it biases the disparity, so it counts by its width.
      const double weight = full_weight * widths[k];
      if (!p.valid || !projector.inImage(p.uv) || view.roi.empty()) {
        put(weight, tau, nullptr);
        continue;
      }
      if (isExcluded(view.excluded, p.uv)) {
        // Hidden by an instrument: as much as a point on the wire's edge, and no pull.
        put(weight, offset, nullptr);
        continue;
      }
      double s = 0.0;
      Vec2 g;
      if (!sampleMap(map, view.roi, p.uv, s, g) || s + offset >= tau) {
        put(weight, tau, nullptr);
        continue;
      }
      const Eigen::Matrix<double, 1, 6> row = g.transpose() * p.d_uv;
      put(weight, s + offset, &row);
    }
  }

  template <typename Put>
  void coverage(const std::vector<Vec2>& samples, const std::vector<Projected>& line, double weight,
                double tau, const Put& put) const {
    if (samples.empty()) return;
    indexLine(line, line_index_);
    for (const Vec2& q : samples) {
      const Nearest n = nearestOnPolyline(q, line, line_index_);
      if (!(n.distance < tau)) {
        put(weight, tau, nullptr);
        continue;
      }
      if (n.distance < 1e-9) {
        const Eigen::Matrix<double, 1, 6> zero = Eigen::Matrix<double, 1, 6>::Zero();
        put(weight, 0.0, &zero);
        continue;
      }
      const Vec2 normal = (q - n.point) / n.distance;
      const Mat26 d_point =
          n.t > 0.0 ? Mat26((1.0 - n.t) * line[n.segment].d_uv + n.t * line[n.segment + 1].d_uv)
                    : line[n.segment].d_uv;
      const Eigen::Matrix<double, 1, 6> row = -normal.transpose() * d_point;
      put(weight, n.distance, &row);
    }
  }

  const std::vector<ViewEvidence>& views_;
  std::optional<Pose> prior_;
  geometry::NeedleShape shape_;
  NeedleFitSettings settings_;
  NeedleModelPoints model_;
  std::vector<ViewProjector> projectors_;
  double w_wire_ = 1.0;
  double w_tip_ = 1.0;
  int residual_count_ = 0;
  // Scratch of evaluate() and cost(), kept to avoid reallocating per call.
  mutable std::vector<Projected> wire_;
  mutable std::vector<Projected> tip_;
  mutable std::vector<double> residuals_;
  mutable LineIndex line_index_;
};

// The local update of Objective's parameterisation applied to a pose.
Pose applyUpdate(const Pose& pose, const Vec3& centre, const Vec3& rotation, const Vec3& shift) {
  const double angle = rotation.norm();
  const Mat3 r = angle > 0.0 ? geometry::rotationAboutAxis(rotation, angle) : Mat3::Identity();
  Pose out;
  out.linear() = r * pose.linear();
  out.translation() = centre + shift + r * (pose.translation() - centre);
  return out;
}

// cv::LMSolver's view of the objective around a fixed pose.
class LmCallback : public cv::LMSolver::Callback {
 public:
  LmCallback(const Objective& objective, const Pose& start, const Vec3& centre, int* evaluations)
      : objective_(objective), start_(start), centre_(centre), evaluations_(evaluations) {}

  bool compute(cv::InputArray param, cv::OutputArray err, cv::OutputArray jacobian) const override {
    const cv::Mat x = param.getMat();
    const Vec3 w(x.at<double>(0), x.at<double>(1), x.at<double>(2));
    const Vec3 t(x.at<double>(3), x.at<double>(4), x.at<double>(5));
    const Pose pose = applyUpdate(start_, centre_, w, t);
    const int n = objective_.residualCount();
    err.create(n, 1, CV_64F);
    cv::Mat e = err.getMat();
    double* j = nullptr;
    cv::Mat jm;
    if (jacobian.needed()) {
      jacobian.create(n, 6, CV_64F);
      jm = jacobian.getMat();
      j = jm.ptr<double>();
    }
    objective_.evaluate(pose, centre_, t, e.ptr<double>(), j);
    ++*evaluations_;
    return true;
  }

 private:
  const Objective& objective_;
  Pose start_;
  Vec3 centre_;
  int* evaluations_;
};

Pose refine(const Objective& objective, const Pose& start, int iterations, int* evaluations) {
  const Vec3 centre = start * objective.model().centroid;
  cv::Mat x = cv::Mat::zeros(6, 1, CV_64F);
  const cv::Ptr<LmCallback> callback =
      cv::makePtr<LmCallback>(objective, start, centre, evaluations);
  cv::LMSolver::create(callback, iterations, 1e-10)->run(x);
  return applyUpdate(start, centre, Vec3(x.at<double>(0), x.at<double>(1), x.at<double>(2)),
                     Vec3(x.at<double>(3), x.at<double>(4), x.at<double>(5)));
}

Vec3 randomAxisAngle(std::normal_distribution<double>& normal, util::Rng& rng, double sigma) {
  const double ax = normal(rng), ay = normal(rng), az = normal(rng);
  return sigma * Vec3(ax, ay, az);
}

Pose jitter(const Pose& pose, const Vec3& centroid_local, double sigma_position,
            double sigma_rotation, std::normal_distribution<double>& normal, util::Rng& rng) {
  const Vec3 w = randomAxisAngle(normal, rng, sigma_rotation);
  const Vec3 t = randomAxisAngle(normal, rng, sigma_position);
  return applyUpdate(pose, pose * centroid_local, w, t);
}

// Centre of the pixel rays' closest approach between the first two views' mask centroids.
bool triangulateCentroid(const std::vector<ViewEvidence>& views, Vec3& point) {
  std::vector<Vec3> origins, directions;
  for (const ViewEvidence& v : views) {
    if (v.wire_samples.empty()) continue;
    Vec2 mean = Vec2::Zero();
    for (const Vec2& q : v.wire_samples) mean += q;
    mean /= static_cast<double>(v.wire_samples.size());
    const double f = v.camera.focalPixels();
    const Vec3 local((mean.x() - 0.5 * v.camera.width) / f, -(mean.y() - 0.5 * v.camera.height) / f,
                     -1.0);
    origins.push_back(v.camera.world_T_camera.translation());
    directions.push_back((v.camera.world_T_camera.linear() * local).normalized());
  }
  if (origins.size() < 2) return false;
  const Vec3 w0 = origins[0] - origins[1];
  const double b = directions[0].dot(directions[1]);
  const double d = directions[0].dot(w0), e = directions[1].dot(w0);
  const double denom = 1.0 - b * b;
  if (denom < 1e-12) return false;
  const double s = (b * e - d) / denom;
  const double t = (e - b * d) / denom;
  point = 0.5 * (origins[0] + s * directions[0] + origins[1] + t * directions[1]);
  return true;
}

Mat3 randomRotation(std::normal_distribution<double>& normal, util::Rng& rng) {
  const double w = normal(rng), x = normal(rng), y = normal(rng), z = normal(rng);
  geometry::Quat q(w, x, y, z);
  if (q.norm() < 1e-12) q = geometry::Quat::Identity();
  return q.normalized().toRotationMatrix();
}

// Draws indices proportionally to weights (systematic resampling: one uniform draw).
std::vector<std::size_t> resample(const std::vector<double>& weights, std::size_t count,
                                  util::Rng& rng) {
  const double total = std::accumulate(weights.begin(), weights.end(), 0.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double start = uniform(rng);
  std::vector<std::size_t> picked;
  double cumulative = 0.0;
  std::size_t i = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const double target = (start + static_cast<double>(k)) * total / static_cast<double>(count);
    while (i + 1 < weights.size() && cumulative + weights[i] < target) cumulative += weights[i++];
    picked.push_back(i);
  }
  return picked;
}

}  // namespace

NeedleModelPoints sampleNeedle(const geometry::NeedleShape& shape, int wire_points, int tip_points,
                               bool as_drawn) {
  // The polyline the points are spread over by length, its width fraction at each vertex, and
  // where the tip segment starts on it.
  std::vector<Vec3> line;
  std::vector<double> width, length{0.0};
  double tip_start = 0.0;
  const auto add = [&](const Vec3& p, double w) {
    if (!line.empty()) length.push_back(length.back() + (p - line.back()).norm());
    line.push_back(p);
    width.push_back(w);
  };
  if (as_drawn) {
    for (const sim::NeedlePiece& piece : sim::needleContactPieces(shape)) {
      if (line.empty()) add(piece.from, piece.radius_from / shape.wire_radius);
      if (piece.radius_to == 0.0 && tip_start == 0.0) tip_start = length.back();  // the cone
      add(piece.to, piece.radius_to / shape.wire_radius);
    }
  } else {
    constexpr int kArcPoints = 360;
    const double tip_phi = shape.arc - sim::needlePointArc(shape);
    for (int k = 0; k <= kArcPoints; ++k) {
      const double phi = shape.arc * k / kArcPoints;
      if (tip_start == 0.0 && phi >= tip_phi) tip_start = length.back();
      add(geometry::arcFrame(shape, phi).translation(), 1.0);
    }
  }
  const auto put = [&](double s, std::vector<Vec3>& points, std::vector<double>& widths) {
    const auto upper = std::upper_bound(length.begin(), length.end(), s);
    const std::size_t i = std::clamp<std::size_t>(static_cast<std::size_t>(upper - length.begin()),
                                                  1, line.size() - 1);
    const double span = length[i] - length[i - 1];
    const double t = span > 0.0 ? std::clamp((s - length[i - 1]) / span, 0.0, 1.0) : 0.0;
    points.push_back((1.0 - t) * line[i - 1] + t * line[i]);
    widths.push_back((1.0 - t) * width[i - 1] + t * width[i]);
  };
  const double total = length.back();
  NeedleModelPoints m;
  for (int i = 0; i < wire_points; ++i) {
    put(total * i / std::max(1, wire_points - 1), m.wire, m.wire_width);
    m.centroid += m.wire.back();
  }
  if (!m.wire.empty()) m.centroid /= static_cast<double>(m.wire.size());
  for (int i = 0; i < tip_points; ++i) {
    put(tip_start + (total - tip_start) * i / std::max(1, tip_points - 1), m.tip, m.tip_width);
  }
  return m;
}

Pose flipNeedle(const Pose& world_T_needle, const geometry::NeedleShape& shape) {
  const Vec3 axis(std::cos(0.5 * shape.arc), std::sin(0.5 * shape.arc), 0.0);
  Pose flip = Pose::Identity();
  flip.linear() = geometry::rotationAboutAxis(axis, kPi);
  return world_T_needle * flip;
}

Pose mirrorNeedle(const Pose& fit_T_needle, const Vec3& centroid_local, const Vec3& eye) {
  const Vec3 centroid = fit_T_needle * centroid_local;
  Vec3 d = (centroid - eye).normalized();
  const Vec3 n = fit_T_needle.linear().col(2);
  if (n.dot(d) < 0.0) d = -d;
  const Vec3 axis = n.cross(d);
  const double tilt = std::atan2(axis.norm(), n.dot(d));
  if (axis.norm() < 1e-9) return fit_T_needle;
  // Turning the normal past the viewing ray by twice its tilt keeps each point's offset across
  // the ray and reverses its depth.
  return applyUpdate(fit_T_needle, centroid, axis.normalized() * (2.0 * tilt), Vec3::Zero());
}

ViewEvidence makeViewEvidence(const NeedleMasks& masks, const render::PinholeCamera& camera,
                              const cv::Mat& excluded, int margin_px, int max_samples,
                              double smoothing_px) {
  ViewEvidence e;
  e.camera = camera;
  e.excluded = excluded;
  e.wire_pixels = masks.wire_pixels;
  if (masks.wire_pixels == 0) return e;
  const cv::Rect image(0, 0, masks.wire.cols, masks.wire.rows);
  cv::Rect box = cv::boundingRect(masks.wire);
  box.x -= margin_px;
  box.y -= margin_px;
  box.width += 2 * margin_px;
  box.height += 2 * margin_px;
  e.roi = box & image;

  // Signed distance to the mask's edge, which lies half a pixel beyond the pixel centres
  // cv::distanceTransform measures between; its centreline pixels are the local maxima inside.
  const auto signedDistance = [&](const cv::Mat& mask, std::vector<Eigen::Vector2d>& samples,
                                  double& half_width) {
    const cv::Mat m = mask(e.roi);
    cv::Mat inside, outside, not_mask;
    cv::distanceTransform(m, inside, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    cv::bitwise_not(m, not_mask);
    cv::distanceTransform(not_mask, outside, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    cv::Mat s(m.size(), CV_32F);
    cv::Mat local_max;
    cv::dilate(inside, local_max, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
    std::vector<Eigen::Vector2d> ridge;
    for (int r = 0; r < m.rows; ++r) {
      const unsigned char* mr = m.ptr<unsigned char>(r);
      const float* in = inside.ptr<float>(r);
      const float* out = outside.ptr<float>(r);
      const float* mx = local_max.ptr<float>(r);
      float* sr = s.ptr<float>(r);
      for (int c = 0; c < m.cols; ++c) {
        if (mr[c] != 0) {
          sr[c] = 0.5f - in[c];
          if (in[c] >= mx[c]) ridge.emplace_back(e.roi.x + c + 0.5, e.roi.y + r + 0.5);
        } else {
          sr[c] = out[c] - 0.5f;
        }
      }
    }
    const std::size_t keep = std::min(ridge.size(), static_cast<std::size_t>(max_samples));
    std::vector<float> widths;
    for (std::size_t k = 0; k < keep; ++k) {
      samples.push_back(ridge[k * ridge.size() / keep]);
      const Vec2& q = samples.back();
      widths.push_back(
          -s.at<float>(static_cast<int>(q.y()) - e.roi.y, static_cast<int>(q.x()) - e.roi.x));
    }
    if (!widths.empty()) {
      std::nth_element(widths.begin(), widths.begin() + static_cast<long>(widths.size() / 2),
                       widths.end());
      half_width = widths[widths.size() / 2];
    }
    // Rounds the distance's crease along the centreline (|x| across the wire) so that LM's
    // linear model holds over more than a pixel there; symmetric, so the minimum stays put.
    if (smoothing_px > 0.0) cv::GaussianBlur(s, s, cv::Size(0, 0), smoothing_px);
    return s;
  };
  e.wire_distance = signedDistance(masks.wire, e.wire_samples, e.wire_half_width_px);
  if (masks.tip_pixels > 0) {
    e.tip_distance = signedDistance(masks.tip, e.tip_samples, e.tip_half_width_px);
  }
  return e;
}

NeedleFit scoreNeedle(const std::vector<ViewEvidence>& views, const geometry::NeedleShape& shape,
                      const Pose& pose, const NeedleFitSettings& settings) {
  const Objective objective(views, shape, settings);
  NeedleFit fit;
  fit.pose = pose;
  fit.cost = objective.cost(pose);
  fit.evaluations = 1;
  objective.score(pose, fit);
  return fit;
}

NeedleFit fitNeedle(const std::vector<ViewEvidence>& views, const geometry::NeedleShape& shape,
                    const std::vector<Pose>& seeds, const NeedleFitSettings& settings,
                    util::Rng& rng, const std::optional<Pose>& prior) {
  const Objective objective(views, shape, settings, prior);
  const Vec3 centroid = objective.model().centroid;
  std::normal_distribution<double> normal(0.0, 1.0);
  NeedleFit fit;

  // Initial particles: the seeds and jittered copies, or random orientations at the masks'
  // triangulated centroid.
  std::vector<Pose> particles;
  double sigma_position = settings.seed_sigma_position;
  double sigma_rotation = settings.seed_sigma_rotation;
  if (!seeds.empty()) {
    const std::size_t count =
        std::max(seeds.size(), static_cast<std::size_t>(std::max(1, settings.particles)));
    for (std::size_t k = 0; k < count; ++k) {
      const Pose& seed = seeds[k % seeds.size()];
      particles.push_back(
          k < seeds.size() ? seed
                           : jitter(seed, centroid, sigma_position, sigma_rotation, normal, rng));
    }
  } else {
    Vec3 point = Vec3::Zero();
    if (!triangulateCentroid(views, point)) {
      fit.lost = true;
      return fit;
    }
    sigma_position = settings.acquisition_sigma_position;
    for (int k = 0; k < settings.acquisition_particles; ++k) {
      const Mat3 r = randomRotation(normal, rng);
      const Vec3 offset = randomAxisAngle(normal, rng, sigma_position);
      particles.push_back(geometry::makePose(point + offset - r * centroid, r));
    }
  }

  // Every evaluated particle, for picking distinct starting points of the refinement.
  std::vector<std::pair<double, Pose>> evaluated;
  Pose best = particles.front();
  double best_cost = std::numeric_limits<double>::infinity();
  std::vector<double> costs(particles.size());
  for (int round = 0; round < std::max(1, settings.filter_rounds); ++round) {
    for (std::size_t k = 0; k < particles.size(); ++k) {
      costs[k] = objective.cost(particles[k]);
      ++fit.evaluations;
      evaluated.emplace_back(costs[k], particles[k]);
      if (costs[k] < best_cost) {
        best_cost = costs[k];
        best = particles[k];
      }
    }
    if (round + 1 == settings.filter_rounds) break;
    // Weights on the scale of the spread of costs, so that each round keeps the better part.
    std::vector<double> sorted = costs;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 4),
                     sorted.end());
    const double scale = std::max(1e-12, sorted[sorted.size() / 4] - best_cost);
    std::vector<double> weights(costs.size());
    for (std::size_t k = 0; k < costs.size(); ++k) {
      weights[k] = std::exp(-(costs[k] - best_cost) / scale);
    }
    const std::size_t count = static_cast<std::size_t>(std::max(1, settings.particles));
    const std::vector<std::size_t> picked = resample(weights, count, rng);
    if (round == 0 && seeds.empty()) sigma_rotation = settings.acquisition_sigma_rotation;
    sigma_position *= settings.round_shrink;
    sigma_rotation *= settings.round_shrink;
    std::vector<Pose> next{best};
    for (std::size_t k = 1; k < count; ++k) {
      next.push_back(
          jitter(particles[picked[k]], centroid, sigma_position, sigma_rotation, normal, rng));
    }
    particles = std::move(next);
    costs.assign(particles.size(), 0.0);
  }

  // Refine the cheapest few particles that differ from each other (the particle filter may
  // hold more than one basin) and keep the best result.
  std::stable_sort(evaluated.begin(), evaluated.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Pose> starts;
  for (const auto& [cost, pose] : evaluated) {
    if (static_cast<int>(starts.size()) >= std::max(1, settings.refine_starts)) break;
    const bool distinct = std::all_of(starts.begin(), starts.end(), [&](const Pose& other) {
      const geometry::PoseError e = geometry::poseError(pose, other);
      return e.position > settings.distinct_position || e.rotation > settings.distinct_rotation;
    });
    if (distinct) starts.push_back(pose);
  }
  // A result far from every seed (turned end for end, mirrored, or a basin the filter found
  // elsewhere) replaces one near them only when clearly cheaper: with little of the needle in
  // view such poses can fit the visible part as well, and the seeds carry what else is known.
  const auto far_from_seeds = [&](const Pose& pose) {
    return !seeds.empty() && std::all_of(seeds.begin(), seeds.end(), [&](const Pose& seed) {
      return geometry::poseError(pose, seed).rotation > settings.seed_trust_rotation;
    });
  };
  fit.cost = std::numeric_limits<double>::infinity();
  const auto consider = [&](const Pose& refined, bool* flag) {
    const double cost = objective.cost(refined);
    const bool was_far = std::isfinite(fit.cost) && far_from_seeds(fit.pose);
    const bool is_far = far_from_seeds(refined);
    const double needed = is_far && !was_far   ? (1.0 - settings.far_margin) * fit.cost
                          : was_far && !is_far ? fit.cost / (1.0 - settings.far_margin)
                                               : fit.cost;
    if (cost < needed) {
      fit.cost = cost;
      fit.pose = refined;
      if (flag != nullptr) *flag = true;
    }
  };
  // A first pass with a wider truncation pulls in model points and mask pixels that are still
  // beyond the fine one's reach (their residuals are flat there).
  NeedleFitSettings wide = settings;
  wide.truncation_px = settings.coarse_truncation_px;
  const Objective coarse(views, shape, wide, prior);
  for (const Pose& start : starts) {
    const Pose near = settings.coarse_truncation_px > settings.truncation_px
                          ? refine(coarse, start, settings.lm_iterations, &fit.evaluations)
                          : start;
    consider(refine(objective, near, settings.lm_iterations, &fit.evaluations), nullptr);
  }
  // The mirror pose projects (nearly) onto the same pixels, its depths reversed: only the
  // perspective and the stereo disparities tell them apart, so LM from one does not find the
  // other.
  const Pose mirrored = mirrorNeedle(fit.pose, objective.model().centroid,
                                     views.front().camera.world_T_camera.translation());
  if (geometry::poseError(mirrored, fit.pose).rotation > settings.distinct_rotation) {
    consider(refine(objective, mirrored, settings.lm_iterations, &fit.evaluations), &fit.mirrored);
  }
  // The end-for-end pose puts the same wire on the same pixels: only the tip terms differ, so
  // it is worth refining only when it already costs less.
  const bool tip_seen = std::any_of(views.begin(), views.end(),
                                    [](const ViewEvidence& v) { return !v.tip_samples.empty(); });
  const Pose flipped = flipNeedle(fit.pose, shape);
  if (tip_seen && objective.cost(flipped) < fit.cost) {
    consider(refine(objective, flipped, settings.lm_iterations, &fit.evaluations), &fit.flipped);
  }
  objective.score(fit.pose, fit);
  return fit;
}

}  // namespace needlebench::vision
