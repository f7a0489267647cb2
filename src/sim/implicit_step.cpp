#include "sim/implicit_step.hpp"

#include <algorithm>
#include <cstring>

// The operations below follow MuJoCo 2.2.2 (engine_forward.c mj_step / mj_implicitSkip /
// mj_advance, engine_derivative.c mjd_smooth_vel and its helpers, engine_support.c
// mj_makeMSparse / mj_setMSparse, engine_util_solve.c mju_factorLUSparse / mju_solveLUSparse):
// the same products and sums in the same order, element by element, so that every bit agrees.
// Only the columns that are exact zeros in MuJoCo's dense blocks are left out.

namespace needlebench::sim {
namespace {

// 6x6 derivative blocks of MuJoCo's spatial products (mjd_crossMotion_vel, mjd_crossForce_vel,
// mjd_crossForce_frc, mjd_mulInertVec_vel): each entry of D is zero, or an entry of the argument
// copied or negated; nothing is summed.
struct BlockEntry {
  int at;    // index into D (row * 6 + column)
  int from;  // index into the argument
  bool negate;
};

template <std::size_t N>
void fillBlock(mjtNum D[36], const mjtNum* source, const BlockEntry (&entries)[N]) {
  mju_zero(D, 36);
  for (const BlockEntry& e : entries) D[e.at] = e.negate ? -source[e.from] : source[e.from];
}

constexpr BlockEntry kCrossMotionVel[] = {
    {2, 1, true},   {1, 2, false},  {8, 0, false}, {6, 2, true},   {13, 0, true},  {12, 1, false},
    {20, 4, true},  {19, 5, false}, {23, 1, true}, {22, 2, false}, {26, 3, false}, {24, 5, true},
    {29, 0, false}, {27, 2, true},  {31, 3, true}, {30, 4, false}, {34, 0, true},  {33, 1, false}};

void crossMotionVel(mjtNum D[36], const mjtNum* v) { fillBlock(D, v, kCrossMotionVel); }

constexpr BlockEntry kCrossForceVel[] = {
    {2, 1, true},   {1, 2, false},  {5, 4, true},   {4, 5, false},  {8, 0, false}, {6, 2, true},
    {11, 3, false}, {9, 5, true},   {13, 0, true},  {12, 1, false}, {16, 3, true}, {15, 4, false},
    {20, 4, true},  {19, 5, false}, {26, 3, false}, {24, 5, true},  {31, 3, true}, {30, 4, false}};

void crossForceVel(mjtNum D[36], const mjtNum* f) { fillBlock(D, f, kCrossForceVel); }

constexpr BlockEntry kCrossForceFrc[] = {
    {1, 2, true},  {2, 1, false},  {4, 5, true},   {5, 4, false},  {6, 2, false}, {8, 0, true},
    {9, 5, false}, {11, 3, true},  {12, 1, true},  {13, 0, false}, {15, 4, true}, {16, 3, false},
    {22, 2, true}, {23, 1, false}, {27, 2, false}, {29, 0, true},  {33, 1, true}, {34, 0, false}};

void crossForceFrc(mjtNum D[36], const mjtNum* vel) { fillBlock(D, vel, kCrossForceFrc); }

constexpr BlockEntry kMulInertVecVel[] = {
    {0, 0, false},  {1, 3, false}, {2, 4, false},  {4, 8, true},   {5, 7, false},  {6, 3, false},
    {7, 1, false},  {8, 5, false}, {9, 8, false},  {11, 6, true},  {12, 4, false}, {13, 5, false},
    {14, 2, false}, {15, 7, true}, {16, 6, false}, {19, 8, false}, {20, 7, true},  {21, 9, false},
    {26, 6, false}, {24, 8, true}, {28, 9, false}, {30, 7, false}, {31, 6, true},  {35, 9, false}};

void mulInertVecVel(mjtNum D[36], const mjtNum* i) { fillBlock(D, i, kMulInertVecVel); }

// mju_mulInertVec (not in 2.2.2's public header), the same expression.
void mulInertVec(mjtNum res[6], const mjtNum i[10], const mjtNum v[6]) {
  res[0] = i[0] * v[0] + i[3] * v[1] + i[4] * v[2] - i[8] * v[4] + i[7] * v[5];
  res[1] = i[3] * v[0] + i[1] * v[1] + i[5] * v[2] + i[8] * v[3] - i[6] * v[5];
  res[2] = i[4] * v[0] + i[5] * v[1] + i[2] * v[2] - i[7] * v[3] + i[6] * v[4];
  res[3] = i[8] * v[1] - i[7] * v[2] + i[9] * v[3];
  res[4] = i[6] * v[2] - i[8] * v[0] + i[9] * v[4];
  res[5] = i[7] * v[0] - i[6] * v[1] + i[9] * v[5];
}

template <class Columns, class F>
inline void forColumns(const Columns& cols, F&& f) {
  for (const auto& [begin, end] : cols.runs) {
    for (int c = begin; c < end; ++c) f(c);
  }
}

// mju_mulMatMat(res, mat, x, 6, 6, nv) on the columns `cols` of 6 x nv blocks: each entry starts
// at zero and adds x * mat over the non-zero entries of mat's row, in order.
template <class Columns>
void mulMatMatColumns(mjtNum* res, const mjtNum mat[36], const mjtNum* x, int nv,
                      const Columns& cols) {
  for (int r = 0; r < 6; ++r) {
    mjtNum* row = res + r * nv;
    forColumns(cols, [row](int c) { row[c] = 0; });
    for (int k = 0; k < 6; ++k) {
      const mjtNum scale = mat[r * 6 + k];
      if (!scale) continue;
      const mjtNum* xrow = x + k * nv;
      forColumns(cols, [row, xrow, scale](int c) { row[c] += xrow[c] * scale; });
    }
  }
}

// A body's forward block starts as its parent's on the parent's columns, and zero on its own
// DOFs [own_begin, own_end).
template <class Columns>
void copyFromParent(mjtNum* block, const mjtNum* parent, int nv, const Columns& parent_cols,
                    int own_begin, int own_end) {
  for (int r = 0; r < 6; ++r) {
    forColumns(parent_cols, [&](int c) { block[r * nv + c] = parent[r * nv + c]; });
    for (int c = own_begin; c < own_end; ++c) block[r * nv + c] = 0;
  }
}

}  // namespace

void ImplicitStepper::Columns::makeRuns() {
  runs.clear();
  for (const int c : dofs) {
    if (!runs.empty() && runs.back().second == c) {
      ++runs.back().second;
    } else {
      runs.emplace_back(c, c + 1);
    }
  }
}

ImplicitStepper::ImplicitStepper(const mjModel* model) : m_(model), nv_(model->nv) {
  const mjModel* m = m_;
  const int nv = nv_;
  const int nbody = m->nbody;
  mirrors_ = nv > 0;
  for (int i = 0; i < m->nu; ++i) {
    if (m->actuator_gaintype[i] == mjGAIN_MUSCLE) mirrors_ = false;
  }
  for (int i = 0; i < m->ntendon; ++i) {
    if (m->tendon_damping[i] > 0) mirrors_ = false;
  }
  if (!mirrors_) return;

  forward_cols_.assign(static_cast<std::size_t>(nbody), {});
  for (int b = 1; b < nbody; ++b) {
    auto& cols = forward_cols_[static_cast<std::size_t>(b)].dofs;
    cols = forward_cols_[static_cast<std::size_t>(m->body_parentid[b])].dofs;
    for (int j = m->body_dofadr[b]; j < m->body_dofadr[b] + m->body_dofnum[b]; ++j) {
      // The parent's columns must stay a prefix: DOFs are numbered down the tree.
      if (!cols.empty() && j <= cols.back()) mirrors_ = false;
      cols.push_back(j);
    }
  }
  backward_cols_ = forward_cols_;
  for (int b = nbody - 1; b > 0; --b) {
    auto& own = backward_cols_[static_cast<std::size_t>(b)].dofs;
    std::sort(own.begin(), own.end());
    own.erase(std::unique(own.begin(), own.end()), own.end());
    const int p = m->body_parentid[b];
    if (p == 0) continue;
    auto& parent = backward_cols_[static_cast<std::size_t>(p)].dofs;
    parent.insert(parent.end(), own.begin(), own.end());
  }
  zeroed_cols_.assign(static_cast<std::size_t>(nbody), {});
  for (int b = 1; b < nbody; ++b) {
    const int p = m->body_parentid[b];
    zeroed_cols_[static_cast<std::size_t>(b)] =
        backward_cols_[static_cast<std::size_t>(p != 0 ? p : b)];
  }
  for (auto* set : {&forward_cols_, &backward_cols_, &zeroed_cols_}) {
    for (Columns& cols : *set) cols.makeRuns();
  }

  // mj_makeMSparse: row i holds its ancestors, itself and its descendants, ascending.
  rownnz_.assign(static_cast<std::size_t>(nv), 0);
  for (int i = nv - 1; i >= 0; --i) {
    int j = i;
    ++rownnz_[static_cast<std::size_t>(i)];
    while ((j = m->dof_parentid[j]) >= 0) {
      ++rownnz_[static_cast<std::size_t>(i)];
      ++rownnz_[static_cast<std::size_t>(j)];
    }
  }
  rowadr_.assign(static_cast<std::size_t>(nv), 0);
  for (int i = 1; i < nv; ++i) {
    rowadr_[static_cast<std::size_t>(i)] =
        rowadr_[static_cast<std::size_t>(i - 1)] + rownnz_[static_cast<std::size_t>(i - 1)];
  }
  if (rowadr_.back() + rownnz_.back() != m->nD) mirrors_ = false;
  colind_.assign(static_cast<std::size_t>(m->nD), 0);
  from_qM_.assign(static_cast<std::size_t>(m->nD), 0);
  remaining_ = rownnz_;
  for (int i = nv - 1; i >= 0; --i) {
    const auto row = [&](int r) { return static_cast<std::size_t>(r); };
    int adr = m->dof_Madr[i];  // mj_setMSparse walks qM's row i from its diagonal
    std::size_t k = row(rowadr_[row(i)] + --remaining_[row(i)]);
    colind_[k] = i;
    from_qM_[k] = adr++;
    int j = i;
    while ((j = m->dof_parentid[j]) >= 0) {
      k = row(rowadr_[row(i)] + --remaining_[row(i)]);
      colind_[k] = j;
      from_qM_[k] = adr;
      k = row(rowadr_[row(j)] + --remaining_[row(j)]);
      colind_[k] = i;
      from_qM_[k] = adr++;
    }
  }
  // Every entry copied into qDeriv must be one this stepper computes.
  for (int i = 0; i < nv && mirrors_; ++i) {
    const auto& cols = backward_cols_[static_cast<std::size_t>(m->dof_bodyid[i])].dofs;
    for (int k = rowadr_[static_cast<std::size_t>(i)];
         k < rowadr_[static_cast<std::size_t>(i)] + rownnz_[static_cast<std::size_t>(i)]; ++k) {
      if (!std::binary_search(cols.begin(), cols.end(), colind_[static_cast<std::size_t>(k)])) {
        mirrors_ = false;
      }
    }
  }

  const auto block = static_cast<std::size_t>(6 * nv);
  dcvel_.assign(static_cast<std::size_t>(nbody) * block, 0);
  dcacc_.assign(static_cast<std::size_t>(nbody) * block, 0);
  dcfrcbody_.assign(static_cast<std::size_t>(nbody) * block, 0);
  dcdofdot_.assign(static_cast<std::size_t>(nv) * block, 0);
  dfdv_.assign(static_cast<std::size_t>(nv) * static_cast<std::size_t>(nv), 0);
  qfrc_.assign(static_cast<std::size_t>(nv), 0);
  qacc_.assign(static_cast<std::size_t>(nv), 0);
}

// mjd_rne_vel: subtracts d qfrc_bias / d qvel from dfdv_.
void ImplicitStepper::rneVelocity(const mjData* d) {
  const mjModel* m = m_;
  const int nv = nv_;
  const int nbody = m->nbody;
  const auto at = [nv](std::vector<mjtNum>& v, int index) {
    return v.data() + static_cast<std::size_t>(index) * static_cast<std::size_t>(6 * nv);
  };
  mjtNum mat[36], mat1[36], mat2[36], dmul[36], tmp[6];

  // mjd_comVel_vel: Dcvel and Dcdofdot, forward over the bodies.
  for (int i = 1; i < nbody; ++i) {
    const int p = m->body_parentid[i];
    const auto& cols = forward_cols_[static_cast<std::size_t>(i)];
    mjtNum* dcvel = at(dcvel_, i);
    const int own_begin = m->body_dofadr[i], own_end = own_begin + m->body_dofnum[i];
    copyFromParent(dcvel, at(dcvel_, p), nv, forward_cols_[static_cast<std::size_t>(p)], own_begin,
                   own_end);
    for (int j = m->body_dofadr[i]; j < m->body_dofadr[i] + m->body_dofnum[i]; ++j) {
      switch (m->jnt_type[m->dof_jntid[j]]) {
        case mjJNT_FREE:
          for (int t = 0; t < 3; ++t) {  // Dcdofdot = 0 for the translations
            for (int r = 0; r < 6; ++r) {
              mjtNum* row = at(dcdofdot_, j + t) + r * nv;
              forColumns(cols, [row](int c) { row[c] = 0; });
            }
          }
          for (int k = 0; k < 6; ++k) {
            dcvel[k * nv + j + 0] += d->cdof[(j + 0) * 6 + k];
            dcvel[k * nv + j + 1] += d->cdof[(j + 1) * 6 + k];
            dcvel[k * nv + j + 2] += d->cdof[(j + 2) * 6 + k];
          }
          j += 3;
          [[fallthrough]];
        case mjJNT_BALL:
          for (int t = 0; t < 3; ++t) {
            crossMotionVel(mat, d->cdof + 6 * (j + t));
            mulMatMatColumns(at(dcdofdot_, j + t), mat, dcvel, nv, cols);
          }
          for (int k = 0; k < 6; ++k) {
            dcvel[k * nv + j + 0] += d->cdof[(j + 0) * 6 + k];
            dcvel[k * nv + j + 1] += d->cdof[(j + 1) * 6 + k];
            dcvel[k * nv + j + 2] += d->cdof[(j + 2) * 6 + k];
          }
          j += 2;
          break;
        default:
          crossMotionVel(mat, d->cdof + 6 * j);
          mulMatMatColumns(at(dcdofdot_, j), mat, dcvel, nv, cols);
          for (int k = 0; k < 6; ++k) dcvel[k * nv + j] += d->cdof[j * 6 + k];
      }
    }
  }

  // Dcacc and the bodies' own Dcfrcbody, forward over the bodies.
  mjtNum* scratch = at(dcfrcbody_, 0);  // the world's block, as MuJoCo uses it
  for (int i = 1; i < nbody; ++i) {
    const int p = m->body_parentid[i];
    const auto& cols = forward_cols_[static_cast<std::size_t>(i)];
    mjtNum* dcacc = at(dcacc_, i);
    copyFromParent(dcacc, at(dcacc_, p), nv, forward_cols_[static_cast<std::size_t>(p)],
                   m->body_dofadr[i], m->body_dofadr[i] + m->body_dofnum[i]);
    for (int j = m->body_dofadr[i]; j < m->body_dofadr[i] + m->body_dofnum[i]; ++j) {
      for (int k = 0; k < 6; ++k) dcacc[k * nv + j] += d->cdof_dot[j * 6 + k];
      const mjtNum* dcdofdot = at(dcdofdot_, j);
      const mjtNum qvel = d->qvel[j];
      for (int r = 0; r < 6; ++r) {
        mjtNum* row = dcacc + r * nv;
        const mjtNum* add = dcdofdot + r * nv;
        forColumns(cols, [row, add, qvel](int c) { row[c] += add[c] * qvel; });
      }
    }
    mjtNum* dcfrc = at(dcfrcbody_, i);
    for (int r = 0; r < 6; ++r) {
      mjtNum* row = dcfrc + r * nv;
      forColumns(zeroed_cols_[static_cast<std::size_t>(i)], [row](int c) { row[c] = 0; });
    }
    mulInertVecVel(dmul, d->cinert + 10 * i);
    mulMatMatColumns(dcfrc, dmul, dcacc, nv, cols);
    mulInertVec(tmp, d->cinert + 10 * i, d->cvel + i * 6);
    crossForceVel(mat, tmp);
    crossForceFrc(mat1, d->cvel + i * 6);
    mju_mulMatMat(mat2, mat1, dmul, 6, 6, 6);
    mju_addTo(mat, mat2, 36);
    mulMatMatColumns(scratch, mat, at(dcvel_, i), nv, cols);
    for (int r = 0; r < 6; ++r) {
      mjtNum* row = dcfrc + r * nv;
      const mjtNum* add = scratch + r * nv;
      forColumns(cols, [row, add](int c) { row[c] += add[c]; });
    }
  }

  // Backward: each body's Dcfrcbody into its parent's.
  for (int i = nbody - 1; i > 0; --i) {
    const int p = m->body_parentid[i];
    if (!p) continue;
    mjtNum* parent = at(dcfrcbody_, p);
    const mjtNum* child = at(dcfrcbody_, i);
    for (int r = 0; r < 6; ++r) {
      mjtNum* row = parent + r * nv;
      const mjtNum* add = child + r * nv;
      forColumns(backward_cols_[static_cast<std::size_t>(p)],
                 [row, add](int c) { row[c] += add[c]; });
    }
  }

  // DfDv -= D(cdof * cfrc_body)
  for (int i = 0; i < nv; ++i) {
    const int b = m->dof_bodyid[i];
    mjtNum* row = dfdv_.data() + static_cast<std::size_t>(i) * static_cast<std::size_t>(nv);
    for (int k = 0; k < 6; ++k) {
      const mjtNum scale = -d->cdof[i * 6 + k];
      const mjtNum* frc = at(dcfrcbody_, b) + k * nv;
      forColumns(backward_cols_[static_cast<std::size_t>(b)],
                 [row, frc, scale](int c) { row[c] += frc[c] * scale; });
    }
  }
}

void ImplicitStepper::smoothVelocityDerivative(mjData* d) {
  const mjModel* m = m_;
  const int nv = nv_;
  std::fill(dfdv_.begin(), dfdv_.end(), 0.0);
  mjtNum* dfdv = dfdv_.data();
  // mjd_actuator_vel (affine gains and biases: the constructor refuses muscles).
  if (!mjDISABLED(mjDSBL_ACTUATION)) {
    for (int i = 0; i < m->nu; ++i) {
      mjtNum bias_vel = 0, gain_vel = 0;
      if (m->actuator_biastype[i] == mjBIAS_AFFINE) bias_vel = m->actuator_biasprm[mjNBIAS * i + 2];
      if (m->actuator_gaintype[i] == mjGAIN_AFFINE) gain_vel = m->actuator_gainprm[mjNGAIN * i + 2];
      if (gain_vel != 0) {
        bias_vel += gain_vel * (m->actuator_dyntype[i] == mjDYN_NONE ? d->ctrl[i]
                                                                     : d->act[i - (m->nu - m->na)]);
      }
      if (bias_vel != 0) {  // addJTBJ with one row
        const mjtNum* moment = d->actuator_moment + i * nv;
        for (int k = 0; k < nv; ++k) {
          if (moment[k]) mju_addToScl(dfdv + k * nv, moment, moment[k] * bias_vel, nv);
        }
      }
    }
  }
  // mjd_passive_vel: DOF damping (the constructor refuses tendon damping and fluid forces).
  if (!mjDISABLED(mjDSBL_PASSIVE)) {
    for (int i = 0; i < nv; ++i) dfdv[i * (nv + 1)] -= m->dof_damping[i];
  }
  rneVelocity(d);
  for (int i = 0; i < nv; ++i) {
    for (int k = rowadr_[static_cast<std::size_t>(i)];
         k < rowadr_[static_cast<std::size_t>(i)] + rownnz_[static_cast<std::size_t>(i)]; ++k) {
      d->qDeriv[k] = dfdv[i * nv + colind_[static_cast<std::size_t>(k)]];
    }
  }
}

// mj_implicitSkip's rest: qLU = qM - dt qDeriv, its sparse LU without fill-in, the solve for
// qacc, and mj_advance.
void ImplicitStepper::factorAndAdvance(mjData* d) {
  const mjModel* m = m_;
  const int nv = nv_;
  const int* rownnz = rownnz_.data();
  const int* rowadr = rowadr_.data();
  const int* colind = colind_.data();
  mjtNum* LU = d->qLU;
  for (int k = 0; k < m->nD; ++k) LU[k] = d->qM[from_qM_[static_cast<std::size_t>(k)]];
  mju_addToScl(LU, d->qDeriv, -m->opt.timestep, m->nD);

  int* remaining = remaining_.data();
  std::memcpy(remaining, rownnz, sizeof(int) * static_cast<std::size_t>(nv));
  for (int i = nv - 1; i >= 0; --i) {
    const int ii = rowadr[i] + remaining[i] - 1;
    remaining[i]--;
    if (colind[ii] != i) mju_error("missing diagonal element in mju_factorLUSparse");
    if (mju_abs(LU[ii]) < mjMINVAL) mju_error("diagonal element too small in mju_factorLUSparse");
    for (int j = i - 1; j >= 0; --j) {
      const int ji = rowadr[j] + remaining[j] - 1;
      if (colind[ji] != i) continue;
      remaining[j]--;
      LU[ji] = LU[ji] / LU[ii];
      const mjtNum LUji = LU[ji];
      int icnt = rowadr[i], jcnt = rowadr[j];
      while (jcnt < rowadr[j] + remaining[j]) {
        if (colind[icnt] == colind[jcnt]) {
          LU[jcnt++] -= LU[icnt++] * LUji;
        } else if (colind[icnt] > colind[jcnt]) {
          jcnt++;
        } else {
          mju_error("mju_factorLUSparse requires fill-in");
        }
      }
      if (icnt != rowadr[i] + remaining[i] || jcnt != rowadr[j] + remaining[j]) {
        mju_error("row processing incomplete in mju_factorLUSparse");
      }
    }
  }

  mjtNum* qfrc = qfrc_.data();
  mjtNum* res = qacc_.data();
  mju_add(qfrc, d->qfrc_smooth, d->qfrc_constraint, nv);
  for (int i = nv - 1; i >= 0; --i) {  // (U + I) res = qfrc
    res[i] = qfrc[i];
    int j = rownnz[i] - 1;
    while (colind[rowadr[i] + j] > i) {
      res[i] -= res[colind[rowadr[i] + j]] * LU[rowadr[i] + j];
      j--;
    }
  }
  for (int i = 0; i < nv; ++i) {  // L res = res
    int j = 0;
    while (colind[rowadr[i] + j] < i) {
      res[i] -= res[colind[rowadr[i] + j]] * LU[rowadr[i] + j];
      j++;
    }
    res[i] /= LU[rowadr[i] + j];
  }

  // mj_advance
  if (m->na) {
    mju_addToScl(d->act, d->act_dot, m->opt.timestep, m->na);
    for (int i = 0; i < m->na; ++i) {
      const int iu = i + m->nu - m->na;
      if (m->actuator_actlimited[iu]) {
        const mjtNum* range = m->actuator_actrange + 2 * iu;
        d->act[i] = mju_clip(d->act[i], range[0], range[1]);
      }
    }
  }
  mju_addToScl(d->qvel, res, m->opt.timestep, nv);
  mj_integratePos(m, d->qpos, d->qvel, m->opt.timestep);
  d->time += m->opt.timestep;
}

bool ImplicitStepper::mirrorsMujoco() const {
  // The options a caller may change between steps (an integrator test, a fluid experiment).
  return mirrors_ && m_->opt.integrator == mjINT_IMPLICIT && m_->opt.viscosity == 0 &&
         m_->opt.density == 0;
}

void ImplicitStepper::step(mjData* d) {
  const mjModel* m = m_;
  if (!mirrorsMujoco()) {
    mj_step(m, d);
    return;
  }
  const mjtNum start = mjcb_time ? mjcb_time() : 0;
  mj_checkPos(m, d);
  mj_checkVel(m, d);
  mj_forward(m, d);
  mj_checkAcc(m, d);
  if (mjENABLED(mjENBL_FWDINV)) mj_compareFwdInv(m, d);
  // mj_implicit: the structure mj_makeMSparse writes, the derivative, the factor and the advance.
  std::copy(rownnz_.begin(), rownnz_.end(), d->D_rownnz);
  std::copy(rowadr_.begin(), rowadr_.end(), d->D_rowadr);
  std::copy(colind_.begin(), colind_.end(), d->D_colind);
  smoothVelocityDerivative(d);
  factorAndAdvance(d);
  d->timer[mjTIMER_STEP].duration += (mjcb_time ? mjcb_time() : 0) - start;
  d->timer[mjTIMER_STEP].number++;
}

}  // namespace needlebench::sim
