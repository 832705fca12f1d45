// The oracle identifier: the seated user, as its truth callback says (the harness hands it in). It
// needs no face and no templates, and answers at once, without the vote's delay.
#include "identity/internal/backends.h"

namespace hitf::identity::internal {
namespace {

class OracleIdentifier : public Identifier {
 public:
  explicit OracleIdentifier(const IdentitySetup& setup) : Identifier({}, setup), truth_(setup.truth) {
    if (!truth_) throw std::invalid_argument("the oracle identifier needs its truth (IdentitySetup::truth)");
  }
  std::string_view name() const override { return "oracle"; }
  std::string model_id() const override { return "oracle"; }
  size_t embedding_size() const override { return 0; }
  std::optional<FaceEmbedding> Embed(const FaceFrame&) override { return std::nullopt; }
  FrameIdentity Identify(const FaceFrame&) override {
    FrameIdentity out;
    out.user = truth_();
    out.face_found = out.user.has_value();
    out.nearest_user = out.user.value_or("");
    out.confidence = out.user ? 1.0 : 0.0;
    return out;
  }
  std::optional<std::string> Observe(const FaceFrame& frame) override {
    last_ = Identify(frame);
    return active_ = last_.user;
  }

 private:
  std::function<std::optional<std::string>()> truth_;
};

}  // namespace

std::unique_ptr<Identifier> MakeOracleIdentifier(const IdentitySetup& setup) { return std::make_unique<OracleIdentifier>(setup); }

}  // namespace hitf::identity::internal
