// Frame dumps of a trial: endoscope images with the planned needle pose drawn as a pale ghost
// over the simulated one (the look of the paper's Fig. 1), written as numbered PNGs and an MP4.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>
#include <opencv2/videoio.hpp>

#include "geometry/needle_arc.hpp"
#include "geometry/pose.hpp"
#include "render/offscreen_context.hpp"
#include "render/renderer.hpp"
#include "runner/trial.hpp"

namespace needlebench::cli {

class FrameRecorder {
 public:
  // Creates `dir` (util::InputError if it cannot). A frame every `every_s` seconds of simulated
  // time from `camera`; the GL context and renderer are made on the first frame, in the thread
  // that runs the trial.
  FrameRecorder(const std::string& dir, const std::string& camera, double every_s, int width = 640,
                int height = 480);
  ~FrameRecorder();
  FrameRecorder(const FrameRecorder&) = delete;
  FrameRecorder& operator=(const FrameRecorder&) = delete;

  // Callbacks bound to this recorder, which must outlive the trial they observe.
  runner::TrialObserver observer();
  // Closes the MP4. Idempotent.
  void finish();
  // "123 frames in DIR (frame_00000.png ... frame_00122.png), DIR/trial.mp4".
  std::string summary() const;

 private:
  void onStep(const sim::World& world);
  void onPlan(const planning::HybridPath& path, const sim::SceneSpec& spec);
  void onSegment(int state_index, const planning::HybridState& target);
  void onObservation(const vision::NeedleObservation& observation);
  void ensureRenderer(const mjModel* m);
  std::string framePath(int frame) const;

  std::string dir_;
  std::string camera_;
  double every_s_;
  int width_;
  int height_;

  // Plan being executed, for the ghost and the caption.
  geometry::NeedleShape shape_;
  int last_state_ = 0;                 // index of the plan's last state (N of "state k/N")
  int state_ = 0;                      // state the current segment works toward
  std::vector<geometry::Pose> ghost_;  // planned segment poses of that state, world frame
  // The tracker's last report, drawn as a contour until the next one.
  std::optional<vision::NeedleObservation> estimate_;

  // Declared in this order so the renderer (GL objects) goes before its context.
  std::unique_ptr<render::OffscreenContext> context_;
  std::unique_ptr<render::Renderer> renderer_;
  const mjModel* render_model_ = nullptr;  // model the renderer was built for
  int camera_id_ = -1;
  mjData* scratch_ = nullptr;  // copy of the world's data: rendering needs a mutable mjData

  cv::VideoWriter video_;
  bool video_failed_ = false;
  int frames_ = 0;
  double last_frame_time_ = 0.0;
};

}  // namespace needlebench::cli
