#include "motion/scene_checker.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace needlebench::motion {
namespace {
constexpr int kOwnerWorld = -1;
constexpr int kOwnerNeedle = 2;
constexpr int kCheckStack = 1 << 16;  // mjtNum: 512 kB for the broadphase's buffers
}  // namespace

SceneChecker::SceneChecker(std::shared_ptr<const sim::SceneModel> scene, double clearance,
                           ContactSweep sweep)
    : sweep_(sweep), scene_(std::move(scene)), clearance_(clearance) {
  model_ = mj_copyModel(nullptr, scene_->checkModel());
  // Contacts are generated up to the margin, so pairs within the clearance are seen.
  for (int g = 0; g < model_->ngeom; ++g) model_->geom_margin[g] = clearance_;
  // mj_kinematics and mj_collision use no constraint rows, and the collision's stack is a few
  // body-pair lists: without the scene's njmax 3000 (dense njmax x njmax solver arrays) the data
  // is kilobytes instead of ~200 MB, and a scene's setup ~0.4 s shorter. The contact buffer
  // (nconmax) stays.
  model_->njmax = 1;
  model_->nstack = std::min(model_->nstack, kCheckStack);
  data_ = mj_makeData(model_);
  const auto& idx = scene_->checkIndex();
  geom_owner_.assign(static_cast<std::size_t>(model_->ngeom), kOwnerWorld);
  geom_is_insert_.assign(static_cast<std::size_t>(model_->ngeom), false);
  geom_is_hand_.assign(static_cast<std::size_t>(model_->ngeom), false);
  for (int arm = 0; arm < sim::kArms; ++arm) {
    for (int g : idx.arm[static_cast<std::size_t>(arm)].geoms) {
      geom_owner_[static_cast<std::size_t>(g)] = arm;
    }
    for (const auto& blade : idx.arm[static_cast<std::size_t>(arm)].blade_geoms) {
      for (int g : blade) geom_is_insert_[static_cast<std::size_t>(g)] = true;
    }
    const std::string prefix = "psm" + std::to_string(arm + 1) + "_";
    for (const char* part : {"clevis", "wrist"}) {
      const int g = mj_name2id(model_, mjOBJ_GEOM, (prefix + part).c_str());
      if (g >= 0) geom_is_hand_[static_cast<std::size_t>(g)] = true;
    }
  }
  for (int g : idx.needle_geoms) geom_owner_[static_cast<std::size_t>(g)] = kOwnerNeedle;
  contype_.assign(model_->geom_contype, model_->geom_contype + model_->ngeom);
  conaffinity_.assign(model_->geom_conaffinity, model_->geom_conaffinity + model_->ngeom);
  for (int g = 0; g < model_->ngeom; ++g) {
    // restrictToMoving keeps the still geoms' bits in the upper half.
    if (((contype_[static_cast<std::size_t>(g)] | conaffinity_[static_cast<std::size_t>(g)]) >>
         16) != 0) {
      throw std::logic_error("SceneChecker: a geom's contype or conaffinity exceeds 16 bits");
    }
  }
  if (sweep_ == ContactSweep::kCandidatePairs && !buildCandidatePairs()) {
    sweep_ = ContactSweep::kMujoco;
  }
}

