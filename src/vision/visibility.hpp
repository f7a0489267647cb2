// How much of a needle the endoscope pair would see, predicted from what the robot believes
// (no image, no truth): a needle pose (an estimate), the arms' joint and jaw readings through the
// nominal kinematics (vision/instrument_mask.hpp's believed arms) and the nominal endoscope
// cameras (sim::endoscopeCameraPose). The share is what the stereo tracker's confidence measures
// when the wire is segmented everywhere it is in sight: per view, the fraction of points along the
// arc that project into the image and outside the instruments' predicted silhouettes (grown by
// the tracker's margin), averaged over the two views. An executor scores candidate motions with
// it (execution/reobserve.hpp: the holding arm turning the needle into view).
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "geometry/needle_arc.hpp"
#include "render/camera.hpp"
#include "sim/world.hpp"
#include "vision/instrument_mask.hpp"

namespace needlebench::vision {

struct VisibilitySettings {
  int width = 640;   // of the predicted views (the stereo tracker's default resolution)
  int height = 480;  //
  int grow_px = 3;   // the silhouettes grown by this (the stereo tracker's instrument margin)
  int samples = 64;  // points along the arc, base to tip

  // Throws std::invalid_argument naming the field.
  void validate() const;
};

struct PredictedVisibility {
  double share = 0.0;                  // mean of the two views' shares, in [0, 1]
  std::array<double, 2> view_share{};  // endo_left, endo_right
};

// Built once per trial (a copy of the nominal model for the believed arms: ~0.1 ms); not
// thread-safe, one per thread.
class VisibilityPredictor {
 public:
  VisibilityPredictor(const sim::SceneModel& scene, const VisibilitySettings& settings = {});

  // The predicted share of the needle at world_T_needle seen with the arms at `readings`.
  PredictedVisibility predict(const geometry::Pose& world_T_needle, const ArmReadings& readings);

  const std::array<render::PinholeCamera, 2>& cameras() const { return cameras_; }

 private:
  const sim::SceneModel& scene_;
  VisibilitySettings settings_;
  BelievedArms belief_;
  std::vector<int> geoms_;  // the instruments' distal geoms, as the stereo tracker masks them
  std::array<render::PinholeCamera, 2> cameras_;
  std::vector<geometry::Vec3> arc_;  // sample points in the needle frame
};

}  // namespace needlebench::vision
