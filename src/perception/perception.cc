// The perception factory table (default first).
#include "perception/perception.h"

#include "common/common.h"
#include "common/factory_table.h"
#include "perception/internal/backends.h"

namespace hitf::perception {
namespace {

struct Backend {
  const char* name;
  std::unique_ptr<Perception> (*make)(const PerceptionSetup&);
  bool needs_ground_truth;  // PerceptionSetup::truth must be given
};
constexpr Backend kBackends[] = {
    {"embedded", internal::MakeEmbeddedPerception, false},
    {"onnx", internal::MakeOnnxPerception, false},
    {"oracle", internal::MakeOraclePerception, true},
};

const Backend& BackendNamed(std::string_view name) { return FindBackend(kBackends, name, "--perception", "perception"); }

}  // namespace

std::vector<std::string> PerceptionBackendNames() { return BackendNamesOf(kBackends); }

std::string DefaultPerceptionBackend() { return kBackends[0].name; }

std::unique_ptr<Perception> MakePerception(std::string_view name, const PerceptionSetup& setup) { return BackendNamed(name).make(setup); }

bool PerceptionNeedsGroundTruth(std::string_view name) { return BackendNamed(name).needs_ground_truth; }

}  // namespace hitf::perception
