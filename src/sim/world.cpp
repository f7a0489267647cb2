#include "sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "sim/mujoco_messages.hpp"
#include "util/error.hpp"

namespace needlebench::sim {
namespace {

using geometry::Pose;
using geometry::Vec3;

int requireId(const mjModel* m, mjtObj type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) {
    throw util::InputError("scene model: missing " + std::string(mju_type2Str(type)) + " '" + name +
                           "' required by the naming contract");
  }
  return id;
}

void addVfsFile(mjVFS* vfs, const std::string& name, const std::string& bytes) {
  if (mj_makeEmptyFileVFS(vfs, name.c_str(), static_cast<int>(bytes.size())) != 0) {
    throw std::runtime_error("cannot allocate MuJoCo VFS file " + name);
  }
  const int file = mj_findFileVFS(vfs, name.c_str());
  std::memcpy(vfs->filedata[file], bytes.data(), bytes.size());
}

// Compiles `xml` with `assets` (the files it refers to) beside it, in a virtual file system.
mjModel* compileXml(const std::string& xml, const std::string& origin,
                    const std::vector<SceneAsset>& assets = {}) {
  installMujocoHandlers();
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "needlebench_scene.xml";
  addVfsFile(vfs.get(), name, xml);
  for (const SceneAsset& asset : assets) addVfsFile(vfs.get(), asset.name, asset.bytes);
  char error[1024] = "";
  mjModel* model = mj_loadXML(name, vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (!model) throw util::InputError(origin + ": " + error);
  if (error[0] != '\0') {
    mj_deleteModel(model);
    throw util::InputError(origin + ": MuJoCo compiler warning: " + error);
  }
  return model;
}

// The generated scene, compiled as compileXml compiles its text but faster. MuJoCo's compiler
// makes an mjData of the model to set its constants (mj_setConst, which adds no constraint
// rows), and one sized for kConstraintRows allocates and clears ~0.3 s worth of dense solver
// arrays. This compiles the text with one row and then restores the two sizes the full compile
// sets: njmax, and the stack of MuJoCo 2.2.2's heuristic (user_model.cc, nstack unset).
// tests/sim/scene_test.cpp compares the result with the full compile, byte for byte.
mjModel* compileGenerated(const SceneSpec& spec, NeedleGeometry geometry,
                          const std::vector<SceneAsset>& assets) {
  std::string xml = buildSceneXml(spec, geometry);
  const std::string rows = "<size njmax=\"" + std::to_string(kConstraintRows) + "\"";
  const std::size_t at = xml.find(rows);
  if (at == std::string::npos)
    throw std::logic_error("compileGenerated: no <size njmax> in the scene");
  // mj_setConst's own stack needs (a few nv x nv blocks) fit in 1 << 20 mjtNum.
  xml.replace(at, rows.size(), "<size njmax=\"1\" nstack=\"1048576\"");
  mjModel* m = compileXml(xml, "generated scene", assets);
  m->njmax = kConstraintRows;
  const int rows_in_use = m->njmax + m->neq + m->nv;
  m->nstack = std::max(1000, 5 * rows_in_use * rows_in_use +
                                 20 * (m->nq + m->nv + m->nu + m->na + m->nbody + m->njnt +
                                       m->ngeom + m->nsite + m->neq + m->ntendon + m->nwrap));
  return m;
}

SceneIndex buildIndex(const mjModel* m, int segments) {
  SceneIndex idx;
  const auto& g = robot::largeNeedleDriver();
  for (int arm = 0; arm < kArms; ++arm) {
    ArmIndex& a = idx.arm[static_cast<std::size_t>(arm)];
    const std::string p = "psm" + std::to_string(arm + 1) + "_";
    for (int i = 0; i < robot::kArmJoints; ++i) {
      const std::string joint = p + g.joint_names[static_cast<std::size_t>(i)];
      const int j = requireId(m, mjOBJ_JOINT, joint);
      a.qpos[static_cast<std::size_t>(i)] = m->jnt_qposadr[j];
      a.dof[static_cast<std::size_t>(i)] = m->jnt_dofadr[j];
      a.actuator[static_cast<std::size_t>(i)] = requireId(m, mjOBJ_ACTUATOR, joint + "_servo");
    }
    for (int b = 0; b < 2; ++b) {
      const std::string jaw = p + "jaw" + std::to_string(b + 1);
      const int j = requireId(m, mjOBJ_JOINT, jaw);
      a.jaw_qpos[static_cast<std::size_t>(b)] = m->jnt_qposadr[j];
      a.jaw_dof[static_cast<std::size_t>(b)] = m->jnt_dofadr[j];
      a.jaw_actuator[static_cast<std::size_t>(b)] = requireId(m, mjOBJ_ACTUATOR, jaw + "_servo");
      for (const char* part : {"_ridge0", "_ridge1", "_nose"}) {
        a.blade_geoms[static_cast<std::size_t>(b)].push_back(requireId(m, mjOBJ_GEOM, jaw + part));
      }
    }
    a.tip_site = requireId(m, mjOBJ_SITE, p + "tool_tip");
    a.rcm_body = requireId(m, mjOBJ_BODY, p + "rcm");
    a.yaw_body = requireId(m, mjOBJ_BODY, p + "tool_yaw_link");
    a.attach_weld = mj_name2id(m, mjOBJ_EQUALITY, (p + "attach").c_str());
    // An arm's geoms are those of bodies below its RCM body.
    for (int geom = 0; geom < m->ngeom; ++geom) {
      for (int b = m->geom_bodyid[geom]; b > 0; b = m->body_parentid[b]) {
        if (b == a.rcm_body) {
          if (m->geom_contype[geom] != 0 || m->geom_conaffinity[geom] != 0) a.geoms.push_back(geom);
          break;
        }
      }
    }
  }
  idx.needle_body = requireId(m, mjOBJ_BODY, "needle");
  const int free = requireId(m, mjOBJ_JOINT, "needle_free");
  idx.needle_qpos = m->jnt_qposadr[free];
  idx.needle_dof = m->jnt_dofadr[free];
  for (int s = 0; s < segments; ++s) {
    idx.segment_body.push_back(requireId(m, mjOBJ_BODY, "needle_seg" + std::to_string(s)));
  }
  idx.geom_segment.assign(static_cast<std::size_t>(m->ngeom), -1);
  for (int geom = 0; geom < m->ngeom; ++geom) {
    const auto it =
        std::find(idx.segment_body.begin(), idx.segment_body.end(), m->geom_bodyid[geom]);
    if (it == idx.segment_body.end() || m->geom_contype[geom] == 0) continue;
    idx.geom_segment[static_cast<std::size_t>(geom)] =
        static_cast<int>(it - idx.segment_body.begin());
    idx.needle_geoms.push_back(geom);
  }
  if (idx.needle_geoms.empty()) throw util::InputError("scene model: the needle has no geoms");
  idx.table_geom = requireId(m, mjOBJ_GEOM, "table");
  idx.camera[0] = requireId(m, mjOBJ_CAMERA, "endo_left");
  idx.camera[1] = requireId(m, mjOBJ_CAMERA, "endo_right");
  return idx;
}

}  // namespace

SceneModel::SceneModel(const SceneSpec& spec) : SceneModel(spec, sceneAssets(spec)) {}

SceneModel::SceneModel(const SceneSpec& spec, const std::vector<SceneAsset>& assets)
    : SceneModel(compileGenerated(spec, NeedleGeometry::kContact, assets),
                 compileGenerated(spec, NeedleGeometry::kCoarse, assets), spec) {}

SceneModel::SceneModel(mjModel* model, mjModel* check_model, const SceneSpec& spec)
    : model_(model), check_model_(check_model), spec_(spec) {
  try {
    index_ = buildIndex(model_, spec_.needle.shape.segments);
    check_index_ = buildIndex(check_model_, spec_.needle.shape.segments);
  } catch (...) {
    mj_deleteModel(model_);
    mj_deleteModel(check_model_);
    throw;
  }
}

std::shared_ptr<const SceneModel> SceneModel::fromFile(const std::string& path,
                                                       const SceneSpec& spec) {
  std::ifstream in(path);
  if (!in) throw util::InputError(path + ": cannot open model file");
  std::stringstream text;
  text << in.rdbuf();
  mjModel* model = compileXml(text.str(), path);
  try {
    // A hand-edited scene has one geometry: collision checks use a copy of it.
    return std::shared_ptr<const SceneModel>(
        new SceneModel(model, mj_copyModel(nullptr, model), spec));
  } catch (const util::InputError& e) {
    throw util::InputError(path + ": " + e.what());
  }
}

SceneModel::~SceneModel() {
  mj_deleteModel(model_);
  mj_deleteModel(check_model_);
}

World::World(std::shared_ptr<const SceneModel> scene) : scene_(std::move(scene)) {
  installMujocoHandlers();
  model_ = mj_copyModel(nullptr, scene_->model());
  data_ = mj_makeData(model_);
  reset();
}

World::~World() {
  mj_deleteData(data_);
  mj_deleteModel(model_);
}

void World::reset() {
  detachNeedle();
  for (int arm = 0; arm < kArms; ++arm) setInsertContacts(arm, true);
  mj_resetData(model_, data_);
  for (int arm = 0; arm < kArms; ++arm) {
    target_[static_cast<std::size_t>(arm)] = armJoints(arm);
    target_velocity_[static_cast<std::size_t>(arm)].setZero();
    jaw_target_[static_cast<std::size_t>(arm)] = jawAngle(arm);
  }
  steps_ = 0;
  mj_forward(model_, data_);
}

void World::setArmError(int arm, const ArmError& error) {
  const auto a = static_cast<std::size_t>(arm);
  // Keep the controller's view (readings, targets) where it was: only the truth moves.
  const robot::JointVector readings = armJoints(arm);
  error_[a] = error;
  const int body = index().arm[a].rcm_body;
  const mjModel* nominal = scene_->model();
  const Pose base =
      geometry::poseFromMujoco(nominal->body_pos + 3 * body, nominal->body_quat + 4 * body) *
      error.base;
  geometry::poseToMujoco(base, model_->body_pos + 3 * body, model_->body_quat + 4 * body);
  setArmJoints(arm, readings);
  mj_forward(model_, data_);
}

void World::applyControls() {
  for (int arm = 0; arm < kArms; ++arm) {
    const ArmIndex& a = index().arm[static_cast<std::size_t>(arm)];
    const auto& q = target_[static_cast<std::size_t>(arm)];
    const auto& qd = target_velocity_[static_cast<std::size_t>(arm)];
    const auto& offset = error_[static_cast<std::size_t>(arm)].joint_offset;
    for (int i = 0; i < robot::kArmJoints; ++i) {
      const int act = a.actuator[static_cast<std::size_t>(i)];
      const int dof = a.dof[static_cast<std::size_t>(i)];
      const double kp = model_->actuator_gainprm[act * mjNGAIN];
      data_->ctrl[act] = q(i) + offset(i) + model_->dof_damping[dof] / kp * qd(i);
      // Gravity and Coriolis compensation, as the dVRK controller does.
      data_->qfrc_applied[dof] = data_->qfrc_bias[dof];
    }
    // An attached jaw does not close past the opening it holds the needle at.
    const double jaw = arm == attached_
                           ? std::max(jaw_target_[static_cast<std::size_t>(arm)], attached_jaw_)
                           : jaw_target_[static_cast<std::size_t>(arm)];
    for (int b = 0; b < 2; ++b) {
      data_->ctrl[a.jaw_actuator[static_cast<std::size_t>(b)]] = 0.5 * jaw;
      const int dof = a.jaw_dof[static_cast<std::size_t>(b)];
      data_->qfrc_applied[dof] = data_->qfrc_bias[dof];
    }
  }
}

void World::step(int n) {
  for (int i = 0; i < n; ++i) {
    applyControls();
    const double before = data_->time;
    try {
      mj_step(model_, data_);
    } catch (const MujocoError& e) {
      // The failed call left the data's stack in use: reset it so that the data stays usable.
      mj_resetData(model_, data_);
      util::SimulationFault fault;
      fault.kind = "mju_error";
      fault.time = before;
      fault.messages = takeMujocoMessages();
      fault.messages.emplace_back(e.what());
      throw MujocoError(std::string(e.what()) + " at t=" + std::to_string(before),
                        std::move(fault));
    }
    ++steps_;
    checkHealth(before);
    restoreInsertContactsWhenClear();
    if (observer_) observer_(*this);
  }
}

namespace {

// The joint that owns qpos address (qpos) or degree of freedom (dof) `index`, "" when none.
std::string jointOf(const mjModel* m, int index, bool qpos) {
  for (int j = 0; j < m->njnt; ++j) {
    const int begin = qpos ? m->jnt_qposadr[j] : m->jnt_dofadr[j];
    const int end = j + 1 < m->njnt ? (qpos ? m->jnt_qposadr[j + 1] : m->jnt_dofadr[j + 1])
                                    : (qpos ? m->nq : m->nv);
    if (index >= begin && index < end) {
      const char* name = mj_id2name(m, mjOBJ_JOINT, j);
      return name ? name : "joint " + std::to_string(j);
    }
  }
  return "";
}

}  // namespace

void World::checkHealth(double before) const {
  static const char* kNames[] = {"near-singular inertia",
                                 "contact buffer full",
                                 "constraint buffer full",
                                 "visual geom buffer full",
                                 "bad qpos",
                                 "bad qvel",
                                 "bad qacc",
                                 "bad ctrl"};
  static_assert(sizeof(kNames) / sizeof(kNames[0]) == mjNWARNING, "one name per MuJoCo warning");
  util::SimulationFault fault;
  fault.time = before;
  fault.messages = takeMujocoMessages();
  std::string what;
  for (int w = 0; w < mjNWARNING && fault.kind.empty(); ++w) {
    if (w == mjWARN_VGEOMFULL) continue;  // a rendering matter, not physics
    if (data_->warning[w].number == 0) continue;
    fault.kind = kNames[w];
    const int info = data_->warning[w].lastinfo;
    what = std::string("MuJoCo warning: ") + kNames[w];
    if (w == mjWARN_BADQPOS || w == mjWARN_BADQVEL || w == mjWARN_BADQACC || w == mjWARN_INERTIA) {
      // MuJoCo's info is the first bad qpos address or DOF.
      fault.dof = info;
      fault.joint = jointOf(model_, info, w == mjWARN_BADQPOS);
      what += std::string(" at ") + (w == mjWARN_BADQPOS ? "qpos " : "DOF ") +
              std::to_string(info) + " (" + fault.joint + ")";
    } else {
      what += " (info " + std::to_string(info) + ")";
    }
  }
  const bool reset = data_->time <= before;
  if (fault.kind.empty()) {
    if (reset) {
      fault.kind = "reset";
      what = "MuJoCo reset the simulation";
    } else if (!std::isfinite(data_->time)) {
      fault.kind = "non-finite state";
      what = "non-finite simulated time";
    } else if (!fault.messages.empty()) {
      fault.kind = "MuJoCo warning";
      what = "MuJoCo warning: " + fault.messages.front();
    } else {
      return;
    }
  }
  if (reset) what += "; MuJoCo reset the state";
  what += " at t=" + std::to_string(before);
  throw util::SimulationError(what, std::move(fault));
}
robot::JointVector World::armJoints(int arm) const {
  const ArmIndex& a = index().arm[static_cast<std::size_t>(arm)];
  robot::JointVector q;
  for (int i = 0; i < robot::kArmJoints; ++i)
    q(i) = data_->qpos[a.qpos[static_cast<std::size_t>(i)]];
  return q - error_[static_cast<std::size_t>(arm)].joint_offset;
}

robot::JointVector World::armVelocities(int arm) const {
  const ArmIndex& a = index().arm[static_cast<std::size_t>(arm)];
  robot::JointVector v;
  for (int i = 0; i < robot::kArmJoints; ++i)
    v(i) = data_->qvel[a.dof[static_cast<std::size_t>(i)]];
  return v;
}

void World::setArmJoints(int arm, const robot::JointVector& q) {
  const ArmIndex& a = index().arm[static_cast<std::size_t>(arm)];
  const auto& offset = error_[static_cast<std::size_t>(arm)].joint_offset;
  for (int i = 0; i < robot::kArmJoints; ++i) {
    data_->qpos[a.qpos[static_cast<std::size_t>(i)]] = q(i) + offset(i);
    data_->qvel[a.dof[static_cast<std::size_t>(i)]] = 0.0;
  }
  target_[static_cast<std::size_t>(arm)] = q;
  target_velocity_[static_cast<std::size_t>(arm)].setZero();
}

void World::setServoTarget(int arm, const robot::JointVector& q, const robot::JointVector& qdot) {
  target_[static_cast<std::size_t>(arm)] = q;
  target_velocity_[static_cast<std::size_t>(arm)] = qdot;
}

double World::jawAngle(int arm) const {
  const ArmIndex& a = index().arm[static_cast<std::size_t>(arm)];
  return data_->qpos[a.jaw_qpos[0]] + data_->qpos[a.jaw_qpos[1]];
}

void World::setJawAngle(int arm, double angle) {
  const ArmIndex& a = index().arm[static_cast<std::size_t>(arm)];
  for (int b = 0; b < 2; ++b) {
    data_->qpos[a.jaw_qpos[static_cast<std::size_t>(b)]] = 0.5 * angle;
    data_->qvel[a.jaw_dof[static_cast<std::size_t>(b)]] = 0.0;
  }
  jaw_target_[static_cast<std::size_t>(arm)] = angle;
}

void World::setJawTarget(int arm, double angle) {
  jaw_target_[static_cast<std::size_t>(arm)] = angle;
  if (arm == attached_ && angle > attached_jaw_) {
    released_jaw_[static_cast<std::size_t>(arm)] = attached_jaw_;
    detachNeedle();
  }
}

void World::attachNeedle(int arm) {
  const int eq = index().arm[static_cast<std::size_t>(arm)].attach_weld;
  if (eq < 0) {
    throw std::logic_error("attachNeedle: the scene has no weld psm" + std::to_string(arm + 1) +
                           "_attach");
  }
  detachNeedle();
  mj_kinematics(model_, data_);  // body poses of the present state
  // Weld data (MuJoCo 2.2): anchor in body2's frame (3), body2's pose in body1's frame (position
  // 3, quaternion 4), torque scale (1). The anchor at body2's origin.
  const int b1 = model_->eq_obj1id[eq], b2 = model_->eq_obj2id[eq];
  const Pose world_T_1 = geometry::poseFromMujoco(data_->xpos + 3 * b1, data_->xquat + 4 * b1);
  const Pose world_T_2 = geometry::poseFromMujoco(data_->xpos + 3 * b2, data_->xquat + 4 * b2);
  mjtNum* d = model_->eq_data + mjNEQDATA * eq;
  for (int i = 0; i < 3; ++i) d[i] = 0.0;
  geometry::poseToMujoco(world_T_1.inverse() * world_T_2, d + 3, d + 6);
  d[10] = 1.0;
  model_->eq_active[eq] = 1;
  attached_ = arm;
  attached_jaw_ = jawAngle(arm);
  jaw_target_[static_cast<std::size_t>(arm)] = attached_jaw_;
  setInsertContacts(arm, false);
}

void World::detachNeedle() {
  if (attached_ < 0) return;
  model_->eq_active[index().arm[static_cast<std::size_t>(attached_)].attach_weld] = 0;
  attached_ = -1;
}

void World::setInsertContacts(int arm, bool on) {
  const auto a = static_cast<std::size_t>(arm);
  const mjModel* nominal = scene_->model();
  // The bits through which the inserts meet any needle geom.
  int needle_type = 0, needle_affinity = 0;
  for (int g : index().needle_geoms) {
    needle_type |= nominal->geom_contype[g];
    needle_affinity |= nominal->geom_conaffinity[g];
  }
  for (const auto& blade : index().arm[a].blade_geoms) {
    for (int g : blade) {
      model_->geom_contype[g] =
          on ? nominal->geom_contype[g] : nominal->geom_contype[g] & ~needle_affinity;
      model_->geom_conaffinity[g] =
          on ? nominal->geom_conaffinity[g] : nominal->geom_conaffinity[g] & ~needle_type;
    }
  }
  inserts_off_[a] = !on;
}

void World::restoreInsertContactsWhenClear() {
  for (int arm = 0; arm < kArms; ++arm) {
    const auto a = static_cast<std::size_t>(arm);
    if (!inserts_off_[a] || arm == attached_) continue;
    const double jaw = jawAngle(arm);
    const double target = jaw_target_[a];
    const bool closing = target < released_jaw_[a];
    const bool clear = jaw >= std::min(target - 0.01, released_jaw_[a] + kAttachClearance);
    if (closing || clear) setInsertContacts(arm, true);
  }
}

Pose World::rcmPose(int arm) const {
  const int b = index().arm[static_cast<std::size_t>(arm)].rcm_body;
  return geometry::poseFromMujoco(data_->xpos + 3 * b, data_->xquat + 4 * b);
}

Pose World::toolTipPose(int arm) const {
  const int s = index().arm[static_cast<std::size_t>(arm)].tip_site;
  Pose pose = Pose::Identity();
  pose.translation() =
      Vec3(data_->site_xpos[3 * s], data_->site_xpos[3 * s + 1], data_->site_xpos[3 * s + 2]);
  pose.linear() =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(data_->site_xmat + 9 * s);
  return pose;
}

Pose World::yawLinkPose(int arm) const {
  const int b = index().arm[static_cast<std::size_t>(arm)].yaw_body;
  return geometry::poseFromMujoco(data_->xpos + 3 * b, data_->xquat + 4 * b);
}

Pose World::needlePose() const {
  const int b = index().needle_body;
  return geometry::poseFromMujoco(data_->xpos + 3 * b, data_->xquat + 4 * b);
}

void World::setNeedlePose(const Pose& world_T_needle) {
  geometry::poseToMujoco(world_T_needle, data_->qpos + index().needle_qpos,
                         data_->qpos + index().needle_qpos + 3);
  for (int i = 0; i < model_->nv; ++i) {
    // Zero the needle's velocities: its free joint and every bending joint after it.
    if (i >= index().needle_dof) data_->qvel[i] = 0.0;
  }
}

void World::straightenNeedle() {
  const int first = index().needle_qpos + 7;
  for (int i = first; i < model_->nq; ++i) data_->qpos[i] = model_->qpos0[i];
}

Pose World::segmentPose(int segment) const {
  const int b = index().segment_body[static_cast<std::size_t>(segment)];
  return geometry::poseFromMujoco(data_->xpos + 3 * b, data_->xquat + 4 * b);
}

double World::needleShapeError() const {
  const Pose needle = needlePose();
  double worst = 0.0;
  for (int s = 0; s < segments(); ++s) {
    const Pose rest = needle * needleSegmentRestPose(scene_->spec().needle.shape, s);
    worst = std::max(worst, (rest.translation() - segmentPose(s).translation()).norm());
  }
  return worst;
}

void World::forward() { mj_forward(model_, data_); }

}  // namespace needlebench::sim
