#include "sim/grasp_lock.hpp"

#include <mujoco/mujoco.h>

namespace needlebench::sim {
namespace {

// MuJoCo 2.2 weld data: [0..2] anchor on body2, [3..5] body2's position in body1's frame,
// [6..9] body2's orientation relative to body1 (w x y z), [10] torque scale.
void writeRelativePose(World& world, int eq) {
  mjModel* m = world.model();
  const mjData* d = world.data();
  const int b1 = m->eq_obj1id[eq];
  const int b2 = m->eq_obj2id[eq];
  const geometry::Pose p1 = geometry::poseFromMujoco(d->xpos + 3 * b1, d->xquat + 4 * b1);
  const geometry::Pose p2 = geometry::poseFromMujoco(d->xpos + 3 * b2, d->xquat + 4 * b2);
  double* data = m->eq_data + mjNEQDATA * eq;
  data[0] = data[1] = data[2] = 0.0;
  geometry::poseToMujoco(p1.inverse() * p2, data + 3, data + 6);
  data[10] = 1.0;
}

}  // namespace

std::array<std::vector<PadContact>, 2> jawNeedleContacts(const World& world, int arm) {
  std::array<std::vector<PadContact>, 2> result;
  const mjModel* m = world.model();
  const mjData* d = world.data();
  const ArmIndex& a = world.index().arm[static_cast<std::size_t>(arm)];
  const auto& seg_geoms = world.index().segment_geom;
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    for (int pad = 0; pad < 2; ++pad) {
      const int pad_geom = a.pad_geom[static_cast<std::size_t>(pad)];
      int other = -1;
      if (con.geom1 == pad_geom) other = con.geom2;
      if (con.geom2 == pad_geom) other = con.geom1;
      if (other < 0) continue;
      for (std::size_t s = 0; s < seg_geoms.size(); ++s) {
        if (seg_geoms[s] != other) continue;
        double force[6];
        mj_contactForce(m, d, c, force);
        result[static_cast<std::size_t>(pad)].push_back(
            {static_cast<int>(s), force[0], geometry::Vec3(con.pos[0], con.pos[1], con.pos[2])});
      }
    }
  }
  return result;
}

void lockGrasp(World& world, int arm, int segment) {
  releaseGrasp(world, arm);
  mjModel* m = world.model();
  const ArmIndex& a = world.index().arm[static_cast<std::size_t>(arm)];
  const int eq = a.lock_eq[static_cast<std::size_t>(segment)];
  writeRelativePose(world, eq);
  m->eq_active[eq] = 1;
  for (int pad : a.pad_geom) {
    m->geom_contype[pad] = 0;
    m->geom_conaffinity[pad] = 0;
  }
}

void releaseGrasp(World& world, int arm) {
  mjModel* m = world.model();
  const mjModel* original = world.scene().model();
  const ArmIndex& a = world.index().arm[static_cast<std::size_t>(arm)];
  for (int eq : a.lock_eq) m->eq_active[eq] = 0;
  for (int pad : a.pad_geom) {
    m->geom_contype[pad] = original->geom_contype[pad];
    m->geom_conaffinity[pad] = original->geom_conaffinity[pad];
  }
}

std::optional<int> lockedSegment(const World& world, int arm) {
  const ArmIndex& a = world.index().arm[static_cast<std::size_t>(arm)];
  for (std::size_t s = 0; s < a.lock_eq.size(); ++s) {
    if (world.model()->eq_active[a.lock_eq[s]]) return static_cast<int>(s);
  }
  return std::nullopt;
}

void relockAtCurrentPose(World& world, int arm) {
  if (auto s = lockedSegment(world, arm)) {
    writeRelativePose(world, world.index().arm[static_cast<std::size_t>(arm)].lock_eq[*s]);
  }
}

}  // namespace needlebench::sim
