// Identity end to end: synthetic identities, enrollment with and without consent, forgetting, the
// face-camera dataset, the shipped embedded identifier telling people apart, and the study.
#include <unistd.h>

#include <fstream>
#include <set>

#include <gtest/gtest.h>

#include "harness/faces.h"
#include "harness/studies/perception_study.h"
#include "harness/studies/identity_study.h"
#include "memory/memory.h"
#include "tests/harness/run_command.h"

#include "tests/test_files.h"

namespace hitf::harness {
namespace {

namespace fs = std::filesystem;

// a profile file for one person, with or without biometric consent
fs::path WriteProfile(const fs::path& dir, const std::string& id, uint64_t face_seed, bool biometric) {
  const fs::path path = dir / (id + ".json");
  std::ofstream(path) << R"({"user_id": ")" << id << R"(", "face": {"seed": )" << face_seed
                      << R"(, "hair": "long", "glasses": true}, "consent": {"biometric": )" << (biometric ? "true" : "false")
                      << R"(}, "rules": [{"when": {}, "region": "E"}]})";
  return path;
}

TEST(SyntheticIdentities, AreDeterministicDistinctAndSplitApart) {
  const auto dev = SyntheticIdentities("dev", 40), again = SyntheticIdentities("dev", 40), test = SyntheticIdentities("test", 40);
  ASSERT_EQ(dev.size(), 40u);
  std::set<uint64_t> seeds;
  for (size_t i = 0; i < dev.size(); ++i) {
    EXPECT_EQ(dev[i].face.seed, again[i].face.seed);
    seeds.insert(dev[i].face.seed);
    seeds.insert(test[i].face.seed);
    if (i % 4 == 3) {
      // a look-alike: the same skin, hair and glasses as the one before, its own features
      EXPECT_EQ(dev[i].looks_like, dev[i - 1].user_id);
      EXPECT_EQ(dev[i].face.skin, dev[i - 1].face.skin);
      EXPECT_EQ(dev[i].face.hair, dev[i - 1].face.hair);
      EXPECT_EQ(dev[i].face.glasses, dev[i - 1].face.glasses);
      EXPECT_NE(dev[i].face.seed, dev[i - 1].face.seed);
    }
  }
  EXPECT_EQ(seeds.size(), 80u) << "dev and test identities never share a face";
  EXPECT_THROW(SyntheticIdentities("holdout", 3), InputError);
}

TEST(Enroll, StoresTemplatesOnlyWithConsentAndForgetRemovesThem) {
  const fs::path dir = testing_files::TestTempDir("identity_study");
  EnrollOptions o;
  o.db = dir / "beta.db";
  o.frames = 4;
  o.user = "ines";
  o.profile = WriteProfile(dir, "ines", 41, false);
  const EnrollResult refused = Enroll(o);
  EXPECT_FALSE(refused.consent_biometric);
  EXPECT_EQ(refused.templates_stored, 0);
  {
    auto store = memory::Store::Open(o.db);
    EXPECT_TRUE(store.Templates("ines").empty()) << "a template was stored without consent";
    EXPECT_EQ(store.Stats().templates, 0);
    ASSERT_TRUE(store.FindUser("ines").has_value());
    EXPECT_FALSE(store.FindUser("ines")->consent_biometric);
  }
  o.profile = WriteProfile(dir, "ines", 41, true);
  const EnrollResult enrolled = Enroll(o);
  EXPECT_TRUE(enrolled.consent_biometric);
  EXPECT_GT(enrolled.templates_stored, 0);
  EXPECT_EQ(enrolled.templates_stored, enrolled.faces_found);
  {
    auto store = memory::Store::Open(o.db);
    const auto templates = store.Templates("ines");
    ASSERT_EQ(int(templates.size()), enrolled.templates_stored);
    EXPECT_EQ(templates.front().model, enrolled.model);
    EXPECT_EQ(templates.front().embedding.size(), 128u);
  }
  // withdrawing consent deletes what was stored
  o.profile = WriteProfile(dir, "ines", 41, false);
  EXPECT_EQ(Enroll(o).templates_total, 0);
  o.profile = WriteProfile(dir, "ines", 41, true);
  ASSERT_GT(Enroll(o).templates_stored, 0);
  std::string out;
  ASSERT_EQ(RunCommand(std::string(HITF_BINARY) + " db forget ines --db " + o.db.string(), out), 0) << out;
  auto store = memory::Store::Open(o.db);
  EXPECT_EQ(store.Stats().templates, 0) << "forget left a template behind";
  EXPECT_FALSE(store.FindUser("ines").has_value());
}

TEST(Enroll, ConsentIsOptInAndAnUnstatedAnswerNeverUndoesAWithdrawal) {
  const fs::path dir = testing_files::TestTempDir("identity_consent");
  EnrollOptions o;
  o.db = dir / "beta.db";
  o.frames = 2;
  o.user = "una";
  const fs::path silent = dir / "una_silent.json";
  std::ofstream(silent) << R"({"user_id": "una", "face": {"seed": 44}, "rules": [{"when": {}, "region": "E"}]})";
  o.profile = silent;
  const EnrollResult unstated = Enroll(o);
  EXPECT_FALSE(unstated.consent_biometric) << "a profile without a consent key consented";
  EXPECT_FALSE(unstated.consent_stated);
  EXPECT_EQ(unstated.templates_stored, 0);
  {
    auto store = memory::Store::Open(o.db);
    ASSERT_TRUE(store.FindUser("una").has_value());
    EXPECT_FALSE(store.FindUser("una")->consent_biometric);
    EXPECT_FALSE(store.FindUser("una")->consent_history) << "a new person consents to nothing unstated";
  }
  o.profile = WriteProfile(dir, "una", 44, true);
  ASSERT_GT(Enroll(o).templates_stored, 0);
  o.profile = WriteProfile(dir, "una", 44, false);  // withdrawn: the templates go
  EXPECT_EQ(Enroll(o).templates_total, 0);
  o.profile = silent;  // a profile that says nothing does not set the withdrawal back
  const EnrollResult after = Enroll(o);
  EXPECT_FALSE(after.consent_biometric);
  EXPECT_EQ(after.templates_total, 0);
  auto store = memory::Store::Open(o.db);
  EXPECT_FALSE(store.FindUser("una")->consent_biometric);
}

TEST(Enroll, TheCommandRefusesWithoutConsentAndNamesTheProfile) {
  const fs::path dir = testing_files::TestTempDir("identity_study");
  const fs::path profile = WriteProfile(dir, "jon", 43, false);
  std::string out;
  const int rc = RunCommand(std::string(HITF_BINARY) + " enroll --db " + (dir / "b.db").string() + " --user jon --profile " + profile.string() +
                                " --frames 2",
                            out);
  EXPECT_EQ(rc, 3) << out;
  EXPECT_NE(out.find("consent"), std::string::npos) << out;
  EXPECT_NE(out.find(profile.string()), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(RunCommand(std::string(HITF_BINARY) + " enroll --db " + (dir / "b.db").string() + " --user someone_else --profile " +
                           profile.string(), out), 2) << out;
  EXPECT_NE(out.find("user_id"), std::string::npos) << out;
}

TEST(FaceDataset, WritesFramesTargetsAndCropsThatAgree) {
  const fs::path dir = testing_files::TestTempDir("identity_study");
  FaceDatasetOptions o;
  o.identities = 3;
  o.frames_per_identity = 4;
  o.empty_share = 0.3;
  o.out = dir / "faces";
  const auto meta = WriteFaceDataset(o);
  EXPECT_EQ(meta["frames"], 12);
  const auto labels = ReadJsonFile(o.out / "crops/labels.json");
  EXPECT_EQ(labels.size(), meta["crops"].get<size_t>());
  for (const auto& l : labels) EXPECT_TRUE(l.get<int>() >= 0 && l.get<int>() < 3);
  // the .npy headers hold the row counts
  auto rows_of = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::string header(128, '\0');
    in.read(header.data(), 128);
    const auto at = header.find("'shape': (");
    return std::stoi(header.substr(at + 10));
  };
  EXPECT_EQ(rows_of(o.out / "detector/frames.npy"), 12);
  EXPECT_EQ(rows_of(o.out / "detector/targets.npy"), 12);
  EXPECT_EQ(rows_of(o.out / "crops/crops.npy"), int(labels.size()));
  EXPECT_TRUE(fs::exists(o.out / "samples" / "train_000.png"));
}

// the shipped model on people it never saw (dev identities, a look-alike among them): far better
// than chance, by frame and through the vote (the study's figures are in results/identity_eval/)
TEST(EmbeddedIdentity, TellsPeopleItNeverSawApartFarBetterThanChance) {
  IdentityEvalOptions o;
  o.subjects = SyntheticIdentities("dev", 8);
  o.frames = 12;
  o.enroll_frames = 6;
  o.switch_frames = 12;
  o.lighting = {"bright"};
  o.out = testing_files::TestTempDir("identity_study") / "eval";
  const auto eval = EvaluateIdentity(o);
  const auto& bright = eval["lighting"]["bright"];
  EXPECT_EQ(eval["gallery"], 5);  // five in eight
  EXPECT_EQ(bright["per_frame"]["genuine"], 5 * 12);
  // chance: a verification EER of 50 %; an enrolled person's frames named after 1 of 5 people
  EXPECT_LE(bright["verification_eer_pct"].get<double>(), 20.0) << JsonText(bright);
  EXPECT_LE(bright["per_frame"]["frr_pct"].get<double>(), 40.0) << JsonText(bright);
  EXPECT_LE(bright["per_frame"]["misidentified_pct"].get<double>(), 10.0) << JsonText(bright);
  EXPECT_LE(bright["per_window"]["frr_pct"].get<double>(), 50.0) << JsonText(bright);
  // chance would fail most switches; the shipped model misses about 3 % of them (4 of 125 on dev:200)
  EXPECT_LE(bright["switch_failures"].get<int>(), 1) << JsonText(bright);
  EXPECT_LE(bright["switch_frames_median"].get<double>(), 10.0) << JsonText(bright);
  // sliding windows: every frame from the W-th on (3 impostors x 3); disjoint: frames W, 2W, ... (3 x 1)
  EXPECT_EQ(bright["per_window"]["impostor"], 3 * (12 - 10 + 1));
  EXPECT_EQ(bright["per_disjoint_window"]["impostor"], 3);
  EXPECT_EQ(bright["per_disjoint_window"]["genuine"], 5);
  // the upper bound of FAR lies above the rate itself, also with no false accept at all
  EXPECT_GT(bright["per_disjoint_window"]["far_upper95_pct"].get<double>(), bright["per_disjoint_window"]["far_pct"].get<double>());
  EXPECT_TRUE(fs::exists(o.out / "roc.csv"));
  EXPECT_TRUE(fs::exists(o.out / "summary.md"));
}

}  // namespace
}  // namespace hitf::harness
