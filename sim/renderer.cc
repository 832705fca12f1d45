#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include <mujoco/mujoco.h>

#include "sim/internal/gl_context.h"
#include "common/enum_table.h"
#include "sim/internal/world_state.h"

namespace hitf::sim {

namespace {
constexpr auto kGlBackendNames = MakeEnumTable<GlBackend>(
    {{GlBackend::kAuto, "auto"}, {GlBackend::kEgl, "egl"}, {GlBackend::kOsmesa, "osmesa"}, {GlBackend::kNone, "none"}});
}  // namespace

GlBackend ParseGlBackend(std::string_view name) { return kGlBackendNames.Parse(name, "--gl", "", "GL backend"); }

std::string_view GlBackendName(GlBackend backend) { return kGlBackendNames.Name(backend); }

GlBackend GlBackendFromEnvironment(GlBackend fallback) {
  const char* env = std::getenv("HITF_GL");
  if (!env || !*env) return fallback;
  try {
    return ParseGlBackend(env);
  } catch (const InputError&) {
    throw InputError("HITF_GL", "", "unknown GL backend '" + std::string(env) + "' (valid: " + kGlBackendNames.ValidNames() + ")");
  }
}


namespace {

// MuJoCo 2.2's depth buffer is non-linear in [0, 1]: depth = near / (1 - d (1 - near / far));
// rows come bottom-up; 1.0 (nothing hit) becomes 0
void LinearizeDepth(const std::vector<float>& buffer, const CameraIntrinsics& k, cv::Mat* out) {
  const int w = k.width, h = k.height;
  const double scale = 1.0 - k.znear_m / k.zfar_m;
  out->create(h, w, CV_32FC1);
  for (int r = 0; r < h; ++r) {
    const float* src = buffer.data() + size_t(h - 1 - r) * w;
    float* dst = out->ptr<float>(r);
    for (int c = 0; c < w; ++c) dst[c] = src[c] >= 1.0f ? 0.0f : float(k.znear_m / (1.0 - src[c] * scale));
  }
}

// each pixel's colour encodes (index into scn.geoms) + 1; map it to the World's label
void DecodeLabels(const World& world, const mjvScene& scn, const std::vector<unsigned char>& buffer, int w, int h,
                  cv::Mat* out) {
  std::vector<int> segid_to_label(scn.ngeom + 1, 0);
  for (int i = 0; i < scn.ngeom; ++i) {
    const mjvGeom& g = scn.geoms[i];
    if (g.objtype == mjOBJ_GEOM && g.segid >= 0 && g.segid < scn.ngeom) {
      segid_to_label[g.segid + 1] = world.LabelOfGeom(g.objid);
    }
  }
  out->create(h, w, CV_32SC1);
  for (int r = 0; r < h; ++r) {
    const unsigned char* src = buffer.data() + size_t(h - 1 - r) * w * 3;
    int* dst = out->ptr<int>(r);
    for (int c = 0; c < w; ++c) {
      const int id = src[3 * c] | (src[3 * c + 1] << 8) | (src[3 * c + 2] << 16);
      dst[c] = id < int(segid_to_label.size()) ? segid_to_label[id] : 0;
    }
  }
}

}  // namespace

struct Renderer::State {
  GlBackend backend = GlBackend::kNone;
  std::string description;
  const mjModel* model = nullptr;  // the World model this renderer is bound to
  GlBackend requested = GlBackend::kAuto;  // what Create was asked for (Rebind falls back to it)
  std::unique_ptr<internal::GlContext> gl;
  int gl_width = 0, gl_height = 0;  // the offscreen size the GL context was made for
  std::unique_ptr<internal::VisScene> scene;
  std::unique_ptr<internal::RenderContext> context;
  mjvOption option;
  mjvCamera camera;
  uint64_t face_revision = ~0ull;
  std::vector<unsigned char> rgb_buffer;
  std::vector<float> depth_buffer;
};

Renderer::Renderer(std::unique_ptr<State> state) : state_(std::move(state)) {}
Renderer::~Renderer() {
  // MuJoCo's GL objects must be freed with the context current
  if (state_->gl) state_->gl->MakeCurrent();
  state_->context.reset();
  state_->scene.reset();
}

std::unique_ptr<Renderer> Renderer::Create(const World& world, GlBackend requested) {
  const mjModel* m = world.state_->model.get();
  auto st = std::make_unique<State>();
  st->model = m;
  mjv_defaultOption(&st->option);
  mjv_defaultCamera(&st->camera);
  st->camera.type = mjCAMERA_FIXED;
  if (requested != GlBackend::kNone) {
    try {
      st->gl = internal::CreateGlContext(requested, m->vis.global.offwidth, m->vis.global.offheight);
      st->gl_width = m->vis.global.offwidth, st->gl_height = m->vis.global.offheight;
    } catch (const std::runtime_error& e) {
      if (requested != GlBackend::kAuto) throw;
      st->description = std::string("none (no GL context: ") + e.what() + ")";
    }
  }
  st->requested = requested;
  if (st->gl) {
    st->backend = st->gl->backend();
    st->description = st->gl->description();
    BindModel(*st, m);
  } else if (st->description.empty()) {
    st->description = "none (physics only)";
  }
  return std::unique_ptr<Renderer>(new Renderer(std::move(st)));
}

std::unique_ptr<Renderer> Renderer::Rebind(std::unique_ptr<Renderer> previous, const World& world) {
  const mjModel* m = world.state_->model.get();
  State& st = *previous->state_;
  if (!st.gl || st.gl_width != m->vis.global.offwidth || st.gl_height != m->vis.global.offheight) {
    const GlBackend requested = st.requested;
    previous.reset();  // its GL context goes before the new one starts
    return Create(world, requested);
  }
  if (!st.gl->MakeCurrent()) throw std::runtime_error("cannot make the GL context current");
  st.context.reset();
  st.scene.reset();
  st.model = m;
  st.face_revision = ~0ull;
  BindModel(st, m);
  return previous;
}

void Renderer::BindModel(State& st, const mjModel* m) {
  st.scene = std::make_unique<internal::VisScene>(m, 2000);
  st.context = std::make_unique<internal::RenderContext>(m);
  mjr_setBuffer(mjFB_OFFSCREEN, st.context->get());
  if (st.context->get()->currentBuffer != mjFB_OFFSCREEN) {
    throw std::runtime_error("the GL context has no offscreen framebuffer");
  }
}

GlBackend Renderer::backend() const { return state_->backend; }
const std::string& Renderer::description() const { return state_->description; }

Frame Renderer::Render(const World& world, std::string_view camera_name, const RenderRequest& request) {
  const World::State& ws = *world.state_;
  if (ws.model.get() != state_->model) throw std::logic_error("Renderer used with a World it was not created for");
  Frame frame;
  frame.camera = world.Camera(camera_name);
  frame.sim_time_s = ws.data->time;
  if (!state_->gl || !(request.rgb || request.depth || request.segmentation)) return frame;

  State& st = *state_;
  if (!st.gl->MakeCurrent()) throw std::runtime_error("cannot make the GL context current");
  const mjModel* m = st.model;
  mjrContext* con = st.context->get();
  mjvScene* scn = st.scene->get();
  if (st.face_revision != world.face_texture_revision()) {
    mjr_uploadTexture(m, con, ws.ids.face_texture);
    st.face_revision = world.face_texture_revision();
  }
  st.camera.fixedcamid = ws.ids.cameras.at(frame.camera.name);
  // mjv_updateScene only reads mjData here (no perturbation, no profiler figures)
  mjv_updateScene(m, const_cast<mjData*>(ws.data.get()), &st.option, nullptr, &st.camera, mjCAT_ALL, scn);

  // lighting preset: scene lights scaled and tinted, the headlight set
  const LightingPreset& lp = ws.lighting;
  for (int i = 0; i < scn->nlight; ++i) {
    mjvLight& l = scn->lights[i];
    for (int c = 0; c < 3; ++c) {
      if (l.headlight) {
        l.ambient[c] = float(lp.headlight_ambient);
        l.diffuse[c] = float(lp.headlight_diffuse) * lp.tint[c];
        l.specular[c] = float(0.3 * lp.headlight_diffuse);
      } else {
        l.ambient[c] *= float(lp.light_scale) * lp.tint[c];
        l.diffuse[c] *= float(lp.light_scale) * lp.tint[c];
        l.specular[c] *= float(lp.light_scale);
      }
    }
  }

  const int w = frame.camera.intrinsics.width, h = frame.camera.intrinsics.height;
  const mjrRect viewport{0, 0, w, h};
  st.rgb_buffer.resize(size_t(w) * h * 3);
  st.depth_buffer.resize(size_t(w) * h);

  // Pass 1, segmentation mode (flat id colours, every geom opaque): labels and depth. Depth comes
  // from this pass so that transparent geoms (glass), which MuJoCo draws without depth writes,
  // still have their surface in the depth image.
  if (request.segmentation || request.depth) {
    scn->flags[mjRND_SEGMENT] = 1;
    scn->flags[mjRND_IDCOLOR] = 1;
    mjr_render(viewport, scn, con);
    scn->flags[mjRND_SEGMENT] = 0;
    scn->flags[mjRND_IDCOLOR] = 0;
    mjr_readPixels(request.segmentation ? st.rgb_buffer.data() : nullptr,
                   request.depth ? st.depth_buffer.data() : nullptr, viewport, con);
    if (request.segmentation) DecodeLabels(world, *scn, st.rgb_buffer, w, h, &frame.labels);
    if (request.depth) {
      LinearizeDepth(st.depth_buffer, frame.camera.intrinsics, &frame.depth_m);
    }
  }
  // Pass 2, normal shading: colour
  if (request.rgb) {
    mjr_render(viewport, scn, con);
    mjr_readPixels(st.rgb_buffer.data(), nullptr, viewport, con);
    frame.rgb.create(h, w, CV_8UC3);
    for (int r = 0; r < h; ++r) {  // GL rows are bottom-up
      std::memcpy(frame.rgb.ptr(r), st.rgb_buffer.data() + size_t(h - 1 - r) * w * 3, size_t(w) * 3);
    }
  }
  return frame;
}

}  // namespace hitf::sim