// The geom pairs mj_collision (MuJoCo 2.2.2, engine_collision_driver.c) can hand to the
// narrowphase, in its order: body pairs by signature (b1 < b2), then b1's geoms, then b2's.
//
// Why the broadphase can be left out: mj_collideGeoms rejects a pair whose centres are farther
// apart than rbound1 + rbound2 + max(margin1, margin2). The broadphase keeps a body pair when
// their boxes (on the scene's covariance axes) overlap; each geom's box is its centre's projection
// +- (rbound + its own margin). A pair that passes the sphere filter has every projected distance
// <= rbound1 + rbound2 + max(margins) < the boxes' reach, short of it by the smaller margin (the
// clearance, > 0), far beyond the float rounding of the sort. Pairs with the world body's geoms,
// or with a world-welded body holding a plane, skip the sweep and are always kept; any other pair
// must have both rbounds > 0 (else the model goes to kMujoco).
bool SceneChecker::buildCandidatePairs() {
  const mjModel* m = model_;
  if (mjDISABLED(mjDSBL_CONSTRAINT) || mjDISABLED(mjDSBL_CONTACT) || m->nconmax == 0 ||
      m->nbody < 2) {
    return false;  // mj_collision returns at once; nothing to mirror
  }
  if (m->npair > 0 || m->opt.collision == mjCOL_PAIR) return false;  // explicit pairs
  if (mjENABLED(mjENBL_OVERRIDE)) return false;  // mj_assignMargin would override the margin
  if (!(clearance_ > 0)) return false;           // the margins are the sweep's slack
  const auto has_plane_or_hfield = [m](int b) {
    for (int g = m->body_geomadr[b]; g < m->body_geomadr[b] + m->body_geomnum[b]; ++g) {
      if (m->geom_type[g] == mjGEOM_PLANE || m->geom_type[g] == mjGEOM_HFIELD) return true;
    }
    return false;
  };
  const auto can_collide = [this, m](int b) {
    for (int g = m->body_geomadr[b]; g < m->body_geomadr[b] + m->body_geomnum[b]; ++g) {
      if (contype_[static_cast<std::size_t>(g)] || conaffinity_[static_cast<std::size_t>(g)]) {
        return true;
      }
    }
    return false;
  };
  const auto always_paired = [&](int b) {
    return can_collide(b) && ((b == 0 && m->body_geomnum[b] > 0) ||
                              (m->body_weldid[b] == 0 && has_plane_or_hfield(b)));
  };
  const auto excluded = [m](int b1, int b2) {
    const int signature = ((b1 + 1) << 16) + (b2 + 1);
    for (int k = 0; k < m->nexclude; ++k) {
      if (m->exclude_signature[k] == signature) return true;
    }
    return false;
  };
  const bool filter_parent = !mjDISABLED(mjDSBL_FILTERPARENT);
  pairs_.clear();
  for (int b1 = 0; b1 < m->nbody; ++b1) {
    for (int b2 = b1 + 1; b2 < m->nbody; ++b2) {
      if (excluded(b1, b2)) continue;
      const bool swept = !always_paired(b1) && !always_paired(b2);
      for (int h1 = m->body_geomadr[b1]; h1 < m->body_geomadr[b1] + m->body_geomnum[b1]; ++h1) {
        for (int h2 = m->body_geomadr[b2]; h2 < m->body_geomadr[b2] + m->body_geomnum[b2]; ++h2) {
          int g1 = h1, g2 = h2;
          if (m->geom_type[g1] > m->geom_type[g2]) std::swap(g1, g2);
          const int t1 = m->geom_type[g1], t2 = m->geom_type[g2];
          if (!mjCOLLISIONFUNC[t1][t2]) continue;
          // mj_contactFilter: compatible bits, different weld bodies, not weld parent and child.
          const auto k1 = static_cast<std::size_t>(g1), k2 = static_cast<std::size_t>(g2);
          if (!(contype_[k1] & conaffinity_[k2]) && !(contype_[k2] & conaffinity_[k1])) continue;
          const int weld1 = m->body_weldid[m->geom_bodyid[g1]];
          const int weld2 = m->body_weldid[m->geom_bodyid[g2]];
          if (weld1 == weld2) continue;
          if (filter_parent && weld1 && weld2 &&
              (weld1 == m->body_weldid[m->body_parentid[weld2]] ||
               weld2 == m->body_weldid[m->body_parentid[weld1]])) {
            continue;
          }
          const bool spheres = m->geom_rbound[g1] > 0 && m->geom_rbound[g2] > 0;
          if (swept && !spheres) return false;  // the sweep's boxes would decide
          CandidatePair p{};
          p.geom1 = g1;
          p.geom2 = g2;
          p.collide = mjCOLLISIONFUNC[t1][t2];
          p.margin = mju_max(m->geom_margin[g1], m->geom_margin[g2]);
          p.sphere_reach = spheres ? m->geom_rbound[g1] + m->geom_rbound[g2] + p.margin : -1;
          p.plane1 = t1 == mjGEOM_PLANE && m->geom_rbound[g2] > 0;
          p.plane2 = t2 == mjGEOM_PLANE && m->geom_rbound[g1] > 0;
          p.box_box = t1 == mjGEOM_BOX && t2 == mjGEOM_BOX;
          pairs_.push_back(p);
        }
      }
    }
  }
  return true;
}

