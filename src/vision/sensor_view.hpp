// What a tracker sees of a trial: what a real robot's perception has, and nothing of the
// simulation's truth. The rendered left and right endoscope images (whole, or a region of
// interest, at the resolution and with the multisampling, shadows and needle finish the tracker
// asks for), the endoscope cameras as the robot believes them (intrinsics; the stereo pair's
// relative pose, calibrated exactly; the pair's pose in the robot frame with the hand-eye error
// the condition sets), the joint and jaw readings of both arms, the simulated time, and the
// nominal scene (the models the robot plans with: nominal bases and kinematics, the tools'
// geometry for the instrument mask, the needle's colours).
//
// The runner (or a test) makes one over its World and hands trackers `const SensorView&`. It
// holds the world and the render rig privately: no member returns the World, its mjModel or
// mjData, the rig (whose scratch data is a copy of the true state), the hand-eye error or any true
// pose, and it befriends nobody (tests/vision/firewall_test.cpp checks both).
// Rendering copies the state into the rig's scratch data and leaves the world alone.
#pragma once

#include <array>
#include <memory>
#include <optional>

#include <opencv2/core.hpp>

#include "geometry/pose.hpp"
#include "render/camera.hpp"
#include "render/renderer.hpp"
#include "util/seed.hpp"
#include "vision/instrument_mask.hpp"

namespace needlebench::render {
class RenderRig;
}
namespace needlebench::sim {
class SceneModel;
class World;
}  // namespace needlebench::sim

namespace needlebench::vision {

// How a tracker wants the endoscope's images rendered.
struct RenderRequest {
  int width = 640;
  int height = 480;
  int multisamples = 0;  // -1: the model's
  bool shadows = false;
  // The needle's surface as rendered (a polished wire's highlights); empty: the scene's.
  std::optional<render::SurfaceFinish> needle_finish;
  // Facets of the built-in shapes (render::RenderOptions::slices, stacks); 0: the model's.
  int slices = 0;
  int stacks = 0;
};

// The endoscope pair as the robot knows it at one resolution.
struct StereoCameras {
  // Intrinsics; world_T_camera is each camera's pose in the left camera's frame (the left's:
  // identity).
  std::array<render::PinholeCamera, 2> in_left;
  // Where the robot believes the left camera is in the world (hand-eye error included).
  geometry::Pose world_T_left = geometry::Pose::Identity();
};

// The runner's side of a view: where its images are rendered and how wrong the robot's belief
// of the endoscope's pose is. Not reachable through the view.
struct SensorSetup {
  // Rendering goes through this rig (e.g. the worker's, made once per worker: its GL context
  // costs ~0.5 s); null: the view makes its own at its first render, in that thread.
  std::shared_ptr<render::RenderRig> rig;
  // left_true_T_left_believed: the camera-to-robot calibration error.
  geometry::Pose hand_eye_error = geometry::Pose::Identity();
};

// A calibration error drawn from `rng`: a rotation of N(0, sigma_rotation) about a uniformly
// random axis and N(0, sigma_translation) along each axis of the left camera. Always seven draws
// (axis 3, angle, translation 3), whatever the sigmas, so that the draws after it do not depend
// on them. Throws std::invalid_argument for a negative sigma.
geometry::Pose drawHandEyeError(double sigma_rotation, double sigma_translation, util::Rng& rng);

class SensorView {
 public:
  // Keeps a reference to `world`, which must outlive the view.
  explicit SensorView(const sim::World& world, SensorSetup setup = {});
  SensorView(const SensorView&) = delete;
  SensorView& operator=(const SensorView&) = delete;

  // The cameras of the images `request` asks for.
  StereoCameras cameras(const RenderRequest& request) const;
  // Both views (endo_left, endo_right) of the current state, each only within its window (the
  // pixels of the full frame's crop) when `windows` are given, else whole. No image effects:
  // the tracker applies the condition's.
  std::array<render::Frame, 2> render(
      const RenderRequest& request,
      const std::optional<std::array<cv::Rect, 2>>& windows = std::nullopt) const;

  // Joint readings (true joint values minus the arms' joint offsets) and jaw openings.
  ArmReadings readings() const;
  double time() const;  // s, simulated
  // The nominal scene: sim::SceneModel::model() carries no calibration error, its kinematic
  // chain is the nominal DH (the tools as the robot believes them: BelievedArms).
  const sim::SceneModel& nominal() const;

 private:
  // The rig, ready for `request` with the current state copied into its scratch data.
  render::Renderer& prepare(const RenderRequest& request) const;
  const sim::World& world_;
  mutable std::shared_ptr<render::RenderRig> rig_;
  geometry::Pose hand_eye_error_;
};

}  // namespace needlebench::vision
