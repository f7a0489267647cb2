// An off-screen OpenGL context (Mesa OSMesa, software rendering, no display needed). MuJoCo's
// renderer draws into its own framebuffer object, but GL needs a current context to exist first.
// A context is current on the thread that created it: make one per thread (worker) that renders.
#pragma once

#include <vector>

namespace needlebench::render {

class OffscreenContext {
 public:
  // Creates an RGBA context with a 24-bit depth and 8-bit stencil buffer and makes it current on
  // the calling thread. The default framebuffer is only the backing OSMesa requires; MuJoCo's
  // offscreen buffer (mjFB_OFFSCREEN) is sized by the model. Throws std::runtime_error on failure.
  explicit OffscreenContext(int width = 1280, int height = 1024);
  ~OffscreenContext();
  OffscreenContext(const OffscreenContext&) = delete;
  OffscreenContext& operator=(const OffscreenContext&) = delete;

  // Makes this context current on the calling thread again (e.g. after another context was).
  void makeCurrent();

 private:
  void* context_ = nullptr;  // OSMesaContext, kept opaque so callers need no GL headers
  int width_;
  int height_;
  std::vector<unsigned char> buffer_;
};

// True when some GL context is current on the calling thread.
bool hasCurrentContext();

}  // namespace needlebench::render
