#include "render/offscreen_context.hpp"

#include <stdexcept>
#include <string>

#include <GL/osmesa.h>

namespace needlebench::render {

OffscreenContext::OffscreenContext(int width, int height) : width_(width), height_(height) {
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("OffscreenContext: size must be positive, got " +
                                std::to_string(width) + "x" + std::to_string(height));
  }
  OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (ctx == nullptr) throw std::runtime_error("OSMesaCreateContextExt failed");
  context_ = ctx;
  buffer_.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4);
  try {
    makeCurrent();
  } catch (...) {
    OSMesaDestroyContext(ctx);
    throw;
  }
}

OffscreenContext::~OffscreenContext() {
  auto* ctx = static_cast<OSMesaContext>(context_);
  // Leave no dangling current context behind on this thread.
  if (OSMesaGetCurrentContext() == ctx) OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0);
  OSMesaDestroyContext(ctx);
}

void OffscreenContext::makeCurrent() {
  if (!OSMesaMakeCurrent(static_cast<OSMesaContext>(context_), buffer_.data(), GL_UNSIGNED_BYTE,
                         width_, height_)) {
    throw std::runtime_error("OSMesaMakeCurrent failed");
  }
}

bool hasCurrentContext() { return OSMesaGetCurrentContext() != nullptr; }

}  // namespace needlebench::render
