// mj_step for MuJoCo 2.2.2's implicit integrator, at a fraction of the cost and with the same
// bits. 2.2.2's mjd_smooth_vel (the velocity derivative the integrator factors) computes the RNE
// term with dense body x 6 x nv matrices, over every DOF for every body. A column (a DOF) of a
// body's velocity derivative can only be non-zero when that DOF is one of the body's ancestors';
// the others hold exact zeros that are added and multiplied to no effect. This stepper does
// MuJoCo's operations, in MuJoCo's order, on those columns alone; the zeros it leaves out are
// never read into qDeriv. Everything else (mj_forward, the checks, the sparse LU, the solve, the
// advance) is MuJoCo's own or its arithmetic step for step. tests/sim/implicit_step_test.cpp
// compares it bit for bit with mj_step and mjd_smooth_vel.
#pragma once

#include <utility>
#include <vector>

#include <mujoco/mujoco.h>

namespace needlebench::sim {

class ImplicitStepper {
 public:
  // The model must outlive the stepper; it is read, never changed.
  explicit ImplicitStepper(const mjModel* model);

  // False when the stepper does not mirror the model as it is now (another integrator, fluid
  // forces, muscle actuators, tendon damping): step() then calls mj_step.
  bool mirrorsMujoco() const;

  // One mj_step of `d` (data of the model given to the constructor).
  void step(mjData* d);

  // d->qDeriv as mjd_smooth_vel leaves it (after mj_forward). Exposed for the tests.
  void smoothVelocityDerivative(mjData* d);

 private:
  void rneVelocity(const mjData* d);
  void factorAndAdvance(mjData* d);

  const mjModel* m_;
  bool mirrors_ = false;
  int nv_ = 0;
  // Per body: the DOFs its forward-pass blocks can be non-zero on (its ancestors' and its own,
  // ascending: the parent's followed by the body's own); the DOFs its backward-pass force block
  // can be non-zero on (those and its subtree's); and the columns zeroed before that pass (its
  // parent's backward set, which holds its own).
  // Each as ascending runs [begin, end) of DOF indices.
  struct Columns {
    std::vector<int> dofs;                  // ascending
    std::vector<std::pair<int, int>> runs;  // the same, as contiguous ranges
    void makeRuns();
  };
  std::vector<Columns> forward_cols_, backward_cols_, zeroed_cols_;
  // mj_makeMSparse's structure (fixed by the tree), and where each entry comes from in qM.
  std::vector<int> rownnz_, rowadr_, colind_, from_qM_;
  // Scratch, laid out as MuJoCo's dense arrays; only the columns above are read or written.
  std::vector<mjtNum> dcvel_, dcdofdot_, dcacc_, dcfrcbody_, dfdv_, qfrc_, qacc_;
  std::vector<int> remaining_;
};

}  // namespace needlebench::sim