void SceneChecker::restrictToMoving(int arm, bool needle_moves) {
  // The moving bodies: the subtrees (under the world) of the arm and, when it moves, the needle.
  const auto& idx = scene_->checkIndex();
  const int arm_root = model_->body_rootid[idx.arm[static_cast<std::size_t>(arm)].rcm_body];
  const int needle_root = model_->body_rootid[idx.needle_body];
  moving_bodies_.clear();
  moving_geoms_.clear();
  moving_sites_.clear();
  const auto moves = [&](int body) {
    const int root = model_->body_rootid[body];
    return root == arm_root || (needle_moves && root == needle_root);
  };
  for (int b = 1; b < model_->nbody; ++b) {
    if (!moves(b)) continue;
    // movingKinematics places a body by its model pose; a mocap body's would come from mjData.
    if (model_->body_mocapid[b] >= 0) {
      throw std::logic_error("SceneChecker: a moving body is a mocap body");
    }
    moving_bodies_.push_back(b);
  }
  for (int g = 0; g < model_->ngeom; ++g) {
    if (moves(model_->geom_bodyid[g])) moving_geoms_.push_back(g);
  }
  for (int s = 0; s < model_->nsite; ++s) {
    if (moves(model_->site_bodyid[s])) moving_sites_.push_back(s);
  }
  restricted_ = true;
  moving_pairs_.clear();
  for (const CandidatePair& p : pairs_) {
    const auto moving = [&](int g) {
      const int owner = geom_owner_[static_cast<std::size_t>(g)];
      return owner == arm || (needle_moves && owner == kOwnerNeedle);
    };
    if (moving(p.geom1) || moving(p.geom2)) moving_pairs_.push_back(p);
  }
  // MuJoCo collides g1 and g2 when (contype1 & conaffinity2) || (contype2 & conaffinity1).
  // Still geoms: contype shifted up, conaffinity as is, so two still geoms never match. Moving
  // geoms: both bits in both halves, so they match a still geom, and each other, exactly when
  // the original bits did.
  for (int g = 0; g < model_->ngeom; ++g) {
    const auto k = static_cast<std::size_t>(g);
    const int owner = geom_owner_[k];
    const bool moving = owner == arm || (needle_moves && owner == kOwnerNeedle);
    model_->geom_contype[g] = moving ? contype_[k] | (contype_[k] << 16) : contype_[k] << 16;
    model_->geom_conaffinity[g] =
        moving ? conaffinity_[k] | (conaffinity_[k] << 16) : conaffinity_[k];
  }
}

void SceneChecker::unrestrict() {
  std::copy(contype_.begin(), contype_.end(), model_->geom_contype);
  std::copy(conaffinity_.begin(), conaffinity_.end(), model_->geom_conaffinity);
  restricted_ = false;
}

void SceneChecker::movingKinematics() {
  const mjModel* m = model_;
  mjData* d = data_;
  mj_normalizeQuat(m, d->qpos);  // mj_kinematics' first step
  for (const int i : moving_bodies_) {
    mjtNum pos[3], quat[4], qloc[4], qtmp[4], vec[3], vec1[3], xanchor[3], xaxis[3];
    if (m->body_jntnum[i] == 1 && m->jnt_type[m->body_jntadr[i]] == mjJNT_FREE) {
      const int jid = m->body_jntadr[i];
      const int qadr = m->jnt_qposadr[jid];
      mju_copy3(pos, d->qpos + qadr);
      mju_copy4(quat, d->qpos + qadr + 3);
      mju_copy3(xanchor, pos);
      xaxis[0] = xaxis[1] = 0;
      xaxis[2] = 1;
      mju_copy3(d->xanchor + 3 * jid, xanchor);
      mju_copy3(d->xaxis + 3 * jid, xaxis);
    } else {
      const int pid = m->body_parentid[i];
      mju_rotVecMat(vec, m->body_pos + 3 * i, d->xmat + 9 * pid);
      mju_add3(pos, d->xpos + 3 * pid, vec);
      mju_mulQuat(quat, d->xquat + 4 * pid, m->body_quat + 4 * i);
      for (int j = 0; j < m->body_jntnum[i]; ++j) {
        const int jid = m->body_jntadr[i] + j;
        const int qadr = m->jnt_qposadr[jid];
        const int type = m->jnt_type[jid];
        mju_rotVecQuat(xaxis, m->jnt_axis + 3 * jid, quat);
        mju_rotVecQuat(xanchor, m->jnt_pos + 3 * jid, quat);
        mju_addTo3(xanchor, pos);
        if (type == mjJNT_SLIDE) {
          mju_addToScl3(pos, xaxis, d->qpos[qadr] - m->qpos0[qadr]);
        } else if (type == mjJNT_BALL || type == mjJNT_HINGE) {
          if (type == mjJNT_BALL) {
            mju_copy4(qloc, d->qpos + qadr);
          } else {
            mju_axisAngle2Quat(qloc, m->jnt_axis + 3 * jid, d->qpos[qadr] - m->qpos0[qadr]);
          }
          mju_mulQuat(qtmp, quat, qloc);
          mju_copy4(quat, qtmp);
          mju_sub3(vec, xanchor, pos);
          mju_rotVecQuat(vec1, m->jnt_pos + 3 * jid, quat);
          pos[0] += (vec[0] - vec1[0]);
          pos[1] += (vec[1] - vec1[1]);
          pos[2] += (vec[2] - vec1[2]);
        } else {
          throw std::logic_error("SceneChecker: a moving body has a joint of unknown type");
        }
        mju_copy3(d->xanchor + 3 * jid, xanchor);
        mju_copy3(d->xaxis + 3 * jid, xaxis);
      }
    }
    mju_normalize4(quat);
    mju_copy4(d->xquat + 4 * i, quat);
    mju_copy3(d->xpos + 3 * i, pos);
    mju_quat2Mat(d->xmat + 9 * i, quat);
  }
  for (const int i : moving_bodies_) {
    mj_local2Global(d, d->xipos + 3 * i, d->ximat + 9 * i, m->body_ipos + 3 * i,
                    m->body_iquat + 4 * i, i, m->body_sameframe[i]);
  }
  for (const int g : moving_geoms_) {
    mj_local2Global(d, d->geom_xpos + 3 * g, d->geom_xmat + 9 * g, m->geom_pos + 3 * g,
                    m->geom_quat + 4 * g, m->geom_bodyid[g], m->geom_sameframe[g]);
  }
  for (const int s : moving_sites_) {
    mj_local2Global(d, d->site_xpos + 3 * s, d->site_xmat + 9 * s, m->site_pos + 3 * s,
                    m->site_quat + 4 * s, m->site_bodyid[s], m->site_sameframe[s]);
  }
}

