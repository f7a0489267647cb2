#include "render/render_rig.hpp"

namespace needlebench::render {
namespace {

bool sameOptions(const RenderOptions& a, const RenderOptions& b) {
  return a.max_geoms == b.max_geoms && a.shadow_clip == b.shadow_clip &&
         a.multisamples == b.multisamples && a.hide_markers == b.hide_markers &&
         a.read_depth == b.read_depth && a.shadows == b.shadows && a.shadow_size == b.shadow_size &&
         a.slices == b.slices && a.stacks == b.stacks && a.cull_outside_view == b.cull_outside_view;
}

}  // namespace

RenderRig::~RenderRig() {
  renderer_.reset();
  if (scratch_ != nullptr) mj_deleteData(scratch_);
}

Renderer& RenderRig::prepare(const mjModel* m, const mjData* d, int width, int height,
                             const RenderOptions& options, bool* rebuilt) {
  if (!context_) context_ = std::make_unique<OffscreenContext>();
  context_->makeCurrent();
  const bool same = renderer_ && model_ == m && width_ == width && height_ == height &&
                    sameOptions(options_, options);
  if (!same) {
    // Another model (another needle) needs its own GL assets and data layout.
    renderer_.reset();
    if (scratch_ != nullptr && model_ != m) {
      mj_deleteData(scratch_);
      scratch_ = nullptr;
    }
    renderer_ = std::make_unique<Renderer>(m, width, height, options);
    if (scratch_ == nullptr) scratch_ = mj_makeData(m);
    model_ = m;
    width_ = width;
    height_ = height;
    options_ = options;
  }
  if (rebuilt != nullptr) *rebuilt = !same;
  // Positions recomputed from qpos: mj_step leaves those of the step's start in mjData.
  mju_copy(scratch_->qpos, d->qpos, m->nq);
  mj_kinematics(m, scratch_);
  mj_comPos(m, scratch_);
  mj_camlight(m, scratch_);
  return *renderer_;
}

}  // namespace needlebench::render
