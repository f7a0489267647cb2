#include "cli/frame_recorder.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <system_error>

#include <opencv2/imgproc.hpp>

#include "render/camera.hpp"
#include "render/image_io.hpp"
#include "render/needle_overlay.hpp"
#include "sim/scene.hpp"
#include "sim/world.hpp"
#include "util/error.hpp"

namespace needlebench::cli {
namespace {

// Real-time playback, within what players handle well.
constexpr double kMinFps = 1.0;
constexpr double kMaxFps = 30.0;
// Tolerance on the frame interval: world time advances in steps of dt, so a frame due at
// exactly k * every_s must not slip by one step through rounding.
constexpr double kTimeSlack = 1e-9;

}  // namespace

FrameRecorder::FrameRecorder(const std::string& dir, const std::string& camera, double every_s,
                             int width, int height)
    : dir_(dir), camera_(camera), every_s_(every_s), width_(width), height_(height) {
  if (!(every_s > 0.0) || !std::isfinite(every_s)) {
    throw util::InputError("frame interval must be > 0 s, got " + std::to_string(every_s));
  }
  if (width <= 0 || height <= 0) throw util::InputError("frame size must be positive");
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec || !std::filesystem::is_directory(dir_)) {
    throw util::InputError(dir_ + ": cannot create directory" +
                           (ec ? " (" + ec.message() + ")" : std::string()));
  }
}

FrameRecorder::~FrameRecorder() {
  finish();
  if (scratch_) mj_deleteData(scratch_);
}

runner::TrialObserver FrameRecorder::observer() {
  runner::TrialObserver o;
  o.on_step = [this](const sim::World& world) { onStep(world); };
  o.on_plan = [this](const planning::HybridPath& path, const sim::SceneSpec& spec) {
    onPlan(path, spec);
  };
  o.on_segment = [this](int state_index, const planning::HybridState& target) {
    onSegment(state_index, target);
  };
  o.on_observation = [this](const vision::NeedleObservation& obs) { onObservation(obs); };
  return o;
}

void FrameRecorder::finish() {
  if (video_.isOpened()) video_.release();
}

std::string FrameRecorder::framePath(int frame) const {
  char name[32];
  std::snprintf(name, sizeof(name), "frame_%05d.png", frame);
  return (std::filesystem::path(dir_) / name).string();
}

std::string FrameRecorder::summary() const {
  std::string s = std::to_string(frames_) + " frames in " + dir_;
  if (frames_ > 0) {
    s += " (" + std::filesystem::path(framePath(0)).filename().string() + " ... " +
         std::filesystem::path(framePath(frames_ - 1)).filename().string() + ")";
  }
  if (video_failed_) {
    s += ", no MP4 (OpenCV could not open an mp4v writer)";
  } else if (frames_ > 0) {
    s += ", " + (std::filesystem::path(dir_) / "trial.mp4").string();
  }
  return s;
}

void FrameRecorder::onPlan(const planning::HybridPath& path, const sim::SceneSpec& spec) {
  shape_ = spec.needle.shape;
  last_state_ = std::max(0, static_cast<int>(path.states.size()) - 1);
  state_ = 0;
  ghost_.clear();
  estimate_.reset();
}

void FrameRecorder::onSegment(int state_index, const planning::HybridState& target) {
  state_ = state_index;
  ghost_.clear();
  for (int i = 0; i < shape_.segments; ++i) {
    ghost_.push_back(target.needle * sim::needleSegmentRestPose(shape_, i));
  }
}

void FrameRecorder::onObservation(const vision::NeedleObservation& observation) {
  estimate_ = observation;
}

void FrameRecorder::ensureRenderer(const mjModel* m) {
  if (!context_) context_ = std::make_unique<render::OffscreenContext>();
  context_->makeCurrent();
  if (renderer_ && render_model_ == m) return;
  // A different world (another needle model) needs its own GL assets and data layout.
  renderer_.reset();
  if (scratch_) mj_deleteData(scratch_);
  camera_id_ = render::cameraId(m, camera_);
  renderer_ = std::make_unique<render::Renderer>(m, width_, height_);
  scratch_ = mj_makeData(m);
  render_model_ = m;
}

void FrameRecorder::onStep(const sim::World& world) {
  const double t = world.time();
  // A reset world (the next trial) starts its own frame clock.
  if (frames_ > 0 && t >= last_frame_time_ && t < last_frame_time_ + every_s_ - kTimeSlack) return;
  last_frame_time_ = t;

  const mjModel* m = world.model();
  ensureRenderer(m);
  // mj_step leaves the poses of the step's start in mjData; recompute them for the new state.
  mj_copyData(scratch_, m, world.data());
  mj_kinematics(m, scratch_);
  mj_comPos(m, scratch_);
  mj_camlight(m, scratch_);

  renderer_->clearOverlay();
  if (!ghost_.empty()) {
    const double chord = 2.0 * shape_.radius * std::sin(shape_.arc / (2.0 * shape_.segments));
    renderer_->addGhostNeedle(ghost_, shape_.wire_radius, chord);
  }
  render::Frame frame = renderer_->render(m, scratch_, camera_id_);
  if (estimate_) {
    // Where the tracker believes the needle is, through the true camera: magenta, red when the
    // track is lost.
    const render::PinholeCamera camera =
        render::PinholeCamera::fromMujoco(m, scratch_, camera_id_, frame.width, frame.height);
    render::drawNeedleContour(frame.rgb, camera, shape_, estimate_->needle,
                              estimate_->lost ? cv::Scalar(255, 60, 60) : cv::Scalar(255, 0, 255));
  }
  char caption[64];
  std::snprintf(caption, sizeof(caption), "state %d/%d  t=%.2f s", state_, last_state_, t);
  render::drawText(frame.rgb, caption, cv::Point(8, 20));
  render::writePng(framePath(frames_), frame.rgb);

  if (!video_.isOpened() && !video_failed_ && frames_ == 0) {
    const double fps = std::clamp(1.0 / every_s_, kMinFps, kMaxFps);
    const std::string path = (std::filesystem::path(dir_) / "trial.mp4").string();
    video_failed_ = !video_.open(path, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps,
                                 cv::Size(frame.width, frame.height));
  }
  if (video_.isOpened()) {
    cv::Mat bgr;
    cv::cvtColor(frame.rgb, bgr, cv::COLOR_RGB2BGR);
    video_.write(bgr);
  }
  ++frames_;
}

}  // namespace needlebench::cli
