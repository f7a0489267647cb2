#include "sim/scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>

#include "robot/psm_kinematics.hpp"

namespace needlebench::sim {
namespace {

using geometry::Mat3;
using geometry::Pose;
using geometry::Quat;
using geometry::Vec3;

constexpr double kPi = 3.14159265358979323846;

// Collision bits: an arm collides with the table, the needle and the other arm, never itself.
// In the physics the needle has two collision geometries: the wire (sub-capsules and the point,
// bit kBitWire) that only the jaw inserts touch (kBitInsert), and a coarse hull (one capsule per
// segment, kBitNeedle) for everything else: far fewer pairs to test, and none of them decides
// how the jaws hold the wire.
constexpr int kBitTable = 1;
constexpr int kBitPsm1 = 2;
constexpr int kBitNeedle = 4;
constexpr int kBitPsm2 = 8;
constexpr int kBitWire = 16;
constexpr int kBitInsert = 32;

int armBit(int arm) { return arm == 0 ? kBitPsm1 : kBitPsm2; }
int otherArmBit(int arm) { return arm == 0 ? kBitPsm2 : kBitPsm1; }

std::string vec(const Vec3& v) {
  std::ostringstream s;
  s.precision(12);
  s << v.x() << ' ' << v.y() << ' ' << v.z();
  return s.str();
}

std::string quat(const Mat3& r) {
  const Quat q(r);
  std::ostringstream s;
  s.precision(12);
  s << q.w() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z();
  return s.str();
}

std::string num(double x) {
  std::ostringstream s;
  s.precision(12);
  s << x;
  return s.str();
}

Mat3 rotX(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }
Mat3 rotZ(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }

// The blades do not collide with each other, so their joint limit stops them just past closed
// instead of letting them cross (the dVRK's negative jaw angles mean squeezing, not crossing).
constexpr double kJawOvertravel = -0.03;
// The needle's surface is drawn on pieces of arc that the shape fixes, not the dynamics: at least
// kArcPieces pieces (18 deg each on the 180 deg needle), a whole number per segment. Each piece
// is one hull capsule around its chord, and kSubCapsules wire capsules along the arc (within
// 0.01 mm and 2.3 deg of the circle); the last piece is the point's cone. A segment (one rigid
// body) carries the pieces on its arc, so that fewer segments coarsen the bending only, never
// the shape the jaws, the table and the planner meet.
constexpr int kArcPieces = 10;
constexpr int kSubCapsules = 4;
int arcPiecesPerSegment(const geometry::NeedleShape& shape) {
  return (kArcPieces + shape.segments - 1) / shape.segments;
}

double arcPieceAngle(const geometry::NeedleShape& shape) {
  return shape.arc / static_cast<double>(shape.segments * arcPiecesPerSegment(shape));
}

// Nominal grasp depth (m from the jaw tip) at which the squeeze is specified.
constexpr double kNominalDepth = 0.004;

// Torque limit of one blade's drive: the squeeze at the nominal depth.
double bladeTorque(const SceneSpec& spec) {
  return spec.grip.squeeze * (spec.jaw.length - kNominalDepth);
}

// Two blades pivoting on the yaw axis (z6 = -x7). Each joint value is half the opening angle, so
// the dVRK jaw angle is psmN_jaw1 + psmN_jaw2. In the yaw-link frame the jaws extend along +y6
// (= z7) and open along x6 (= -y7).
std::string collision(int contype, int conaffinity) {
  return " contype=\"" + std::to_string(contype) + "\" conaffinity=\"" +
         std::to_string(conaffinity) + "\"";
}

void writeJaws(std::ostringstream& x, const SceneSpec& spec, const std::string& p,
               const std::string& indent, const std::string& coll, const std::string& insert_coll) {
  const auto& jaw_limit = robot::largeNeedleDriver().jaw_limit;
  const JawGeometry& j = spec.jaw;
  const GripPhysics& grip = spec.grip;
  // Blade damping sets the opening/closing speed: torque limit / damping = half the jaw speed.
  const double damping = bladeTorque(spec) / (0.5 * grip.jaw_speed);
  x << indent << "<geom name=\"" << p << "clevis\" type=\"sphere\" size=\"0.002\" "
    << "rgba=\"0.6 0.6 0.62 1\"" << coll << "/>\n";
  const double pad_end = j.length - grip.nose_length;
  const double nominal_lever = j.length - kNominalDepth;
  const double face_angle = std::asin(spec.needle.shape.wire_radius / nominal_lever);
  for (int blade = 0; blade < 2; ++blade) {
    const std::string name = p + "jaw" + std::to_string(blade + 1);
    const double side = blade == 0 ? -1.0 : 1.0;  // blade 1 on -x6, blade 2 on +x6
    x << indent << "<body name=\"" << name << "_link\">\n";
    x << indent << "  <joint name=\"" << name << "\" type=\"hinge\" axis=\"0 0 " << num(-side)
      << "\" range=\"" << num(kJawOvertravel) << ' ' << num(0.5 * jaw_limit.upper)
      << "\" limited=\"true\" armature=\"" << num(spec.arm.blade_armature) << "\" damping=\""
      << num(damping) << "\"/>\n";
    x << indent << "  <inertial pos=\"0 " << num(0.5 * j.length)
      << " 0\" mass=\"0.001\" diaginertia=\"1e-8 1e-8 1e-8\"/>\n";
    // The blade, for the eye only; what touches the wire is its insert below.
    x << indent << "  <geom name=\"" << name << "_blade\" type=\"box\" pos=\""
      << vec(Vec3(side * 0.5 * j.thickness, 0.5 * pad_end, 0.0)) << "\" size=\""
      << vec(Vec3(0.5 * j.thickness, 0.5 * pad_end, 0.5 * j.width))
      << "\" rgba=\"0.75 0.75 0.78 1\" contype=\"0\" conaffinity=\"0\"/>\n";
    // The gripping insert: two serration ridges along the jaw, at a quarter of the width either
    // side of its centre line. A wire across them touches each once: two contact points whose
    // spread resists pivoting as a uniformly loaded line across the whole width does
    // (mu N w / 4, see GripPhysics). The insert faces are ground at half the jaw angle that holds
    // the wire at the nominal depth, so they close parallel on the wire wherever it lies along
    // the jaw and at whatever tilt (hinged jaws with flat faces would touch a tilted wire at one
    // point only, and push any wire toward the tip).
    const double r = grip.ridge_radius;
    const Vec3 face_out(side * std::cos(face_angle), std::sin(face_angle), 0.0);
    auto facePoint = [&](double y) {
      return Vec3(side * (nominal_lever - y) * std::tan(face_angle), y, 0.0);
    };
    for (int ridge = 0; ridge < 2; ++ridge) {
      const Vec3 across(0.0, 0.0, (ridge == 0 ? -0.25 : 0.25) * j.width);
      x << indent << "  <geom name=\"" << name << "_ridge" << ridge
        << "\" class=\"grip\" type=\"capsule\" size=\"" << num(r) << "\" fromto=\""
        << vec(facePoint(j.pad_start) + r * face_out + across) << ' '
        << vec(facePoint(pad_end) + r * face_out + across) << "\" rgba=\"0.55 0.55 0.58 1\""
        << insert_coll << "/>\n";
    }
    // The nose: chamfered back from the insert's end by nose_chamfer, so a wire on it is pushed
    // toward the tip. A box hinged at the insert's end edge, turned away from the gap.
    const double c = grip.nose_chamfer - face_angle;  // relative to the blade's own axis
    const Vec3 hinge = facePoint(pad_end);
    const Vec3 along(side * std::sin(c), std::cos(c), 0.0);    // chamfer face direction
    const Vec3 inward(side * std::cos(c), -std::sin(c), 0.0);  // into the blade material
    const double nose_len = grip.nose_length / std::cos(c);
    const Vec3 centre = hinge + 0.5 * nose_len * along + 0.5 * j.thickness * inward;
    const Mat3 turn = rotZ(-side * c);
    x << indent << "  <geom name=\"" << name << "_nose\" class=\"grip\" type=\"box\" pos=\""
      << vec(centre) << "\" quat=\"" << quat(turn) << "\" size=\""
      << vec(Vec3(0.5 * j.thickness, 0.5 * nose_len, 0.5 * j.width))
      << "\" rgba=\"0.68 0.68 0.7 1\"" << insert_coll << "/>\n";
    x << indent << "</body>\n";
  }
}

void writeArm(std::ostringstream& x, const SceneSpec& spec, int arm, NeedleGeometry geometry) {
  const auto& g = robot::largeNeedleDriver();
  const std::string p = "psm" + std::to_string(arm + 1) + "_";
  const Pose& base = spec.rcm[static_cast<std::size_t>(arm)];
  const int self = armBit(arm);
  const int affinity = kBitTable | kBitNeedle | otherArmBit(arm);
  const std::string coll = collision(self, affinity);
  // The inserts touch the wire, the table and the other arm, not the needle's coarse hull.
  const std::string insert_coll =
      geometry == NeedleGeometry::kContact
          ? collision(self | kBitInsert, kBitTable | otherArmBit(arm) | kBitWire)
          : coll;
  x << "    <body name=\"" << p << "rcm\" pos=\"" << vec(base.translation()) << "\" quat=\""
    << quat(base.linear()) << "\">\n";
  x << "      <geom type=\"sphere\" size=\"0.003\" rgba=\"1 0.4 0.1 0.6\" contype=\"0\" "
       "conaffinity=\"0\" group=\"2\"/>\n";
  // One body per DH row: pos = (a, -d sin(alpha), d cos(alpha)), quat = Rx(alpha) Rz(offset).
  static const char* kBodyNames[robot::kArmJoints] = {
      "yaw_link", "pitch_link", "insertion_link", "roll_link", "wrist_pitch_link", "tool_yaw_link"};
  std::string indent = "      ";
  for (int i = 0; i < robot::kArmJoints; ++i) {
    const auto& row = g.dh[static_cast<std::size_t>(i)];
    const bool prismatic = row.type == robot::JointType::kPrismatic;
    const double d = row.d;
    const double offset = prismatic ? 0.0 : row.theta_offset;
    const Vec3 pos(row.a, -d * std::sin(row.alpha), d * std::cos(row.alpha));
    x << indent << "<body name=\"" << p << kBodyNames[i] << "\" pos=\"" << vec(pos) << "\" quat=\""
      << quat(rotX(row.alpha) * rotZ(offset)) << "\">\n";
    const auto& lim = g.limits[static_cast<std::size_t>(i)];
    const auto& jp = spec.arm.joint[i];
    x << indent << "  <joint name=\"" << p << g.joint_names[static_cast<std::size_t>(i)]
      << "\" type=\"" << (prismatic ? "slide" : "hinge") << "\" axis=\"0 0 1\" range=\""
      << num(lim.lower) << ' ' << num(lim.upper) << "\" limited=\"true\" armature=\""
      << num(jp.armature) << "\" damping=\"" << num(jp.damping) << "\"/>\n";
    const double inertia = spec.arm.link_inertia[i];
    x << indent << "  <inertial pos=\"0 0 0\" mass=\"" << num(spec.arm.link_mass[i])
      << "\" diaginertia=\"" << num(inertia) << ' ' << num(inertia) << ' ' << num(inertia)
      << "\"/>\n";
    if (i == 2) {
      // Instrument shaft (8 mm): its body frame origin is 0.4162 m behind the wrist.
      x << indent << "  <geom name=\"" << p << "shaft\" type=\"capsule\" size=\"0.004\" "
        << "fromto=\"0 0 0.2162 0 0 0.4102\" rgba=\"0.25 0.25 0.28 1\"" << coll << "/>\n";
    } else if (i == 4) {
      x << indent << "  <geom name=\"" << p << "wrist\" type=\"capsule\" size=\"0.0025\" "
        << "fromto=\"0 0 0 " << num(g.pitch_to_yaw()) << " 0 0\" rgba=\"0.6 0.6 0.62 1\"" << coll
        << "/>\n";
    } else if (i == 5) {
      writeJaws(x, spec, p, indent + "  ", coll, insert_coll);
      // The tool-tip site: DH row 7, a fixed frame on the yaw link.
      const auto& tip = g.dh[6];
      x << indent << "  <site name=\"" << p << "tool_tip\" pos=\"0 0 0\" quat=\""
        << quat(rotX(tip.alpha) * rotZ(tip.theta_offset)) << "\" size=\"0.0008\" "
        << "rgba=\"0 1 0 0.5\" group=\"2\"/>\n";
    }
    indent += "  ";
  }
  for (int i = robot::kArmJoints - 1; i >= 0; --i) {
    indent.resize(indent.size() - 2);
    x << indent << "</body>\n";
  }
  x << "    </body>\n";
}

// Writes segment i (and, recursively, the rest of its branch) as a child of segment `parent`
// (-1: the needle frame body). The ball joint sits at the point shared with the parent: the
// segment's start when the branch runs toward the tip, its end when it runs toward the base.
void writeSegment(std::ostringstream& x, const SceneSpec& spec, NeedleGeometry geometry, int i,
                  int parent, double chord, const std::string& indent) {
  const NeedleModel& n = spec.needle;
  const Pose parent_pose = parent < 0 ? Pose::Identity() : needleSegmentRestPose(n.shape, parent);
  const Pose local = parent_pose.inverse() * needleSegmentRestPose(n.shape, i);
  x << indent << "<body name=\"needle_seg" << i << "\" pos=\"" << vec(local.translation())
    << "\" quat=\"" << quat(local.linear()) << "\">\n";
  if (parent >= 0) {
    const bool toward_tip = i > parent;
    x << indent << "  <joint name=\"needle_bend" << i << "\" type=\"ball\" pos=\""
      << (toward_tip ? "0" : num(chord)) << " 0 0\" stiffness=\"" << num(jointStiffness(n))
      << "\" damping=\"" << num(jointDamping(n, spec.timestep)) << "\" armature=\""
      << num(jointArmature(n, spec.timestep)) << "\"/>\n";
  }
  // The coarse hull: each arc piece's chord, thickened by the arc's sagitta over the piece so that
  // it contains the wire. The whole needle for collision checks; in the physics, beside the wire.
  const Pose to_body = needleSegmentRestPose(n.shape, i).inverse();
  const auto at = [&](double phi) -> Vec3 {
    return to_body * geometry::arcFrame(n.shape, phi).translation();
  };
  const int per_segment = arcPiecesPerSegment(n.shape);
  const double step = arcPieceAngle(n.shape);
  const double sagitta = n.shape.radius * (1.0 - std::cos(0.5 * step));
  for (int h = 0; h < per_segment; ++h) {
    const int k = i * per_segment + h;
    x << indent << "  <geom name=\"needle_hull" << k << "\" class=\""
      << (geometry == NeedleGeometry::kCoarse ? "needle" : "needle_hull") << "\" size=\""
      << num(n.shape.wire_radius + sagitta) << "\" fromto=\"" << vec(at(step * k)) << ' '
      << vec(at(step * (k + 1))) << "\"/>\n";
  }
  if (geometry == NeedleGeometry::kContact) {
    int j = 0;
    for (const NeedlePiece& piece : needleContactPieces(n.shape)) {
      if (piece.segment != i) continue;
      if (piece.radius_to == 0.0) {
        // The point: a cone from the full wire to the tip (mesh "needle_point", along its x),
        // on the chord of the last arc piece, coloured so that the tip end is visibly distinct.
        const Vec3 from = to_body * piece.from;
        const Vec3 axis = (to_body * piece.to - from).normalized();
        const Mat3 frame =
            Eigen::Quaterniond::FromTwoVectors(Vec3::UnitX(), axis).toRotationMatrix();
        x << indent << "  <geom name=\"needle_geom" << i
          << "\" class=\"needle\" type=\"mesh\" mesh=\"needle_point\" pos=\"" << vec(from)
          << "\" quat=\"" << quat(frame) << "\" rgba=\"0.3 0.35 0.8 1\"/>\n";
      } else {
        x << indent << "  <geom name=\"needle_geom" << i << '_' << j++
          << "\" class=\"needle\" fromto=\"" << vec(to_body * piece.from) << ' '
          << vec(to_body * piece.to) << "\"/>\n";
      }
    }
  }
  const std::string inner = indent + "  ";
  if (parent < 0) {
    if (i + 1 < n.shape.segments) writeSegment(x, spec, geometry, i + 1, i, chord, inner);
    if (i - 1 >= 0) writeSegment(x, spec, geometry, i - 1, i, chord, inner);
  } else if (i > parent && i + 1 < n.shape.segments) {
    writeSegment(x, spec, geometry, i + 1, i, chord, inner);
  } else if (i < parent && i - 1 >= 0) {
    writeSegment(x, spec, geometry, i - 1, i, chord, inner);
  }
  x << indent << "</body>\n";
}

// The segment the needle's chain branches from (welded to the needle's frame body).
int middleSegment(const geometry::NeedleShape& shape) { return shape.segments / 2; }

double chordLength(const geometry::NeedleShape& shape) {
  return 2.0 * shape.radius * std::sin(0.5 * shape.arc / static_cast<double>(shape.segments));
}

// The needle point's cone along x: a base circle of the wire's radius at 0, the apex at `chord`.
void writePointMesh(std::ostringstream& x, const geometry::NeedleShape& shape) {
  constexpr int kSides = 12;
  x << "    <mesh name=\"needle_point\" vertex=\"";
  for (int k = 0; k < kSides; ++k) {
    const double a = 2.0 * kPi * k / kSides;
    x << vec(Vec3(0.0, shape.wire_radius * std::cos(a), shape.wire_radius * std::sin(a))) << ' ';
  }
  x << vec(Vec3(2.0 * shape.radius * std::sin(0.5 * arcPieceAngle(shape)), 0.0, 0.0)) << "\"/>\n";
}

void writeNeedle(std::ostringstream& x, const SceneSpec& spec, NeedleGeometry geometry) {
  const NeedleModel& n = spec.needle;
  const auto& shape = n.shape;
  const double chord = chordLength(shape);
  // The needle frame starts at the workspace centre; trials place it where they need it.
  x << "    <body name=\"needle\" pos=\"" << vec(spec.workspace_centre) << "\">\n";
  x << "      <freejoint name=\"needle_free\"/>\n";
  x << "      <site name=\"needle_centre\" size=\"0.0005\" rgba=\"1 1 0 0.5\" group=\"2\"/>\n";
  // The frame body carries no mass of its own; the segments hang from it. A tiny inertial keeps
  // MuJoCo's compiler content without changing the needle's dynamics measurably.
  x << "      <inertial pos=\"0 0 0\" mass=\"1e-7\" diaginertia=\"1e-13 1e-13 1e-13\"/>\n";
  // The chain branches from the middle segment (welded to the frame body) toward both ends:
  // half the depth of a chain rooted at one end, which MuJoCo's factorisation rewards.
  const int middle = middleSegment(shape);
  writeSegment(x, spec, geometry, middle, -1, chord, "      ");
  x << "    </body>\n";
}

// The tissue background (Background::kTissue). Visual constants, not physics: colours in linear
// RGB [0, 1], light intensities as MuJoCo's light coefficients.
constexpr const char* kTissueTextureFile = "needlebench_tissue.tex";
// One texture over the whole 0.3 m table (no repeats in view): 0.29 mm a texel, about what an
// endoscope pixel covers there (0.25 mm at 640x480).
constexpr int kTissueTextureSize = 1024;

// An integer hash of a lattice point and a salt, to [0, 1).
double latticeValue(int x, int y, std::uint32_t salt) {
  std::uint32_t h = static_cast<std::uint32_t>(x) * 0x8da6b343u ^
                    static_cast<std::uint32_t>(y) * 0xd8163841u ^ salt * 0xcb1ab31fu;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return static_cast<double>(h & 0xffffffu) / static_cast<double>(0x1000000u);
}

double smooth(double t) { return t * t * (3.0 - 2.0 * t); }

// Value noise at (x, y) in lattice units.
double valueNoise(double x, double y, std::uint32_t salt) {
  const double fx0 = std::floor(x);
  const double fy0 = std::floor(y);
  const int x0 = static_cast<int>(fx0);
  const int y0 = static_cast<int>(fy0);
  const double fx = smooth(x - fx0);
  const double fy = smooth(y - fy0);
  const auto at = [&](int i, int j) { return latticeValue(i, j, salt); };
  const double top = at(x0, y0) + fx * (at(x0 + 1, y0) - at(x0, y0));
  const double bottom = at(x0, y0 + 1) + fx * (at(x0 + 1, y0 + 1) - at(x0, y0 + 1));
  return top + fy * (bottom - top);
}

// Octaves of value noise at (u, v) in [0, 1)^2, from `cells` lattice cells across on, each
// twice as fine, half as strong and turned by 0.6 rad against the last (so that no lattice
// direction shows), in [0, 1].
double fractalNoise(double u, double v, double cells, int octaves, std::uint32_t salt) {
  double sum = 0.0, weight = 0.0, amplitude = 1.0;
  double x = u * cells, y = v * cells;
  const double c = std::cos(0.6), s = std::sin(0.6);
  for (int o = 0; o < octaves; ++o) {
    sum += amplitude * valueNoise(x, y, salt + static_cast<std::uint32_t>(o));
    weight += amplitude;
    amplitude *= 0.5;
    const double xr = 2.0 * (c * x - s * y) + 17.3;
    y = 2.0 * (s * x + c * y) + 5.1;
    x = xr;
  }
  return sum / weight;
}

double mix(double a, double b, double t) { return a + (b - a) * t; }

void writeTissueAssets(std::ostringstream& x) {
  x << "    <texture name=\"tissue_mottled\" type=\"2d\" file=\"" << kTissueTextureFile << "\"/>\n"
    << "    <material name=\"tissue\" texture=\"tissue_mottled\" texrepeat=\"1 1\" "
       "specular=\"0.35\" shininess=\"0.3\" reflectance=\"0\"/>\n"
    // Polished steel: the wire's highlights under the endoscope's light.
    << "    <material name=\"needle_steel\" specular=\"0.9\" shininess=\"0.85\" "
       "reflectance=\"0\"/>\n";
}

// The endoscope's light: a spotlight at the midpoint of the stereo pair (the scope's tip, fixed
// in the world as the cameras are) along the view axis; no shadows (they would fall straight
// behind what casts them, as seen from the lens).
void writeEndoscopeLight(std::ostringstream& x, const SceneSpec& spec) {
  const Vec3 forward = (spec.workspace_centre - spec.endoscope_position).normalized();
  x << "    <light name=\"endoscope_light\" pos=\"" << vec(spec.endoscope_position) << "\" dir=\""
    << vec(forward)
    << "\" directional=\"false\" castshadow=\"false\" cutoff=\"50\" exponent=\"15\" "
       "attenuation=\"1 0 0\" ambient=\"0 0 0\" diffuse=\"0.95 0.9 0.85\" "
       "specular=\"0.7 0.7 0.7\"/>\n";
}

}  // namespace

double jointStiffness(const NeedleModel& needle) {
  const double d = 2.0 * needle.shape.wire_radius;
  const double second_moment = kPi * d * d * d * d / 64.0;
  return needle.material.youngs_modulus * second_moment / chordLength(needle.shape);
}

double jointArmature(const NeedleModel& needle, double timestep) {
  const double omega = needle.material.bending_omega_dt / timestep;
  return jointStiffness(needle) / (omega * omega);
}

double jointDamping(const NeedleModel& needle, double timestep) {
  return 2.0 * needle.material.bending_damping_ratio *
         std::sqrt(jointStiffness(needle) * jointArmature(needle, timestep));
}

SceneSpec::SceneSpec() {
  // RCMs 8 cm to either side of and 12 cm above the workspace, shafts pointing at its centre.
  const double tilt = std::atan2(0.08, 0.12);
  const Mat3 tilt_toward_plus_x = Eigen::AngleAxisd(-tilt, Vec3::UnitY()).toRotationMatrix();
  rcm[0] = geometry::makePose(workspace_centre + Vec3(-0.08, 0.0, 0.12), tilt_toward_plus_x);
  rcm[1] = geometry::makePose(workspace_centre + Vec3(0.08, 0.0, 0.12),
                              Mat3(rotZ(kPi) * tilt_toward_plus_x));
}

geometry::Pose endoscopeCameraPose(const SceneSpec& spec, int side) {
  const Vec3 right = Vec3::UnitX();
  const Vec3 position =
      spec.endoscope_position + (side == 0 ? -0.5 : 0.5) * spec.endoscope_baseline * right;
  const Vec3 forward = (spec.workspace_centre - spec.endoscope_position).normalized();
  const Vec3 z = -forward;
  const Vec3 x = (right - right.dot(z) * z).normalized();
  Mat3 r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return geometry::makePose(position, r);
}

geometry::Pose needleSegmentRestPose(const geometry::NeedleShape& shape, int segment) {
  const double step = shape.arc / static_cast<double>(shape.segments);
  const double phi = step * static_cast<double>(segment);
  const Pose start = geometry::arcFrame(shape, phi);
  const Pose middle = geometry::arcFrame(shape, phi + 0.5 * step);  // chord direction
  return geometry::makePose(start.translation(), Mat3(middle.linear()));
}

double needlePointArc(const geometry::NeedleShape& shape) { return arcPieceAngle(shape); }

std::vector<NeedlePiece> needleContactPieces(const geometry::NeedleShape& shape) {
  std::vector<NeedlePiece> pieces;
  const int per_segment = arcPiecesPerSegment(shape);
  const int last = shape.segments * per_segment - 1;
  const double step = arcPieceAngle(shape);
  const auto at = [&](double phi) -> Vec3 { return geometry::arcFrame(shape, phi).translation(); };
  for (int k = 0; k < last; ++k) {
    // Sub-capsules along the arc: the surface follows the circle to within
    // R (1 - cos(step / 2 kSubCapsules)), while the segment stays one rigid body.
    for (int j = 0; j < kSubCapsules; ++j) {
      pieces.push_back({k / per_segment, at(step * (k + double(j) / kSubCapsules)),
                        at(step * (k + double(j + 1) / kSubCapsules)), shape.wire_radius,
                        shape.wire_radius});
    }
  }
  pieces.push_back({shape.segments - 1, at(step * last), at(shape.arc), shape.wire_radius, 0.0});
  return pieces;
}

std::string buildSceneXml(const SceneSpec& spec, NeedleGeometry needle_geometry) {
  std::ostringstream x;
  const GripPhysics& grip = spec.grip;
  const auto& n = spec.needle;
  x << "<!-- needlebench dual-PSM scene. Generated by needlebench (sim::buildSceneXml); do not "
       "edit by hand. -->\n";
  x << "<mujoco model=\"needlebench_dual_psm\">\n";
  x << "  <compiler angle=\"radian\"/>\n";
  x << "  <option timestep=\"" << num(spec.timestep) << "\" iterations=\"" << spec.solver_iterations
    << "\" tolerance=\"" << num(spec.solver_tolerance) << "\" integrator=\""
    << spec.integration.integrator << "\" cone=\"elliptic\" impratio=\"" << num(grip.impratio)
    << "\" gravity=\"0 0 -9.81\"/>\n";
  x << "  <size njmax=\"" << kConstraintRows << "\" nconmax=\"" << kContactSlots << "\"/>\n";
  const bool tissue = spec.background == Background::kTissue;
  x << "  <visual>\n    <global offwidth=\"1280\" offheight=\"1024\"/>\n"
       "    <quality shadowsize=\"2048\"/>\n    <map znear=\"0.01\" zfar=\"5\"/>\n";
  // The headlight sits at the camera too; in the tissue scene the endoscope's spotlight does the
  // lighting and the headlight is only a dim fill.
  x << (tissue ? "    <headlight ambient=\"0.08 0.08 0.08\" diffuse=\"0.15 0.15 0.15\" "
                 "specular=\"0.1 0.1 0.1\"/>\n"
               : "    <headlight ambient=\"0.35 0.35 0.35\" diffuse=\"0.5 0.5 0.5\"/>\n")
    << "  </visual>\n";
  // Jaw inserts take priority in their contacts with the needle: those use the grip's friction,
  // stiffness and condim (sim/physics.hpp). The needle's own values govern its other contacts.
  const std::string grip_solver = "solref=\"" + num(grip.solref_steps * spec.timestep) + ' ' +
                                  num(grip.contact_damping_ratio) + "\" solimp=\"" +
                                  num(grip.solimp) + ' ' + num(grip.solimp) + " 0.001\"";
  x << "  <default>\n";
  x << "    <default class=\"grip\">\n      <geom priority=\"1\" condim=\"4\" friction=\""
    << num(grip.friction) << ' ' << num(grip.torsional_friction) << " 0\" " << grip_solver
    << "/>\n    </default>\n";
  // The needle's geoms: with the coarse geometry alone (collision checks) they collide with
  // everything; in the physics the wire meets the inserts only and the hull (massless, unseen)
  // the rest, the table included.
  const bool contact = needle_geometry == NeedleGeometry::kContact;
  x << "    <default class=\"needle\">\n      <geom type=\"capsule\" size=\""
    << num(n.shape.wire_radius) << "\" density=\"" << num(n.material.density)
    << "\" condim=\"3\" friction=\"" << num(grip.friction) << " 0 0\" " << grip_solver
    << (contact ? collision(kBitWire, kBitInsert)
                : collision(kBitNeedle, kBitTable | kBitPsm1 | kBitPsm2))
    << (tissue ? " material=\"needle_steel\"" : "")
    << " rgba=\"0.85 0.85 0.9 1\"/>\n    </default>\n";
  x << "    <default class=\"needle_hull\">\n      <geom type=\"capsule\" density=\"0\" "
       "condim=\"3\" friction=\""
    << num(grip.friction) << " 0 0\" " << grip_solver << collision(kBitNeedle, kBitTable)
    << " group=\"3\" rgba=\"0.85 0.85 0.9 0.3\"/>\n    </default>\n";
  x << "  </default>\n";
  x << "  <asset>\n";
  if (tissue) {
    writeTissueAssets(x);
  } else {
    x << "    <texture name=\"grid\" type=\"2d\" builtin=\"checker\" width=\"256\" "
         "height=\"256\" rgb1=\"0.55 0.35 0.35\" rgb2=\"0.5 0.32 0.32\"/>\n"
         "    <material name=\"tissue\" texture=\"grid\" texrepeat=\"8 8\" reflectance=\"0\"/>\n";
  }
  writePointMesh(x, n.shape);
  x << "  </asset>\n";
  x << "  <worldbody>\n";
  if (tissue) {
    writeEndoscopeLight(x, spec);
  } else {
    x << "    <light name=\"top\" pos=\"0 0 0.5\" dir=\"0 0 -1\" directional=\"true\" "
         "diffuse=\"0.5 0.5 0.5\"/>\n";
  }
  // The table as seen: a 0.3 m slab of tissue. The table as touched: the plane of its top. A box
  // in the world body overlaps every body's bounding box in MuJoCo's broadphase, so each step
  // tested it against every needle and arm geom (box-capsule, 7 of a held-needle step's 16 us of
  // collision); a plane costs a dot product a geom. Nothing in the workspace reaches the edge.
  x << "    <geom name=\"table_surface\" type=\"box\" size=\"0.15 0.15 0.005\" pos=\""
    << vec(Vec3(spec.workspace_centre.x(), spec.workspace_centre.y(), spec.table_height - 0.005))
    << "\" material=\"tissue\" contype=\"0\" conaffinity=\"0\"/>\n";
  x << "    <geom name=\"table\" type=\"plane\" size=\"0.15 0.15 0.01\" pos=\""
    << vec(Vec3(spec.workspace_centre.x(), spec.workspace_centre.y(), spec.table_height))
    << "\" group=\"3\" rgba=\"0 0 0 0\" contype=\"" << kBitTable << "\" conaffinity=\""
    << (kBitNeedle | kBitPsm1 | kBitPsm2) << "\"/>\n";
  for (int side = 0; side < 2; ++side) {
    const Pose cam = endoscopeCameraPose(spec, side);
    x << "    <camera name=\"" << (side == 0 ? "endo_left" : "endo_right") << "\" pos=\""
      << vec(cam.translation()) << "\" xyaxes=\"" << vec(cam.linear().col(0)) << ' '
      << vec(cam.linear().col(1)) << "\" fovy=\"" << num(spec.endoscope_fovy_deg) << "\"/>\n";
  }
  for (int arm = 0; arm < kArms; ++arm) writeArm(x, spec, arm, needle_geometry);
  writeNeedle(x, spec, needle_geometry);
  x << "  </worldbody>\n";
  // One weld per arm between its distal wrist link (the jaws' carrier) and the needle's middle
  // segment (the root of its chain), inactive: World::attachNeedle sets its relative pose and
  // turns it on (perturbation.hold: attach).
  const AttachmentPhysics& a = spec.attachment;
  x << "  <equality>\n";
  for (int arm = 0; arm < kArms; ++arm) {
    const std::string p = "psm" + std::to_string(arm + 1) + "_";
    x << "    <weld name=\"" << p << "attach\" body1=\"" << p
      << "tool_yaw_link\" body2=\"needle_seg" << middleSegment(n.shape)
      << "\" active=\"false\" solref=\"" << num(a.solref_steps * spec.timestep) << " 1\" solimp=\""
      << num(a.solimp) << ' ' << num(a.solimp) << " 0.001\"/>\n";
  }
  x << "  </equality>\n";
  x << "  <actuator>\n";
  const auto& g = robot::largeNeedleDriver();
  for (int arm = 0; arm < kArms; ++arm) {
    const std::string p = "psm" + std::to_string(arm + 1) + "_";
    for (int i = 0; i < robot::kArmJoints; ++i) {
      const std::string joint = p + g.joint_names[static_cast<std::size_t>(i)];
      x << "    <position name=\"" << joint << "_servo\" joint=\"" << joint << "\" kp=\""
        << num(spec.arm.joint[i].kp) << "\"/>\n";
    }
    for (int blade = 1; blade <= 2; ++blade) {
      const std::string joint = p + "jaw" + std::to_string(blade);
      x << "    <position name=\"" << joint << "_servo\" joint=\"" << joint << "\" kp=\""
        << num(spec.arm.blade_kp) << "\" forcelimited=\"true\" forcerange=\""
        << num(-bladeTorque(spec)) << ' ' << num(bladeTorque(spec)) << "\"/>\n";
    }
  }
  x << "  </actuator>\n";
  x << "</mujoco>\n";
  return x.str();
}

std::vector<SceneAsset> sceneAssets(const SceneSpec& spec) {
  if (spec.background != Background::kTissue) return {};
  return {{kTissueTextureFile, tissueTexture(kTissueTextureSize)}};
}

std::string tissueTexture(int size) {
  const std::int32_t side = size;
  std::string bytes(8 + 3 * static_cast<std::size_t>(size) * static_cast<std::size_t>(size), '\0');
  std::memcpy(&bytes[0], &side, 4);
  std::memcpy(&bytes[4], &side, 4);
  // Colours of the mottling (dark and light pinkish red), of the vessels and of fat.
  constexpr double kDark[3] = {0.50, 0.13, 0.13};
  constexpr double kLight[3] = {0.86, 0.45, 0.42};
  constexpr double kVessel[3] = {0.42, 0.05, 0.09};
  constexpr double kFat[3] = {0.84, 0.62, 0.42};
  std::size_t at = 8;
  for (int row = 0; row < size; ++row) {
    for (int col = 0; col < size; ++col) {
      const double u0 = (col + 0.5) / size;
      const double v0 = (row + 0.5) / size;
      // A gentle warp of the domain, so that blobs and vessels meander.
      const double u = u0 + 0.015 * (fractalNoise(u0, v0, 12, 2, 401) - 0.5);
      const double v = v0 + 0.015 * (fractalNoise(u0, v0, 12, 2, 503) - 0.5);
      // Mottling over the 0.3 m the texture spans: blobs ~1 cm across, detail to ~1 mm.
      const double mottle =
          smooth(std::clamp(1.8 * (fractalNoise(u, v, 30, 4, 11) - 0.5) + 0.5, 0.0, 1.0));
      // Vessels: thin lines where a smoother field crosses its middle.
      const double field = fractalNoise(u, v, 9, 3, 101) - 0.5;
      const double vessel = 1.0 - smooth(std::clamp(std::abs(field) / 0.012, 0.0, 1.0));
      // Fat: sparse yellowish patches with soft edges.
      const double fat =
          smooth(std::clamp((fractalNoise(u, v, 14, 4, 211) - 0.64) / 0.12, 0.0, 1.0));
      // Grain: +-5 % per texel.
      const double grain = 1.0 + 0.1 * (latticeValue(col, row, 307) - 0.5);
      for (int ch = 0; ch < 3; ++ch) {
        double c = mix(kDark[ch], kLight[ch], mottle);
        c = mix(c, kFat[ch], 0.5 * fat);
        c = mix(c, kVessel[ch], 0.7 * vessel);
        bytes[at++] = static_cast<char>(
            static_cast<unsigned char>(std::lround(255.0 * std::clamp(c * grain, 0.0, 1.0))));
      }
    }
  }
  return bytes;
}

}  // namespace needlebench::sim
