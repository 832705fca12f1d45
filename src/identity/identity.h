// hitf_identity: who sits at the desk. An Identifier names the active user from what the system
// can observe. Backends: oracle (the user the episode script seats, for isolating a policy from
// face recognition). A face-based backend drops in behind the same interface.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sim/sim.h"

namespace hitf::identity {

/// What an identifier may use: the world and a renderer (for the face camera), and, for the
/// oracle only, the ground truth of who is seated.
struct IdentityInput {
  const sim::World* world = nullptr;
  sim::Renderer* renderer = nullptr;
  std::optional<std::string> seated_user;  // ground truth; real backends must not read it
};

/// An identity backend: the confirmed active user, or std::nullopt when nobody is confirmed.
class Identifier {
 public:
  virtual ~Identifier() = default;
  virtual std::string_view name() const = 0;
  virtual std::optional<std::string> ActiveUser(const IdentityInput& input) = 0;
};

/// Backend names, default first.
std::vector<std::string> IdentifierBackendNames();
/// Builds a backend by name; InputError naming the valid ones otherwise.
std::unique_ptr<Identifier> MakeIdentifier(std::string_view name);

}  // namespace hitf::identity
