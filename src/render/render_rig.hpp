// What rendering a world takes, kept together: a GL context, a renderer bound to the world's
// model, and a scratch mjData holding a copy of the world's state (rendering needs a mutable
// mjData; the world's own is the simulation's). One per worker thread, reused across trials
// and by whoever renders there (e.g. each trial's stereo tracker); it makes its context current
// before each use, so several rigs can share a thread.
#pragma once

#include <memory>

#include <mujoco/mujoco.h>
#include <opencv2/core.hpp>

#include "render/offscreen_context.hpp"
#include "render/renderer.hpp"

namespace needlebench::render {

class RenderRig {
 public:
  RenderRig() = default;
  ~RenderRig();
  RenderRig(const RenderRig&) = delete;
  RenderRig& operator=(const RenderRig&) = delete;

  // Makes the context current (creating it on first use, in the calling thread) and a renderer
  // for model `m` at width x height with `options`, unless the one there already is; then copies
  // the state `d` (qpos) into the scratch data and recomputes its poses, cameras and lights.
  // Returns the renderer; scratch() holds the state. `rebuilt` tells whether the renderer is
  // new (and so has no surface finishes).
  Renderer& prepare(const mjModel* m, const mjData* d, int width, int height,
                    const RenderOptions& options, bool* rebuilt = nullptr);

  mjData* scratch() { return scratch_; }

 private:
  // Declared in this order so that the renderer (GL objects) goes before its context.
  std::unique_ptr<OffscreenContext> context_;
  std::unique_ptr<Renderer> renderer_;
  const mjModel* model_ = nullptr;
  int width_ = 0;
  int height_ = 0;
  RenderOptions options_;
  mjData* scratch_ = nullptr;
};

}  // namespace needlebench::render
