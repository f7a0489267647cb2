// The physical constants of the simulated scene, in one table: units, and where each value comes
// from. SceneSpec carries a copy of each part, so an experiment can override the configurable ones
// (needle material, grip); nothing physical is written anywhere else.
#pragma once

namespace needlebench::sim {

// Steel of a suture needle (AISI 420 / 455 class stainless). Design card, "Facts for contact
// grasps": E ~ 200 GPa, G ~ 80 GPa.
struct NeedleMaterial {
  double density = 7850.0;        // kg/m^3, steel
  double youngs_modulus = 200e9;  // Pa; bending stiffness per joint is E*I/L of the chain
  // Ball joints are isotropic: torsion uses the bending value E*I/L. Steel's G*J/L is 0.8 of it
  // (G*J / E*I = 80*2 / 200 = 0.8), within the factor of 2 the brief allows.
  //
  // Stability (MuJoCo 2.2 integrates joint springs explicitly): a joint of stiffness k and
  // inertia I is stable with semi-implicit Euler for omega*dt < 2, omega = sqrt(k/I). A segment's
  // own inertia about its joint is ~8e-11 kg*m^2, so steel's k ~ 1 N*m/rad would need
  // dt < 2e-8 s. Joint armature adds inertia to the bending modes only (the needle's rigid
  // motion keeps its true mass and inertia), chosen so that omega*dt = this value: the bending
  // modes then ring at omega = 0.5/dt (500 rad/s, 80 Hz at the default dt = 1 ms) instead of
  // kHz, which a needle moved at centimetres per second never excites. Damping is critical
  // (zeta = 1).
  double bending_omega_dt = 0.5;
  double bending_damping_ratio = 1.0;
};

// Contact of the needle with the jaw inserts, and the jaw drive.
struct GripPhysics {
  // Squeeze of one jaw on the wire at the nominal grasp depth (4 mm from the jaw tip). Measured
  // grip forces of da Vinci EndoWrist instruments span 2.3 N (double fenestrated grasper) to
  // 39.9 N (clip applier), J. Endourol. 25(3):523, 2011; needle drivers sit in the upper part.
  // We use 10 N (the large needle driver's own figure is not in our sources). The jaw servo is
  // torque limited to squeeze * (jaw length - 4 mm); a wire nearer the pivot is squeezed harder.
  double squeeze = 10.0;  // N
  // Coulomb friction of steel wire on the jaw's tungsten-carbide insert (dry steel on carbide
  // 0.4-0.6; no measured value for the EndoWrist insert in our sources).
  double friction = 0.5;
  // The wire is a line contact across the jaw insert. The insert is modelled as two serration
  // ridges at +-w/4 from its centre line: a wire across them touches each once, and two points
  // at +-l/4 resist pivoting about the pad normal exactly as a uniformly loaded line of length l
  // does, mu*N*l/4 (design card), with the fewest contacts (they dominate the step cost).
  double ridge_radius = 0.00015;  // m
  //
  // The hinged blades form a V, so a wire crossing them at a tilt touches each pad at one point
  // (the gap grows toward the tip). A point contact resists pivoting only by the friction of its
  // Hertzian patch: (3 pi / 16) mu a N, with a ~ 27 um for the 0.8 mm wire on a flat carbide
  // insert at 10 N (a = (3 F R / 4 E*)^(1/3)). MuJoCo's torsional coefficient (condim 4) is that
  // length; it adds little to a line contact's spread.
  double torsional_friction = 8e-6;  // m
  //
  // Contact softness. MuJoCo's penetration under a steady force F is r = F (1-d) / (d m k), with
  // d the impedance (solimp), m the effective mass at the contact (the needle's, ~1e-5 kg) and
  // k = 1/timeconst^2. A wire of 15 mg squeezed with 10 N needs d close to 1 and the shortest
  // stable time constant (2 dt, MuJoCo's guidance) to stay within 0.1 mm: 0.005 mm at
  // dt = 0.5 ms, 0.015 mm at 1 ms (measured).
  double solref_steps = 2.0;  // time constant in timesteps
  double solimp = 0.9999;     // impedance (dmin = dmax: no softening at first touch)
  // The contact's damping ratio (solref's second number; MuJoCo's stiffness is
  // 1 / (timeconst * dampratio)^2, its damping 2 / timeconst, so this softens the spring only).
  // Overdamped, because a critically damped spring at the shortest time constant made energy:
  // a needle moving a few mm per step is found 0.2-1.2 mm deep in a pad or a wrist, and the
  // spring pushed it out with ~80 N, doing 0.036 J of work on it in two steps (the needle left
  // at 20 m/s; the jaws' drives can do ~1e-3 J and its bending held 3e-5 J: issue 29,
  // tests/sim/ejection_test.cpp). At 3 a squeezed wire sits 0.1 mm into the pads (0.025 mm at
  // 1) and the 24 flung trials of the committed runs traced again keep the needle within 2 m/s
  // and within the workspace in 22 (2 and 1 in 24 at 3 and 4; 10 at 2; 24 at 1).
  double contact_damping_ratio = 3.0;
  // Friction is as stiff as the normal direction times this ratio (elliptic cones): a high ratio
  // keeps a held wire from creeping under a load below its friction capacity.
  double impratio = 300.0;  // measured: 100 creeps 3x more, 1000 stalls the line search
  // Jaw angle speed while opening and closing (rad/s), as damping of the blade drive: the
  // blades arrive on the wire at this speed instead of slamming it.
  double jaw_speed = 4.0;
  // The gripping insert stops this far short of the jaw tip; the nose beyond is chamfered back
  // by nose_chamfer (rad). A wire on the chamfer is pushed out of the jaws by the squeeze when
  // tan(chamfer) > friction: the physics of a grasp "too close to the jaw tip".
  double nose_length = 0.0015;  // m
  double nose_chamfer = 0.6;    // rad (34 deg; friction angle atan(0.5) = 27 deg)
};

// The kinematic attachment of perturbation.hold: attach (sim::World::attachNeedle): a weld
// equality between a jaw's distal link and the needle, the paper's simulator's way of holding a
// perturbed needle. As stiff as the solver allows: the shortest stable time constant (2 dt, as
// the grip's contacts) and an impedance of 0.9999, so that the weld carries the needle's 15 mg
// through the arms' accelerations with micrometres of give (measured in tests/sim/scene_test).
struct AttachmentPhysics {
  double solref_steps = 2.0;  // time constant in timesteps
  double solimp = 0.9999;     // impedance
};

// The arms' drives (fixed): armature stands in for the motors' reflected inertia and keeps the
// stiff position servo stable at dt = 0.5-1 ms; link masses are those of a light instrument.
struct JointDrive {
  double armature;  // kg*m^2 (kg for insertion)
  double damping;   // N*m*s/rad (N*s/m)
  double kp;        // N*m/rad (N/m), position servo gain
};
struct ArmPhysics {
  JointDrive joint[6] = {
      {0.02, 3.0, 100.0},   // outer_yaw
      {0.02, 3.0, 100.0},   // outer_pitch
      {0.3, 60.0, 3000.0},  // outer_insertion
      {2e-4, 0.02, 0.5},    // outer_roll
      {2e-4, 0.02, 0.5},    // outer_wrist_pitch
      {2e-4, 0.02, 0.5},    // outer_wrist_yaw
  };
  double link_mass[6] = {0.3, 0.3, 0.1, 0.02, 0.005, 0.003};      // kg
  double link_inertia[6] = {3e-3, 3e-3, 1e-3, 1e-6, 1e-7, 1e-7};  // kg*m^2, each principal axis
  // Jaw blades: cable-driven, so their reflected inertia is large next to the wire's.
  double blade_armature = 1e-5;  // kg*m^2
  double blade_kp = 1.0;         // N*m/rad: saturates at the squeeze torque once on the wire
};

// How MuJoCo advances the scene in time (fixed).
struct Integration {
  // MuJoCo's semi-implicit Euler: joint damping (the needle's bending, the servos' velocity
  // terms) is integrated implicitly, the Coriolis and centripetal forces explicitly.
  //
  // Why not "implicit" any more: it was chosen (2026-12) to keep a needle flung out of the jaws
  // at 650-830 rad/s from blowing up (explicit gyroscopic terms gain energy at omega*dt ~ 0.5-1:
  // 827 -> 1.1e7 rad/s in 18 steps). The spin came from the contact spring's work on a needle
  // found deep in a pad (GripPhysics::contact_damping_ratio); with that gone the needle leaves
  // the jaws at centimetres to ~1 m/s and Euler's step is 0.69x implicit's (46 vs 67 us, the
  // dense RNE derivative over nv = 49 gone). tests/sim/needle_test.cpp keeps a free spin at
  // 100 rad/s bounded, tests/sim/ejection_test.cpp the squeeze-out.
  const char* integrator = "Euler";
};

}  // namespace needlebench::sim