// Needle contacts with an arm's touch links are meant to be there.
bool SceneChecker::meantToTouch(const SceneConfiguration& c, int needle_owner, int arm_owner,
                                int arm_geom) const {
  if (needle_owner != kOwnerNeedle || arm_owner < 0 || arm_owner >= sim::kArms) return false;
  const auto a = static_cast<std::size_t>(arm_owner);
  const auto g = static_cast<std::size_t>(arm_geom);
  switch (c.touch[a]) {
    case NeedleTouch::kNone:
      return false;
    case NeedleTouch::kJawInserts:
      return geom_is_insert_[g];
    case NeedleTouch::kHand:
      return geom_is_insert_[g] || geom_is_hand_[g];
  }
  return false;
}

SceneChecker::~SceneChecker() {
  mj_deleteData(data_);
  mj_deleteModel(model_);
}

bool SceneChecker::collisionFree(const SceneConfiguration& c, std::string* what) {
  ++checks_;
  const auto& idx = scene_->checkIndex();
  mju_copy(data_->qpos, model_->qpos0, model_->nq);  // needle in its rest shape
  for (int arm = 0; arm < sim::kArms; ++arm) {
    const auto& a = idx.arm[static_cast<std::size_t>(arm)];
    for (int i = 0; i < robot::kArmJoints; ++i) {
      data_->qpos[a.qpos[static_cast<std::size_t>(i)]] = c.q[static_cast<std::size_t>(arm)](i);
    }
    for (int b = 0; b < 2; ++b) {
      data_->qpos[a.jaw_qpos[static_cast<std::size_t>(b)]] =
          0.5 * c.jaw[static_cast<std::size_t>(arm)];
    }
  }
  geometry::poseToMujoco(c.needle, data_->qpos + idx.needle_qpos,
                         data_->qpos + idx.needle_qpos + 3);
  if (restricted_) {
    movingKinematics();
  } else {
    mj_kinematics(model_, data_);
  }
  // A contact-filter callback would decide pairs the list cannot know about.
  if (sweep_ == ContactSweep::kCandidatePairs && !mjcb_contactfilter) {
    return sweepCandidatePairs(c, what);
  }
  mj_collision(model_, data_);
  return judgeMujocoContacts(c, what);
}

bool SceneChecker::judgeMujocoContacts(const SceneConfiguration& c, std::string* what) const {
  for (int i = 0; i < data_->ncon; ++i) {
    const mjContact& con = data_->contact[i];
    if (con.dist >= clearance_) continue;
    const int o1 = geom_owner_[static_cast<std::size_t>(con.geom1)];
    const int o2 = geom_owner_[static_cast<std::size_t>(con.geom2)];
    if (meantToTouch(c, o1, o2, con.geom2) || meantToTouch(c, o2, o1, con.geom1)) continue;
    if (what) {
      *what = std::string(mj_id2name(model_, mjOBJ_GEOM, con.geom1)) + " / " +
              mj_id2name(model_, mjOBJ_GEOM, con.geom2);
    }
    return false;
  }
  return true;
}

