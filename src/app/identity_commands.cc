// hitf face-dataset | identity-eval | enroll
#include <iostream>
#include <limits>

#include "app/internal/args.h"
#include "app/internal/plots.h"
#include "app/internal/commands.h"
#include "app/internal/identity_args.h"
#include "app/internal/study_args.h"
#include "harness/users.h"
#include "harness/faces.h"
#include "harness/studies/perception_study.h"
#include "harness/studies/identity_study.h"

namespace hitf::app {

int FaceDatasetCommand(int argc, char** argv, int first) {
  const std::vector<OptionSpec> specs = {
      {"identities", "N", "synthetic training identities (the train split, never dev or test)", "300"},
      {"frames", "N", "frames per identity", "30"},
      {"seed", "N", "the dataset's seed (conditions, lighting, jitter)", "7"},
      {"out", "DIR", "the dataset folder (created, or replaced whole if it holds an earlier dataset.json)", ""},
  };
  return RunCommand(specs, argc, argv, first, 0, {"hitf face-dataset --out DIR [--identities N] [--frames N] [--seed N]",
      "Renders the face camera on synthetic train identities under varied head pose, expression,\n"
      "glasses, occluders (a raised hand or cup) and light, with the seat sometimes empty, and\n"
      "writes the embedded detector's inputs with their true face boxes and the embedder's crops\n"
      "with their identities (for tools/train_identity)."},
      [&](const Args& args) -> int {
    harness::FaceDatasetOptions o;
    o.identities = int(args.Integer("identities", 2, 100000));
    o.frames_per_identity = int(args.Integer("frames", 1, 10000));
    o.seed = uint64_t(args.Integer("seed", 0, std::numeric_limits<long long>::max()));
    o.out = args.Require("out");
    const auto meta = harness::WriteFaceDataset(o, Progress("hitf face-dataset"));
    std::cout << "wrote " << meta["frames"] << " frames and " << meta["crops"] << " crops of " << meta["identities"] << " identities to "
              << o.out.string() << "\n";
    return 0;
  });
}

int IdentityEvalCommand(int argc, char** argv, int first) {
  std::vector<OptionSpec> specs = {
      {"users", "DIR", "user profiles whose faces to enroll and probe (a folder, with dev/ and test/ inside, or one file)", ""},
      {"synthetic", "SPLIT[:N]", "instead: N synthetic identities of a split (dev or test; N default 60)", ""},
      {"frames", "N", "probe frames per person and lighting", "40"},
      {"enroll-frames", "N", "enrollment frames per enrolled person", "10"},
      {"lighting", "LIST", "lighting presets to probe under", "bright,dim"},
      {"seed", "N", "the probes' seed", "5000011"},
      {"out", "DIR", "the study folder: eval.json, summary.md, roc.csv, roc.png", ""},
      {"json", "", "print eval.json instead of the table", ""},
  };
  for (auto& s : IdentityOptionSpecs()) specs.push_back(std::move(s));
  return RunCommand(specs, argc, argv, first, 0, {"hitf identity-eval (--users DIR | --synthetic SPLIT[:N]) --out DIR [--frames N] [--lighting bright,dim] [--json]",
      "The identity study. Enrolls a gallery (five in eight people; the rest, some of them look-alikes\n"
      "of gallery members, are impostors), then probes everyone with fresh frames (head pose, expression,\n"
      "glasses, occluders) through the vote, and reports FAR and FRR per frame and per vote window, the\n"
      "frames from a change of user to the vote confirming the new one (median, p95), the verification\n"
      "ROC (roc.csv, roc.png) and the time per frame."},
      [&](const Args& args) -> int {
    const IdentityArgs id = IdentityArgsFrom(args);
    harness::IdentityEvalOptions o;
    if (args.Get("users") && args.Get("synthetic")) {
      throw UsageError("give --users or --synthetic, not both");
    }
    if (auto dir = args.Get("users")) {
      o.subjects = harness::FaceSubjectsOf(harness::LoadUsers(*dir));
    } else if (auto syn = args.Get("synthetic")) {
      const auto colon = syn->find(':');
      const std::string split = syn->substr(0, colon);
      int count = 60;
      if (colon != std::string::npos) {
        try {
          size_t used = 0;
          count = std::stoi(syn->substr(colon + 1), &used);
          if (used != syn->size() - colon - 1) throw std::invalid_argument("trailing");
        } catch (const std::exception&) {
          throw UsageError("--synthetic must be SPLIT or SPLIT:N, not '" + *syn + "'");
        }
      }
      if (split != "dev" && split != "test") throw UsageError("--synthetic: the split must be dev or test (train identities are for training)");
      if (count < 3 || count > 10000) throw UsageError("--synthetic: N must be between 3 and 10000");
      o.subjects = harness::SyntheticIdentities(split, count);
    } else {
      throw UsageError("give --users DIR or --synthetic SPLIT[:N]");
    }
    o.frames = int(args.Integer("frames", 1, 100000));
    o.enroll_frames = int(args.Integer("enroll-frames", 1, 1000));
    o.lighting = args.List("lighting");
    o.seed = uint64_t(args.Integer("seed", 0, std::numeric_limits<long long>::max()));
    o.identity = id.backend;
    o.setup = id.setup;
    o.out = args.Require("out");
    const auto eval = harness::EvaluateIdentity(o, Progress("hitf identity-eval"));
    DrawPlots("identity", o.out, o.out);
    if (args.Flag("json")) std::cout << JsonText(eval, 2) << "\n";
    else std::cout << harness::IdentityEvalMarkdown(eval);
    return 0;
  });
}

int EnrollCommand(int argc, char** argv, int first) {
  std::vector<OptionSpec> specs = {
      {"db", "FILE", "the per-user store (created if absent)", ""},
      {"user", "ID", "the user id", ""},
      {"profile", "FILE", "the person's profile: their face, and their consent (\"consent\": {\"biometric\": true|false})", ""},
      {"frames", "N", "enrollment frames (one template per frame whose face is found)", "10"},
      {"seed", "N", "the enrollment frames' seed", "1"},
      {"json", "", "print the result as JSON", ""},
  };
  for (auto& s : IdentityOptionSpecs()) specs.push_back(std::move(s));
  return RunCommand(specs, argc, argv, first, 0, {"hitf enroll --db DB --user USER --profile FILE [--frames N] [--identity NAME]",
      "Enrolls a person's face: renders N frames of them at the face camera, embeds each with the\n"
      "identity backend and stores the templates in the store's Templates table, only if the profile\n"
      "gives biometric consent (the database refuses templates without it). Without consent nothing\n"
      "is stored, earlier templates of the user are deleted, and the exit status is 3.\n"
      "`hitf db forget USER` removes the user with every template."},
      [&](const Args& args) -> int {
    const IdentityArgs id = IdentityArgsFrom(args);
    if (identity::IdentityNeedsGroundTruth(id.backend)) throw UsageError("the oracle identity needs no templates; enroll with embedded or sface");
    harness::EnrollOptions o;
    o.db = args.Require("db");
    o.user = args.Require("user");
    o.profile = args.Require("profile");
    o.frames = int(args.Integer("frames", 1, 1000));
    o.seed = uint64_t(args.Integer("seed", 0, std::numeric_limits<long long>::max()));
    o.identity = id.backend;
    o.setup = id.setup;
    const auto r = harness::Enroll(o);
    const nlohmann::json out = {{"user", r.user}, {"model", r.model}, {"consent_biometric", r.consent_biometric},
                                {"consent_stated", r.consent_stated}, {"frames", r.frames},
                                {"faces_found", r.faces_found}, {"templates_stored", r.templates_stored}, {"templates_total", r.templates_total}};
    if (args.Flag("json")) std::cout << JsonText(out, 2) << "\n";
    else if (!r.consent_biometric) std::cout << "'" << r.user << "' has not consented to biometric templates: nothing stored\n";
    else std::cout << "enrolled '" << r.user << "': " << r.templates_stored << " templates (" << r.faces_found << " faces in " << r.frames << " frames)\n";
    if (!r.consent_biometric) {
      std::cerr << "hitf enroll: '" << r.user << "' has not consented to biometric templates (" << o.profile.string() << ": consent.biometric "
                << (r.consent_stated ? "is false" : "is not stated, and consent is opt-in") << ")\n";
      return 3;
    }
    return r.templates_stored > 0 ? 0 : 1;
  });
}

}  // namespace hitf::app
