#include "sim/grip.hpp"

#include <algorithm>
#include <map>

#include <mujoco/mujoco.h>

namespace needlebench::sim {

double Grip::bladeForce(int b) const {
  double f = 0.0;
  for (const auto& c : blade[static_cast<std::size_t>(b)]) f += c.normal_force;
  return f;
}

double Grip::squeeze() const { return std::min(bladeForce(0), bladeForce(1)); }

geometry::Vec3 Grip::centre() const {
  geometry::Vec3 sum = geometry::Vec3::Zero();
  double weight = 0.0;
  for (const auto& contacts : blade) {
    for (const auto& c : contacts) {
      sum += c.normal_force * c.position;
      weight += c.normal_force;
    }
  }
  return weight > 0.0 ? geometry::Vec3(sum / weight) : geometry::Vec3::Zero();
}

int Grip::mainSegment() const {
  std::map<int, double> by_segment;
  for (const auto& contacts : blade) {
    for (const auto& c : contacts) by_segment[c.segment] += c.normal_force;
  }
  if (by_segment.empty()) return -1;
  return std::max_element(by_segment.begin(), by_segment.end(),
                          [](const auto& a, const auto& b) { return a.second < b.second; })
      ->first;
}

double Grip::maxPenetration() const {
  double worst = 0.0;
  for (const auto& contacts : blade) {
    for (const auto& c : contacts) worst = std::max(worst, c.penetration);
  }
  return worst;
}

Grip readGrip(const World& world, int arm) {
  Grip grip;
  const mjModel* m = world.model();
  const mjData* d = world.data();
  const ArmIndex& a = world.index().arm[static_cast<std::size_t>(arm)];
  const auto& geom_segment = world.index().geom_segment;
  auto segmentOf = [&](int geom) { return geom_segment[static_cast<std::size_t>(geom)]; };
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& con = d->contact[i];
    for (std::size_t b = 0; b < 2; ++b) {
      const auto& geoms = a.blade_geoms[b];
      int other = -1;
      if (std::find(geoms.begin(), geoms.end(), con.geom1) != geoms.end()) other = con.geom2;
      if (std::find(geoms.begin(), geoms.end(), con.geom2) != geoms.end()) other = con.geom1;
      const int segment = other < 0 ? -1 : segmentOf(other);
      if (segment < 0) continue;
      double force[6];
      mj_contactForce(m, d, i, force);
      grip.blade[b].push_back(
          {segment, force[0], -con.dist, geometry::Vec3(con.pos[0], con.pos[1], con.pos[2])});
    }
  }
  return grip;
}

std::string otherNeedleContacts(const World& world, int arm) {
  const mjModel* m = world.model();
  const mjData* d = world.data();
  const auto& segment_of = world.index().geom_segment;
  const auto& blades = world.index().arm[static_cast<std::size_t>(arm)].blade_geoms;
  std::vector<std::string> names;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    const bool needle1 = segment_of[static_cast<std::size_t>(c.geom1)] >= 0;
    const bool needle2 = segment_of[static_cast<std::size_t>(c.geom2)] >= 0;
    if (needle1 == needle2) continue;
    const int other = needle1 ? c.geom2 : c.geom1;
    bool insert = false;
    for (const auto& b : blades) insert = insert || std::find(b.begin(), b.end(), other) != b.end();
    const std::string name = mj_id2name(m, mjOBJ_GEOM, other);
    if (!insert && std::find(names.begin(), names.end(), name) == names.end()) {
      names.push_back(name);
    }
  }
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

bool holdsNeedle(const World& world, int arm, double min_force) {
  if (world.attachedArm() == arm) return true;  // held by construction
  const Grip grip = readGrip(world, arm);
  return grip.bladeForce(0) >= min_force && grip.bladeForce(1) >= min_force;
}

double needleSpeed(const World& world) {
  const mjModel* m = world.model();
  const mjData* d = world.data();
  double mass = 0.0;
  geometry::Vec3 momentum = geometry::Vec3::Zero();
  for (const int body : world.index().segment_body) {
    mjtNum v[6];  // rotational, then linear, at the body's centre of mass, world orientation
    mj_objectVelocity(m, d, mjOBJ_BODY, body, v, 0);
    momentum += m->body_mass[body] * geometry::Vec3(v[3], v[4], v[5]);
    mass += m->body_mass[body];
  }
  return mass > 0.0 ? momentum.norm() / mass : 0.0;
}

}  // namespace needlebench::sim