// mj_collideGeoms for each candidate pair, as far as the verdict needs it: the same filters in
// the same arithmetic, the narrowphase, box-box de-duplication; the contacts are judged as they
// come instead of stored, and the sweep stops at the first disallowed one. A contact that
// mj_collision could not have stored (its buffer of nconmax full) is not judged, as there.
bool SceneChecker::sweepCandidatePairs(const SceneConfiguration& c, std::string* what) {
  const mjModel* m = model_;
  const mjData* d = data_;
  data_->ncon = 0;
  const auto plane_distance = [d](int plane, int g) {  // mj_collideGeoms' plane_geom
    const mjtNum* mat = d->geom_xmat + 9 * plane;
    const mjtNum normal[3] = {mat[2], mat[5], mat[8]};
    mjtNum dif[3];
    mju_sub3(dif, d->geom_xpos + 3 * g, d->geom_xpos + 3 * plane);
    return mju_dot3(dif, normal);
  };
  mjContact con[mjMAXCONPAIR];
  int stored = 0;
  for (const CandidatePair& p : restricted_ ? moving_pairs_ : pairs_) {
    const int g1 = p.geom1, g2 = p.geom2;
    if (p.sphere_reach >= 0 &&
        mju_dist3(d->geom_xpos + 3 * g1, d->geom_xpos + 3 * g2) > p.sphere_reach) {
      continue;
    }
    if (p.plane1 && plane_distance(g1, g2) > p.margin + m->geom_rbound[g2]) continue;
    if (p.plane2 && plane_distance(g2, g1) > p.margin + m->geom_rbound[g1]) continue;
    int num = p.collide(m, d, con, g1, g2, p.margin);
    if (num <= 0) continue;
    if (num > mjMAXCONPAIR) throw std::logic_error("SceneChecker: a narrowphase overflowed");
    if (p.box_box) {  // a contact repeated later at the same point is dropped, the later kept
      int kept = 0;
      for (int i = 0; i < num; ++i) {
        bool repeated = false;
        for (int j = i + 1; j < num && !repeated; ++j) {
          repeated = con[i].pos[0] == con[j].pos[0] && con[i].pos[1] == con[j].pos[1] &&
                     con[i].pos[2] == con[j].pos[2];
        }
        if (!repeated) con[kept++] = con[i];
      }
      num = kept;
    }
    for (int i = 0; i < num; ++i) {
      if (stored++ == m->nconmax) return true;  // mj_addContact: full, nothing more is kept
      if (con[i].dist >= clearance_) continue;
      const int o1 = geom_owner_[static_cast<std::size_t>(g1)];
      const int o2 = geom_owner_[static_cast<std::size_t>(g2)];
      if (meantToTouch(c, o1, o2, g2) || meantToTouch(c, o2, o1, g1)) continue;
      if (what) {
        *what = std::string(mj_id2name(m, mjOBJ_GEOM, g1)) + " / " + mj_id2name(m, mjOBJ_GEOM, g2);
      }
      return false;
    }
  }
  return true;
}

MotionCheck::MotionCheck(SceneChecker& checker, int arm, bool needle_moves)
    : checker_(checker), arm_(arm), needle_moves_(needle_moves) {
  if (checker_.restricted_) throw std::logic_error("MotionCheck: the checker already has one");
}

MotionCheck::~MotionCheck() {
  if (restricted_) checker_.unrestrict();
}

bool MotionCheck::sameStill(const SceneConfiguration& c) const {
  for (int a = 0; a < sim::kArms; ++a) {
    const auto k = static_cast<std::size_t>(a);
    if (c.jaw[k] != first_.jaw[k] || c.touch[k] != first_.touch[k]) return false;
    if (a != arm_ && c.q[k] != first_.q[k]) return false;
  }
  return needle_moves_ || c.needle.matrix() == first_.needle.matrix();
}

bool MotionCheck::collisionFree(const SceneConfiguration& c, std::string* what) {
  if (!restricted_) {
    if (!checker_.collisionFree(c, what)) return false;
    first_ = c;
    checker_.restrictToMoving(arm_, needle_moves_);
    restricted_ = true;
    return true;
  }
  if (!sameStill(c)) {
    throw std::logic_error("MotionCheck: a configuration changed more than the moving arm");
  }
  return checker_.collisionFree(c, what);
}

}  // namespace needlebench::motion
