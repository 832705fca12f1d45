// The oracle identifier: the seated user from the script.
#include "identity/identity.h"

namespace hitf::identity {
namespace {

class OracleIdentifier : public Identifier {
 public:
  std::string_view name() const override { return "oracle"; }
  std::optional<std::string> ActiveUser(const IdentityInput& input) override { return input.seated_user; }
};

struct Backend {
  const char* name;
  std::unique_ptr<Identifier> (*make)();
};
constexpr Backend kBackends[] = {
    {"oracle", [] { return std::unique_ptr<Identifier>(std::make_unique<OracleIdentifier>()); }},
};

}  // namespace

std::vector<std::string> IdentifierBackendNames() {
  std::vector<std::string> names;
  for (const auto& b : kBackends) names.push_back(b.name);
  return names;
}

std::unique_ptr<Identifier> MakeIdentifier(std::string_view name) {
  for (const auto& b : kBackends) {
    if (name == b.name) return b.make();
  }
  throw InputError("--identity", "", "unknown identity backend '" + std::string(name) + "' (valid: " + JoinNames(IdentifierBackendNames()) + ")");
}

}  // namespace hitf::identity
