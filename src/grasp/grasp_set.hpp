// D_grasp: the discrete set of grasps of the paper's planner (after Liu & Cavusoglu), and the
// geometry of a grasp: where the tool tip is relative to the needle.
//
// A grasp is (position along the arc, depth of the wire between the jaws, jaw tilt, roll of the
// gripper about the needle tangent). In the tool-tip frame the wire crosses the jaws at
// z7 = jaw_length - depth, in the jaw plane (normal y7), tilted by `tilt` from x7 about y7.
// At roll 0 the jaws point along the needle normal Z_p; roll turns them about the tangent T_p.
#pragma once

#include <string>
#include <vector>

#include "geometry/needle_arc.hpp"
#include "geometry/pose.hpp"

namespace needlebench::grasp {

struct Grasp {
  int id = -1;           // index in its GraspSet
  double arc_angle = 0;  // rad from the needle base (0) toward the tip (arc)
  double depth = 0.004;  // m from the jaw tip to the wire
  double tilt = 0;       // rad
  double roll = 0;       // rad
};

// The grid, as lists of values (SI units). Every combination is a grasp.
struct GraspSetSpec {
  std::vector<double> arc_angles;
  std::vector<double> depths;
  std::vector<double> tilts;
  std::vector<double> rolls;
  // A default grid sized for fast planning: 7 positions x 1 depth x 3 tilts x 4 rolls = 84.
  static GraspSetSpec paperDefault();
};

class GraspSet {
 public:
  GraspSet(const GraspSetSpec& spec, const geometry::NeedleShape& shape, double jaw_length);
  int size() const { return static_cast<int>(grasps_.size()); }
  const Grasp& operator[](int id) const { return grasps_[static_cast<std::size_t>(id)]; }
  const std::vector<Grasp>& all() const { return grasps_; }
  const geometry::NeedleShape& shape() const { return shape_; }
  double jawLength() const { return jaw_length_; }

  // needle_T_tip: the tool-tip frame in the needle frame when holding with grasp `g`.
  geometry::Pose needleToTip(const Grasp& g) const;
  // The wire frame at the grasp point in the tip frame (x along the wire).
  geometry::Pose tipToWire(const Grasp& g) const;
  // Arc frame (T_p, -R_p, Z_p) at the grasp point, in the needle frame.
  geometry::Pose graspPointFrame(const Grasp& g) const;

 private:
  std::vector<Grasp> grasps_;
  geometry::NeedleShape shape_;
  double jaw_length_;
};

std::string describe(const Grasp& g);

}  // namespace needlebench::grasp
