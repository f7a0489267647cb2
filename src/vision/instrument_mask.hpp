// Where the instruments' distal parts (wrist, clevis, jaw blades) fall in an endoscope image,
// from the arms' kinematics as the robot believes them: its joint and jaw readings through the
// nominal kinematics on the believed (nominal) bases. The robot knows where it thinks its tools
// are, and the needle tracker must not take a light-grey jaw blade for wire; with calibration
// error the mask sits where the robot believes its tools are, not on the true ones.
#pragma once

#include <array>
#include <vector>

#include <mujoco/mujoco.h>
#include <opencv2/core.hpp>

#include "render/camera.hpp"
#include "robot/psm_kinematics.hpp"
#include "sim/world.hpp"

namespace needlebench::vision {

// The geoms of both arms on the wrist pitch link and the bodies beyond it.
std::vector<int> distalInstrumentGeoms(const mjModel* m, const sim::SceneIndex& index);

// What the robot reads of its arms: joint readings and jaw opening readings.
struct ArmReadings {
  std::array<robot::JointVector, sim::kArms> q{};
  std::array<double, sim::kArms> jaw{};
};
// The runner's (and SensorView's) reading of a world; a tracker has SensorView::readings().
ArmReadings readArms(const sim::World& world);

// The arms as the robot believes them: writes the readings into `d`, data of the nominal model
// `nominal` (sim::SceneModel::model(), whose arm bases carry no calibration error and whose
// kinematic chain is the nominal DH), and runs mj_kinematics. Only the arms' poses in `d` mean
// anything afterwards.
void poseBelievedArms(const mjModel* nominal, mjData* d, const sim::SceneIndex& index,
                      const ArmReadings& readings);

// A copy of the nominal model with its own data for poseBelievedArms, kept small: the scene's
// constraint and contact buffers and solver stack (hundreds of MB, ~0.5-0.8 s to allocate) are
// not sized in, kinematics needs none.
class BelievedArms {
 public:
  explicit BelievedArms(const mjModel* nominal);
  ~BelievedArms();
  BelievedArms(const BelievedArms&) = delete;
  BelievedArms& operator=(const BelievedArms&) = delete;
  // Poses the arms at `readings`.
  void pose(const sim::SceneIndex& index, const ArmReadings& readings);
  const mjModel* model() const { return model_; }
  const mjData* data() const { return data_; }

 private:
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
};

// CV_8U image of the camera's size, 255 on each geom's silhouette, grown by `grow_px`: boxes
// (and other shapes) as the convex hull of their projected bounding box, capsules and spheres
// as thick segments and discs. Geom poses come from `d` (after mj_kinematics: the believed arms
// from poseBelievedArms); `camera` is where the caller believes the camera is (a hand-eye error
// shifts the mask accordingly).
cv::Mat instrumentMask(const mjModel* m, const mjData* d, const std::vector<int>& geoms,
                       const render::PinholeCamera& camera, int grow_px);

}  // namespace needlebench::vision
