// The perception factory table (default first).
#include "perception/perception.h"

#include "common/common.h"
#include "perception/internal/backends.h"

namespace hitf::perception {
namespace {

struct Backend {
  const char* name;
  std::unique_ptr<Perception> (*make)(const PerceptionSetup&);
};
constexpr Backend kBackends[] = {
    {"embedded", internal::MakeEmbeddedPerception},
    {"onnx", internal::MakeOnnxPerception},
    {"oracle", internal::MakeOraclePerception},
};

}  // namespace

std::vector<std::string> PerceptionBackendNames() {
  std::vector<std::string> names;
  for (const auto& b : kBackends) names.push_back(b.name);
  return names;
}

std::string DefaultPerceptionBackend() { return kBackends[0].name; }

std::unique_ptr<Perception> MakePerception(std::string_view name, const PerceptionSetup& setup) {
  for (const auto& b : kBackends) {
    if (name == b.name) return b.make(setup);
  }
  throw InputError("--perception", "", "unknown perception backend '" + std::string(name) + "' (valid: " + JoinNames(PerceptionBackendNames()) + ")");
}

}  // namespace hitf::perception
