// Headless OpenGL contexts for the renderer: EGL (GPU device or Mesa surfaceless) and OSMesa.
// The GL libraries are loaded with dlopen so that a process holds only the one it uses: MuJoCo's
// GL loader looks its entry points up process-wide and would pick EGL's even under OSMesa.
#pragma once

#include <memory>
#include <string>

#include "sim/sim.h"

namespace hitf::sim::internal {

/// A current-able GL context with a compatibility profile (MuJoCo 2.2 needs fixed function).
class GlContext {
 public:
  virtual ~GlContext() = default;
  /// Makes the context current on the calling thread; false on failure.
  virtual bool MakeCurrent() = 0;
  virtual GlBackend backend() const = 0;
  /// Backend, platform and GL_RENDERER, e.g. "egl (surfaceless): llvmpipe (LLVM 15.0.6, 256 bits)".
  virtual const std::string& description() const = 0;
};

/// Opens a context of the requested backend (kAuto: EGL, then OSMesa; kNone: returns nullptr).
/// `width` x `height` sizes the OSMesa buffer. Throws std::runtime_error with the reasons of
/// every attempt when the requested backend cannot start, or when it conflicts with the GL
/// library this process already committed to.
std::unique_ptr<GlContext> CreateGlContext(GlBackend requested, int width, int height);

}  // namespace hitf::sim::internal
