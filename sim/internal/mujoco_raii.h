// RAII owners for every MuJoCo C object the project creates. This is the only place that calls
// mj_delete*/mjv_free*/mjr_free*.
#pragma once

#include <memory>

#include <mujoco/mujoco.h>

namespace hitf::sim::internal {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

/// An mjvScene allocated for a model; freed on destruction.
class VisScene {
 public:
  VisScene(const mjModel* m, int maxgeom) {
    mjv_defaultScene(&scene_);
    mjv_makeScene(m, &scene_, maxgeom);
  }
  ~VisScene() { mjv_freeScene(&scene_); }
  VisScene(const VisScene&) = delete;
  VisScene& operator=(const VisScene&) = delete;
  mjvScene* get() { return &scene_; }

 private:
  mjvScene scene_;
};

/// An mjrContext for a model; needs a current GL context for its whole lifetime.
class RenderContext {
 public:
  explicit RenderContext(const mjModel* m) {
    mjr_defaultContext(&context_);
    mjr_makeContext(m, &context_, mjFONTSCALE_100);
  }
  ~RenderContext() { mjr_freeContext(&context_); }
  RenderContext(const RenderContext&) = delete;
  RenderContext& operator=(const RenderContext&) = delete;
  mjrContext* get() { return &context_; }

 private:
  mjrContext context_;
};

/// A virtual file system holding in-memory files; freed on destruction.
class Vfs {
 public:
  Vfs() : vfs_(std::make_unique<mjVFS>()) { mj_defaultVFS(vfs_.get()); }
  ~Vfs() { mj_deleteVFS(vfs_.get()); }
  Vfs(const Vfs&) = delete;
  Vfs& operator=(const Vfs&) = delete;
  mjVFS* get() { return vfs_.get(); }

 private:
  std::unique_ptr<mjVFS> vfs_;  // large (file name table): kept on the heap
};

}  // namespace hitf::sim::internal
