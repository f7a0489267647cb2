// Where the instruments' distal parts (wrist, clevis, jaw blades) fall in an endoscope image,
// from the arms' kinematics: the robot knows where its tools are, and the needle tracker must
// not take a light-grey jaw blade for wire.
#pragma once

#include <vector>

#include <mujoco/mujoco.h>
#include <opencv2/core.hpp>

#include "render/camera.hpp"
#include "sim/world.hpp"

namespace needlebench::vision {

// The geoms of both arms on the wrist pitch link and the bodies beyond it.
std::vector<int> distalInstrumentGeoms(const mjModel* m, const sim::SceneIndex& index);

// CV_8U image of the camera's size, 255 on each geom's silhouette, grown by `grow_px`: boxes
// (and other shapes) as the convex hull of their projected bounding box, capsules and spheres
// as thick segments and discs. Geom poses come from `d` (after mj_kinematics); `camera` is
// where the caller believes the camera is (a calibration error shifts the mask accordingly).
cv::Mat instrumentMask(const mjModel* m, const mjData* d, const std::vector<int>& geoms,
                       const render::PinholeCamera& camera, int grow_px);

}  // namespace needlebench::vision
