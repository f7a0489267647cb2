// The MuJoCo world of one worker: its own mjModel copy (a trial's calibration error moves the
// true arms' bases in it) and mjData, with named access to the arms, jaws and needle. Mirrors
// MuJoCo's split: SceneModel is compiled once and only read; World is the mutable per-trial state.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "geometry/pose.hpp"
#include "robot/psm_kinematics.hpp"
#include "sim/scene.hpp"

namespace needlebench::sim {

// Indices into the compiled model, looked up once by name (the naming contract).
struct ArmIndex {
  std::array<int, robot::kArmJoints> qpos{};  // qpos address of each arm joint
  std::array<int, robot::kArmJoints> dof{};
  std::array<int, robot::kArmJoints> actuator{};
  std::array<int, 2> jaw_qpos{};
  std::array<int, 2> jaw_dof{};
  std::array<int, 2> jaw_actuator{};
  std::array<std::vector<int>, 2> blade_geoms;  // each blade's insert halves and nose
  int tip_site = -1;
  int rcm_body = -1;
  int yaw_body = -1;       // the distal wrist link carrying the jaws
  int attach_weld = -1;    // equality psmN_attach (World::attachNeedle); -1 in a scene without
  std::vector<int> geoms;  // every collision geom of the arm
};

struct SceneIndex {
  std::array<ArmIndex, kArms> arm;
  int needle_body = -1;
  int needle_qpos = -1;  // free joint: 3 position + 4 quaternion
  int needle_dof = -1;
  std::vector<int> segment_body;
  std::vector<int> needle_geoms;  // every collision geom of the needle
  std::vector<int> geom_segment;  // per geom: the needle segment it belongs to, or -1
  int table_geom = -1;
  std::array<int, 2> camera{};  // endo_left, endo_right
};

// A compiled scene, immutable after construction; shared by all workers of a run. It holds the
// physics model and a twin for collision checks of candidate configurations (same bodies and
// joints, the coarse needle geometry: sim::NeedleGeometry).
class SceneModel {
 public:
  explicit SceneModel(const SceneSpec& spec);
  // Loads an MJCF file (e.g. a hand-edited scene); throws util::InputError naming the file.
  static std::shared_ptr<const SceneModel> fromFile(const std::string& path, const SceneSpec& spec);
  ~SceneModel();
  SceneModel(const SceneModel&) = delete;
  SceneModel& operator=(const SceneModel&) = delete;

  const mjModel* model() const { return model_; }
  const SceneSpec& spec() const { return spec_; }
  const SceneIndex& index() const { return index_; }
  const mjModel* checkModel() const { return check_model_; }
  const SceneIndex& checkIndex() const { return check_index_; }

 private:
  SceneModel(const SceneSpec& spec, const std::vector<SceneAsset>& assets);
  SceneModel(mjModel* model, mjModel* check_model, const SceneSpec& spec);
  mjModel* model_ = nullptr;
  mjModel* check_model_ = nullptr;
  SceneSpec spec_;
  SceneIndex index_;
  SceneIndex check_index_;
};

// How a true arm differs from the nominal one the planner and executors use (camera-robot
// calibration and joint offsets): world_T_rcm_true = world_T_rcm_nominal * base, and the
// controller reads q_true - joint_offset, so it servos q_true to target + joint_offset.
struct ArmError {
  geometry::Pose base = geometry::Pose::Identity();
  robot::JointVector joint_offset = robot::JointVector::Zero();
};

// Mutable simulation state of one worker.
class World {
 public:
  explicit World(std::shared_ptr<const SceneModel> scene);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Restores the initial state (qpos0, servo targets at qpos0). Arm errors stay as set.
  void reset();

  // The true arm's deviation from the nominal one (see ArmError); identity/zero by default.
  void setArmError(int arm, const ArmError& error);
  const ArmError& armError(int arm) const { return error_[static_cast<std::size_t>(arm)]; }

  // Advances n physics steps with gravity compensation of the arms. Throws util::SimulationError
  // on any MuJoCo warning (instability, contact buffer full, bad qacc) or a non-finite state, with
  // its kind, DOF and joint, the time before MuJoCo's reset and MuJoCo's messages (fault()); an
  // mju_error inside the step throws sim::MujocoError after resetting the data.
  void step(int n = 1);
  double time() const { return data_->time; }
  double timestep() const { return model_->opt.timestep; }
  long stepCount() const { return steps_; }

