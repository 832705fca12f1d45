#include "sim/internal/gl_context.h"

#include <dlfcn.h>

#include <mutex>
#include <stdexcept>
#include <vector>

#include <EGL/egl.h>
#include <EGL/eglext.h>

namespace hitf::sim::internal {
namespace {

constexpr unsigned kGlRenderer = 0x1F01;  // GL_RENDERER
using GlGetStringFn = const unsigned char* (*)(unsigned);

// MuJoCo resolves GL entry points through whichever GL library is global in the process, so one
// process can only ever use one of them. This records which one was committed (process-wide by
// nature of dlopen(RTLD_GLOBAL), hence the static).
std::mutex& CommitMutex() {
  static std::mutex mu;
  return mu;
}
GlBackend& CommittedBackend() {
  static GlBackend committed = GlBackend::kNone;
  return committed;
}

std::string RendererString(GlGetStringFn get_string) {
  const unsigned char* s = get_string ? get_string(kGlRenderer) : nullptr;
  return s ? reinterpret_cast<const char*>(s) : "unknown renderer";
}

// ------------------------------------------------------------------------------------------ EGL
class EglContext final : public GlContext {
 public:
  // EGL hands every caller the same display handle per platform/device, so a display is never
  // terminated here (that would invalidate other renderers' contexts); it lives as long as the
  // process, as does the library (MuJoCo keeps pointers into it).
  ~EglContext() override {
    if (display_ != EGL_NO_DISPLAY && context_ != EGL_NO_CONTEXT) {
      make_current_(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      destroy_context_(display_, context_);
    }
  }

  // Tries GPU devices, then Mesa's software device list, then the surfaceless platform.
  static std::unique_ptr<EglContext> Open(std::string* why) {
    void* lib = dlopen("libEGL.so.1", RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
      *why = std::string("libEGL.so.1 not loadable: ") + dlerror();
      return nullptr;
    }
    auto ctx = std::unique_ptr<EglContext>(new EglContext(lib));
    if (!ctx->LoadEntryPoints(why)) return nullptr;
    if (ctx->TryDevices(/*hardware_only=*/true, why) || ctx->TryPlatform(EGL_PLATFORM_SURFACELESS_MESA, "surfaceless", why) ||
        ctx->TryDevices(/*hardware_only=*/false, why)) {
      // make the library global so MuJoCo's GL loader finds eglGetProcAddress
      dlopen("libEGL.so.1", RTLD_NOW | RTLD_NOLOAD | RTLD_GLOBAL);
      return ctx;
    }
    return nullptr;
  }

  bool MakeCurrent() override { return make_current_(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_) == EGL_TRUE; }
  GlBackend backend() const override { return GlBackend::kEgl; }
  const std::string& description() const override { return description_; }

 private:
  explicit EglContext(void* lib) : lib_(lib) {}

  template <typename F>
  bool Sym(F& f, const char* name, std::string* why) {
    f = reinterpret_cast<F>(dlsym(lib_, name));
    if (!f) *why = std::string("libEGL lacks ") + name;
    return f != nullptr;
  }

  bool LoadEntryPoints(std::string* why) {
    if (!Sym(get_proc_, "eglGetProcAddress", why) || !Sym(initialize_, "eglInitialize", why) ||
!Sym(choose_config_, "eglChooseConfig", why) ||
        !Sym(bind_api_, "eglBindAPI", why) || !Sym(create_context_, "eglCreateContext", why) ||
        !Sym(destroy_context_, "eglDestroyContext", why) || !Sym(make_current_, "eglMakeCurrent", why) ||
        !Sym(query_string_, "eglQueryString", why) || !Sym(get_error_, "eglGetError", why)) {
      return false;
    }
    get_platform_display_ = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(get_proc_("eglGetPlatformDisplayEXT"));
    query_devices_ = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(get_proc_("eglQueryDevicesEXT"));
    query_device_string_ = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(get_proc_("eglQueryDeviceStringEXT"));
    if (!get_platform_display_) {
      *why = "EGL has no eglGetPlatformDisplayEXT (EGL_EXT_platform_base)";
      return false;
    }
    return true;
  }

  // initialises `display`, creates a desktop-GL context and makes it current (no surface)
  bool Start(EGLDisplay display, const std::string& platform, std::string* why) {
    EGLint major = 0, minor = 0;
    if (display == EGL_NO_DISPLAY || !initialize_(display, &major, &minor)) {
      *why += "[" + platform + ": no display] ";
      return false;
    }
    const EGLint attribs[] = {EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_ALPHA_SIZE, 8,
                              EGL_DEPTH_SIZE, 24, EGL_STENCIL_SIZE, 8, EGL_SURFACE_TYPE, EGL_PBUFFER_BIT,
                              EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint count = 0;
    if (!choose_config_(display, attribs, &config, 1, &count) || count < 1 || !bind_api_(EGL_OPENGL_API)) {
      *why += "[" + platform + ": no desktop-GL config] ";
      return false;
    }
    EGLContext context = create_context_(display, config, EGL_NO_CONTEXT, nullptr);
    if (context == EGL_NO_CONTEXT) {
      *why += "[" + platform + ": eglCreateContext failed] ";
      return false;
    }
    if (!make_current_(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
      *why += "[" + platform + ": surfaceless eglMakeCurrent failed] ";
      destroy_context_(display, context);
      return false;
    }
    display_ = display;
    context_ = context;
    description_ = "egl (" + platform + "): " + RendererString(reinterpret_cast<GlGetStringFn>(get_proc_("glGetString")));
    return true;
  }

  bool TryPlatform(EGLenum platform, const std::string& label, std::string* why) {
    return Start(get_platform_display_(platform, EGL_DEFAULT_DISPLAY, nullptr), label, why);
  }

  bool TryDevices(bool hardware_only, std::string* why) {
    if (!query_devices_) return false;
    EGLDeviceEXT devices[16];
    EGLint n = 0;
    if (!query_devices_(16, devices, &n)) return false;
    for (EGLint i = 0; i < n; ++i) {
      const char* ext = query_device_string_ ? query_device_string_(devices[i], EGL_EXTENSIONS) : nullptr;
      const bool software = ext && std::string(ext).find("EGL_MESA_device_software") != std::string::npos;
      if (hardware_only && software) continue;
      if (Start(get_platform_display_(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr), "device " + std::to_string(i), why)) {
        return true;
      }
    }
    return false;
  }

  void* lib_;
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  std::string description_;
  PFNEGLGETPROCADDRESSPROC get_proc_ = nullptr;
  PFNEGLINITIALIZEPROC initialize_ = nullptr;
  PFNEGLCHOOSECONFIGPROC choose_config_ = nullptr;
  PFNEGLBINDAPIPROC bind_api_ = nullptr;
  PFNEGLCREATECONTEXTPROC create_context_ = nullptr;
  PFNEGLDESTROYCONTEXTPROC destroy_context_ = nullptr;
  PFNEGLMAKECURRENTPROC make_current_ = nullptr;
  PFNEGLQUERYSTRINGPROC query_string_ = nullptr;
  PFNEGLGETERRORPROC get_error_ = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC get_platform_display_ = nullptr;
  PFNEGLQUERYDEVICESEXTPROC query_devices_ = nullptr;
  PFNEGLQUERYDEVICESTRINGEXTPROC query_device_string_ = nullptr;
};

// --------------------------------------------------------------------------------------- OSMesa
class OsmesaContext final : public GlContext {
 public:
  using Handle = void*;
  ~OsmesaContext() override {
    if (context_ && destroy_) destroy_(context_);
  }

  static std::unique_ptr<OsmesaContext> Open(int width, int height, std::string* why) {
    void* lib = dlopen("libOSMesa.so.8", RTLD_NOW | RTLD_GLOBAL);
    if (!lib) lib = dlopen("libOSMesa.so.6", RTLD_NOW | RTLD_GLOBAL);
    if (!lib) {
      *why = std::string("libOSMesa not loadable: ") + dlerror();
      return nullptr;
    }
    auto ctx = std::unique_ptr<OsmesaContext>(new OsmesaContext());
    ctx->create_ = reinterpret_cast<CreateFn>(dlsym(lib, "OSMesaCreateContextExt"));
    ctx->make_current_ = reinterpret_cast<MakeCurrentFn>(dlsym(lib, "OSMesaMakeCurrent"));
    ctx->destroy_ = reinterpret_cast<DestroyFn>(dlsym(lib, "OSMesaDestroyContext"));
    auto get_string = reinterpret_cast<GlGetStringFn>(dlsym(lib, "glGetString"));
    if (!ctx->create_ || !ctx->make_current_ || !ctx->destroy_) {
      *why = "libOSMesa lacks OSMesaCreateContextExt/OSMesaMakeCurrent";
      return nullptr;
    }
    constexpr unsigned kOsmesaRgba = 0x1908, kUnsignedByte = 0x1401;
    ctx->kind_ = kUnsignedByte;
    ctx->context_ = ctx->create_(kOsmesaRgba, 24, 8, 0, nullptr);
    ctx->width_ = width;
    ctx->height_ = height;
    ctx->buffer_.assign(size_t(width) * height * 4, 0);
    if (!ctx->context_ || !ctx->MakeCurrent()) {
      *why = "OSMesa context creation failed";
      return nullptr;
    }
    ctx->description_ = "osmesa: " + RendererString(get_string);
    return ctx;
  }

  bool MakeCurrent() override { return make_current_(context_, buffer_.data(), kind_, width_, height_) != 0; }
  GlBackend backend() const override { return GlBackend::kOsmesa; }
  const std::string& description() const override { return description_; }

 private:
  using CreateFn = Handle (*)(unsigned, int, int, int, Handle);
  using MakeCurrentFn = unsigned char (*)(Handle, void*, unsigned, int, int);
  using DestroyFn = void (*)(Handle);
  OsmesaContext() = default;
  CreateFn create_ = nullptr;
  MakeCurrentFn make_current_ = nullptr;
  DestroyFn destroy_ = nullptr;
  Handle context_ = nullptr;
  unsigned kind_ = 0;
  int width_ = 0, height_ = 0;
  std::vector<unsigned char> buffer_;
  std::string description_;
};

}  // namespace

std::unique_ptr<GlContext> CreateGlContext(GlBackend requested, int width, int height) {
  if (requested == GlBackend::kNone) return nullptr;
  std::lock_guard<std::mutex> lock(CommitMutex());
  GlBackend& committed = CommittedBackend();
  std::string egl_why, osmesa_why;
  const bool want_egl = requested == GlBackend::kEgl || requested == GlBackend::kAuto;
  const bool want_osmesa = requested == GlBackend::kOsmesa || requested == GlBackend::kAuto;
  if (want_egl && committed != GlBackend::kOsmesa) {
    if (auto ctx = EglContext::Open(&egl_why)) {
      committed = GlBackend::kEgl;
      return ctx;
    }
  } else if (want_egl) {
    egl_why = "this process already uses OSMesa (one GL library per process)";
  }
  if (want_osmesa && committed != GlBackend::kEgl) {
    if (auto ctx = OsmesaContext::Open(width, height, &osmesa_why)) {
      committed = GlBackend::kOsmesa;
      return ctx;
    }
  } else if (want_osmesa) {
    osmesa_why = "this process already uses EGL (one GL library per process)";
  }
  std::string msg = "cannot open a GL context for backend '" + std::string(GlBackendName(requested)) + "':";
  if (want_egl) msg += " egl: " + egl_why;
  if (want_osmesa) msg += " osmesa: " + osmesa_why;
  throw std::runtime_error(msg);
}

}  // namespace hitf::sim::internal
