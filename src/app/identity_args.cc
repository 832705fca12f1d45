#include "app/internal/identity_args.h"

namespace hitf::app {

std::vector<OptionSpec> IdentityOptionSpecs() {
  return {
      {"identity", "NAME", "identity backend: embedded (the project's face detector and embedder), sface (your YuNet + SFace files) or oracle (the seated user)", "embedded"},
      {"identity-models", "DIR", "embedded: a model folder from tools/train_identity (default: assets/models/identity)", ""},
      {"yunet", "FILE", "sface: a YuNet face detector ONNX (face_detection_yunet_2022mar.onnx)", ""},
      {"sface", "FILE", "sface: an SFace recognizer ONNX (face_recognition_sface_2021dec.onnx)", ""},
      {"identity-metric", "NAME", "cosine | euclidean | euclidean_l2 (default: the backend's; the paper's tau = 10.734 is euclidean)", ""},
      {"identity-threshold", "X", "the match threshold for the metric (default: the backend's: embedded's from its manifest, sface 0.363 cosine)", ""},
      {"identity-best-of", "K", "a user's match score: the mean of their K most similar templates (default: the backend's)", ""},
      {"vote-window", "W", "frames in the vote's window", "10"},
      {"vote-threshold", "T", "votes a user needs in the window to be confirmed", "7"},
      {"vote-floor", "X", "the mean match confidence (0..1) those votes need", "0.1"},
  };
}

IdentityArgs IdentityArgsFrom(const Args& args) {
  IdentityArgs a;
  a.backend = args.Require("identity");
  if (auto v = args.Get("identity-models")) {
    if (a.backend != "embedded") throw UsageError("--identity-models is for --identity embedded");
    a.setup.models_dir = *v;
  }
  const std::pair<const char*, std::filesystem::path*> files[] = {{"yunet", &a.setup.sface.detector}, {"sface", &a.setup.sface.recognizer}};
  for (const auto& [name, path] : files) {
    if (auto v = args.Get(name)) {
      if (a.backend != "sface") throw UsageError(std::string("--") + name + " is for --identity sface");
      *path = *v;
    }
  }
  const bool metric = args.Get("identity-metric").has_value(), threshold = args.Get("identity-threshold").has_value();
  if (metric != threshold) throw UsageError("--identity-metric and --identity-threshold go together");
  if (metric) {
    a.setup.match = identity::MatchOptions{identity::ParseMetric(args.Require("identity-metric")), args.Number("identity-threshold", -1, 1e6)};
  }
  if (args.Get("identity-best-of")) a.setup.best_of = int(args.Integer("identity-best-of", 1, 1000));
  a.setup.vote.window = int(args.Integer("vote-window", 1, 1000));
  a.setup.vote.threshold = int(args.Integer("vote-threshold", 1, 1000));
  if (a.setup.vote.threshold > a.setup.vote.window) throw UsageError("--vote-threshold must be at most --vote-window");
  a.setup.vote.min_mean_confidence = args.Number("vote-floor", 0, 1);
  return a;
}

}  // namespace hitf::app