  // Arm state and servo targets, as the robot's controller sees them: joint readings (true joint
  // values minus the arm's joint offsets). setArmJoints teleports (scene setup only); trials move
  // the arms through setServoTarget and step().
  robot::JointVector armJoints(int arm) const;
  robot::JointVector armVelocities(int arm) const;
  void setArmJoints(int arm, const robot::JointVector& q);
  // Position servo with velocity feed-forward: the actuator sees q + (damping/kp) * qdot.
  void setServoTarget(int arm, const robot::JointVector& q,
                      const robot::JointVector& qdot = robot::JointVector::Zero());
  robot::JointVector servoTarget(int arm) const { return target_[static_cast<std::size_t>(arm)]; }
  double jawAngle(int arm) const;           // opening angle between the blades, rad
  void setJawAngle(int arm, double angle);  // teleport (setup only)
  void setJawTarget(int arm, double angle);
  double jawTarget(int arm) const { return jaw_target_[static_cast<std::size_t>(arm)]; }

  // True poses (ground truth from the physics, calibration error included).
  geometry::Pose rcmPose(int arm) const;      // world_T_base (DH base frame)
  geometry::Pose toolTipPose(int arm) const;  // world_T_tip from the site
  geometry::Pose yawLinkPose(int arm) const;

  // The needle frame (circle centre, arc in its x-y plane) from the root body.
  geometry::Pose needlePose() const;
  // Teleports the needle rigidly (bend state kept), zeroing its velocity.
  void setNeedlePose(const geometry::Pose& world_T_needle);
  // Resets the needle's bending joints to its rest shape.
  void straightenNeedle();
  geometry::Pose segmentPose(int segment) const;
  int segments() const { return static_cast<int>(index().segment_body.size()); }
  // Largest deviation (m) of a segment origin from where the rigid rest shape would put it.
  double needleShapeError() const;

  // Kinematic attachment (perturbation.hold: attach, the paper's simulator's way of holding a
  // perturbed needle): welds the needle's middle segment to `arm`'s distal wrist link at their
  // current relative pose (equality psmN_attach, sim/physics.hpp AttachmentPhysics) and turns
  // off the contacts of that arm's jaw inserts with the needle, so that the needle stays where
  // it is in the jaws whatever the pads would do to it; sim::holdsNeedle counts it as held.
  // The jaws keep their present opening: a command to close further is held there while
  // attached (the blades would close through the wire). Released when the jaw is next
  // commanded to open (setJawTarget above that opening); the inserts' contacts come back once
  // the jaw has opened to its command or by kAttachClearance, clear of the wire, or when it is
  // commanded to close again. Replaces an attachment to the other arm. Throws std::logic_error
  // for a scene without the arm's weld (a hand-edited MJCF).
  void attachNeedle(int arm);
  int attachedArm() const { return attached_; }  // -1: none
  // Whether `arm`'s inserts touch the needle (false while attached and until they are clear).
  bool insertContactsOn(int arm) const { return !inserts_off_[static_cast<std::size_t>(arm)]; }
  static constexpr double kAttachClearance = 0.3;  // rad of jaw opening past the held one

  // Called after every physics step (e.g. a frame recorder, a test's fault hook); empty by default.
  using StepObserver = std::function<void(World&)>;
  void setStepObserver(StepObserver observer) { observer_ = std::move(observer); }

  // Recomputes derived quantities (poses, contacts) after direct state writes.
  void forward();

  mjModel* model() { return model_; }
  const mjModel* model() const { return model_; }
  mjData* data() { return data_; }
  const mjData* data() const { return data_; }
  const SceneModel& scene() const { return *scene_; }
  const SceneIndex& index() const { return scene_->index(); }

 private:
  // Throws util::SimulationError (kind, DOF, joint, messages) when the step from `before` (s)
  // raised a MuJoCo warning, reset the state or left it non-finite.
  void checkHealth(double before) const;
  void applyControls();
  void detachNeedle();
  void setInsertContacts(int arm, bool on);
  void restoreInsertContactsWhenClear();
  std::shared_ptr<const SceneModel> scene_;
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  std::array<robot::JointVector, kArms> target_{};
  std::array<robot::JointVector, kArms> target_velocity_{};
  std::array<double, kArms> jaw_target_{};
  std::array<ArmError, kArms> error_{};
  int attached_ = -1;
  double attached_jaw_ = 0.0;  // rad, the jaw opening held while attached
  std::array<bool, kArms> inserts_off_{};
  std::array<double, kArms> released_jaw_{};  // rad, the opening at which the arm let go
  long steps_ = 0;
  StepObserver observer_;
};

}  // namespace needlebench::sim
