// The identity backends' constructors, for the factory table in identity.cc.
#pragma once

#include <memory>

#include "identity/identity.h"

namespace hitf::identity::internal {

/// The project's detector and embedder (assets/models/identity, or setup.models_dir).
std::unique_ptr<Identifier> MakeEmbeddedIdentifier(const IdentitySetup& setup);
/// YuNet + SFace from the user's files (setup.sface).
std::unique_ptr<Identifier> MakeSfaceIdentifier(const IdentitySetup& setup);
/// The seated user, from setup.truth.
std::unique_ptr<Identifier> MakeOracleIdentifier(const IdentitySetup& setup);

}  // namespace hitf::identity::internal
