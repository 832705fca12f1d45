// The paper protocol: trials built from the users' own rules (what goes where, what is held out,
// the share of inferable new objects), and the same seed giving the same decisions, baselines and
// ratings.
#include <unistd.h>

#include <cstdio>
#include <fstream>

#include <set>

#include <gtest/gtest.h>

#include "harness/users.h"
#include "harness/rater.h"
#include "harness/protocols.h"
#include "harness/episode.h"

namespace hitf::harness {
namespace {

// what S1's guarantee rests on: every attribute value of the library is in the vocabularies that
// S1 strips, and no class word is itself such a word (it would vanish from S1's names)
TEST(Library, AttributeValuesAreInTheVocabulariesAndClassWordsAreNot) {
  const auto library = sim::ObjectLibrary::LoadDefault();
  const auto& vocabulary = reasoning::AttributeVocabulary::Shipped();
  for (const auto& o : library.objects()) {
    EXPECT_TRUE(vocabulary.colors.count(o.color)) << o.name;
    EXPECT_TRUE(vocabulary.materials.count(o.material)) << o.name;
    EXPECT_TRUE(vocabulary.shapes.count(o.shape)) << o.name;
    std::string word;
    for (char c : o.category + "_") {
      if (c != '_') {
        word += c;
        continue;
      }
      EXPECT_FALSE(vocabulary.Contains(word)) << o.category << ": " << word;
      word.clear();
    }
  }
}

// S3 with the paper protocol's timing, as hitf ablation runs it
RunOptions PaperRunOptions() {
  RunOptions o;
  o.config = reasoning::AblationConfig::kS3;
  o.new_only = true;
  o.human_move_s = 0.25;
  o.after_tidy_s = 1.0;
  o.store_dir = std::filesystem::temp_directory_path() / ("hitf_paper_protocol_" + std::to_string(getpid()));
  return o;
}

TEST(PaperTrials, HoldNewObjectsOutOfTheDeskAndTheEarlierSessions) {
  const auto users = LoadUsers(DataRoot() / "scenes" / "users");
  const auto library = sim::ObjectLibrary::LoadDefault();
  PaperTrialOptions o;
  o.trials_per_user = 4;
  const auto trials = PaperTrials(users, library, o, 3);
  ASSERT_EQ(trials.size(), users.size() * 4);
  int inferable = 0, fresh_total = 0, handovers = 0;
  for (const auto& t : trials) {
    EXPECT_TRUE(t.objects.empty()) << t.name;  // everything is brought in by a step
    std::set<std::string> history, desk, fresh;
    std::string user;
    int sessions = 0, arrivals = 0, swaps = 0;
    for (const auto& s : t.steps) {
      if (s.kind == StepKind::kArrive) user = s.user, ++arrivals;
      if (s.kind == StepKind::kSwap) user = s.user, ++swaps;  // the trial's user takes the seat from someone else
      if (s.kind == StepKind::kArrange && s.earlier_session) ++sessions, history.insert(s.objects.begin(), s.objects.end());
      if (s.kind == StepKind::kArrange && !s.earlier_session) desk.insert(s.objects.begin(), s.objects.end());
      if (s.kind == StepKind::kAdd) fresh.insert(s.object);
    }
    EXPECT_EQ(sessions, o.history_sessions) << t.name;
    EXPECT_EQ(arrivals, o.history_sessions + 2) << t.name;  // each earlier session, the set-up, the trial (or the one before a swap)
    EXPECT_LE(swaps, 1) << t.name;
    handovers += swaps;
    EXPECT_EQ(t.name.rfind("paper_" + user + "_t", 0), 0u) << t.name << ": the trial ends with " << user << " seated";
    EXPECT_EQ(desk.size(), size_t(o.desk_objects)) << t.name;
    EXPECT_EQ(fresh.size(), size_t(o.new_objects)) << t.name;
    EXPECT_LE(history.size(), size_t(o.history_pool)) << t.name;
    for (const auto& n : fresh) {
      EXPECT_FALSE(desk.count(n) || history.count(n)) << t.name << " " << n;
      // built inferable: some desk object follows the same rule of this user
      const auto& u = users.at(user);
      bool same = false;
      for (const auto& d : desk) same = same || u.RuleIndex(library.Get(d)) == u.RuleIndex(library.Get(n));
      inferable += same;
      ++fresh_total;
    }
    for (const auto& d : desk) EXPECT_FALSE(history.count(d)) << t.name << " " << d;
  }
  // about half the trials begin with an unannounced change of user
  EXPECT_NEAR(double(handovers) / trials.size(), o.handover_share, 0.15);
  // about 70 % by construction (some users have too few objects of the other kind)
  const double share = double(inferable) / fresh_total;
  EXPECT_GT(share, 0.6) << share;
  EXPECT_LT(share, 0.85) << share;
  // the same seed gives the same trials; another seed others
  const auto again = PaperTrials(users, library, o, 3), other = PaperTrials(users, library, o, 4);
  ASSERT_EQ(again.size(), trials.size());
  for (size_t i = 0; i < trials.size(); ++i) EXPECT_EQ(again[i].AllObjects(), trials[i].AllObjects());
  int differ = 0;
  for (size_t i = 0; i < trials.size(); ++i) differ += other[i].AllObjects() != trials[i].AllObjects();
  EXPECT_GT(differ, int(trials.size()) / 2);
}

TEST(PaperTrials, RefuseImpossibleOptions) {
  const auto users = LoadUsers(DataRoot() / "scenes" / "users" / "dev" / "bob.json");
  const auto library = sim::ObjectLibrary::LoadDefault();
  PaperTrialOptions o;
  o.history_objects = o.history_pool + 1;
  EXPECT_THROW(PaperTrials(users, library, o, 0), InputError);
  o = {};
  o.desk_objects = 1000;
  EXPECT_THROW(PaperTrials(users, library, o, 0), InputError);
}

TEST(PaperProtocol, AProfileThatStatesNoConsentConsentsOnlyWhereTheSpecSaysItsParticipantsDid) {
  // lena's profile without its "consent" key
  const auto dir = std::filesystem::temp_directory_path() / ("hitf_consent_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir / "test");
  auto profile = ReadJsonFile(DataRoot() / "scenes" / "users" / "test" / "lena.json");
  profile.erase("consent");
  std::ofstream(dir / "test" / "lena.json") << profile.dump();
  const auto users = LoadUsers(dir);
  const auto library = sim::ObjectLibrary::LoadDefault();
  PaperTrialOptions po;
  po.trials_per_user = 1;
  const auto trial = PaperTrials(users, library, po, 0).front();
  auto confirmed_decisions = [&](bool participants_consent) {
    RunOptions o = PaperRunOptions();
    o.identity = "oracle";  // the oracle names only people enrolled with biometric consent
    o.perception = "oracle";
    o.executor = "kinematic";
    o.participants_consent = participants_consent;
    auto reasoner = reasoning::MakeReasoner({});
    int confirmed = 0;
    for (const auto& d : RunEpisode(trial, users, o, *reasoner, library).decisions) confirmed += d.policy == "policy" && d.believed_user == "lena";
    return confirmed;
  };
  EXPECT_GT(confirmed_decisions(true), 0) << "a recruited participant is enrolled";
  EXPECT_EQ(confirmed_decisions(false), 0) << "without the spec's word, a profile that states nothing consents to nothing";
  std::filesystem::remove_all(dir);
}

TEST(PaperProtocol, TheSameSeedGivesTheSameDecisionsBaselinesAndRatings) {
  const auto users = LoadUsers(DataRoot() / "scenes" / "users" / "test" / "lena.json");
  const auto library = sim::ObjectLibrary::LoadDefault();
  PaperTrialOptions po;
  po.trials_per_user = 1;
  const auto trial = PaperTrials(users, library, po, 0).front();
  RunOptions o = PaperRunOptions();
  auto run = [&] {
    auto reasoner = reasoning::MakeReasoner({});
    return RunEpisode(trial, users, o, *reasoner, library);
  };
  const auto a = run(), b = run();
  EXPECT_GE(a.snapshots_committed, po.history_sessions);  // β holds the earlier sessions
  ASSERT_EQ(a.decisions.size(), size_t(po.new_objects) * 4);  // the policy and three baselines per new object
  ASSERT_EQ(a.decisions.size(), b.decisions.size());
  std::map<std::string, int> per_policy;
  for (size_t i = 0; i < a.decisions.size(); ++i) {
    auto ja = a.decisions[i].ToJson(), jb = b.decisions[i].ToJson();
    for (const auto& k : DecisionRow::WallClockFields()) ja.erase(k), jb.erase(k);
    EXPECT_EQ(ja, jb) << i;
    const auto& d = a.decisions[i];
    ++per_policy[d.policy];
    EXPECT_TRUE(d.is_new);
    EXPECT_EQ(d.user_split, "test");
    EXPECT_TRUE(d.stratum == "inferable" || d.stratum == "not_inferable") << d.stratum;
    if (d.policy == "oracle") {
      EXPECT_EQ(d.likert, 5);
    }
    if (d.policy != "policy") {
      EXPECT_EQ(d.status, DecisionOutcome::kNotExecuted);
    }
  }
  EXPECT_EQ(per_policy, (std::map<std::string, int>{{"majority", 3}, {"oracle", 3}, {"policy", 3}, {"random", 3}}));
}

TEST(PaperProtocol, SkippingIdlePhysicsChangesNoDecisionOrRating) {
  const auto users = LoadUsers(DataRoot() / "scenes" / "users" / "dev" / "ivan.json");
  const auto library = sim::ObjectLibrary::LoadDefault();
  PaperTrialOptions po;
  po.trials_per_user = 1;
  const auto trial = PaperTrials(users, library, po, 1).front();
  RunOptions o = PaperRunOptions();
  // the oracle perception: the skip is exact for the world's state, while a learned perception
  // may read the sub-millimetre settling that stepping on leaves differently
  o.perception = "oracle";
  auto run = [&](bool skip) {
    o.skip_idle_physics = skip;
    auto reasoner = reasoning::MakeReasoner({});
    return RunEpisode(trial, users, o, *reasoner, library);
  };
  const auto stepped = run(false), skipped = run(true);
  ASSERT_EQ(stepped.decisions.size(), skipped.decisions.size());
  EXPECT_EQ(stepped.snapshots_committed, skipped.snapshots_committed);
  EXPECT_NEAR(stepped.sim_time_s, skipped.sim_time_s, 1e-6);
  for (size_t i = 0; i < stepped.decisions.size(); ++i) {
    const auto &a = stepped.decisions[i], &b = skipped.decisions[i];
    EXPECT_EQ(a.object, b.object) << i;
    EXPECT_EQ(a.policy, b.policy) << i;
    EXPECT_EQ(a.decided_region, b.decided_region) << i;
    EXPECT_EQ(a.next_to, b.next_to) << i;
    EXPECT_EQ(a.likert, b.likert) << i;
    EXPECT_EQ(a.status, b.status) << i;
    EXPECT_EQ(a.rest_region, b.rest_region) << i;
    EXPECT_EQ(a.execution_likert, b.execution_likert) << i;
    EXPECT_EQ(a.stratum, b.stratum) << i;
  }
}

// a look at a resting desk stands until something changes: with the oracle (no camera noise in
// what it reads) the decisions are those of looking every time; the arm's outcomes too, but for
// the odd placement that contact dynamics tip over a threshold (a resting desk still settles by
// fractions of a micrometre, and a pinch of a tall object amplifies that)
TEST(PaperProtocol, ReusingRestingLooksChangesNoDecisionOrRatingUnderTheOracle) {
  const auto users = LoadUsers(DataRoot() / "scenes" / "users" / "dev" / "carol.json");
  const auto library = sim::ObjectLibrary::LoadDefault();
  PaperTrialOptions po;
  po.trials_per_user = 1;
  const auto trial = PaperTrials(users, library, po, 2).front();
  RunOptions o = PaperRunOptions();
  o.perception = "oracle";
  auto run = [&](bool reuse) {
    o.reuse_resting_looks = reuse;
    auto reasoner = reasoning::MakeReasoner({});
    return RunEpisode(trial, users, o, *reasoner, library);
  };
  const auto every = run(false), reused = run(true);
  EXPECT_EQ(every.reused_looks, 0);
  EXPECT_GT(reused.reused_looks, 20);  // looks were answered without rendering
  // the scene's events in order, without their times and without the arm's own moves (a retry
  // after an outcome apart adds an O_moved and shifts the clock)
  auto script_events = [](const std::vector<std::string>& events) {
    std::vector<std::string> out;
    for (const auto& e : events) {
      const std::string what = e.substr(e.find(' ') + 1);
      if (what.rfind("O_moved", 0) != 0) out.push_back(what);
    }
    return out;
  };
  EXPECT_EQ(script_events(every.events), script_events(reused.events));
  EXPECT_EQ(every.snapshots_committed, reused.snapshots_committed);
  ASSERT_EQ(every.decisions.size(), reused.decisions.size());
  int outcomes_apart = 0;
  for (size_t i = 0; i < every.decisions.size(); ++i) {
    auto ja = every.decisions[i].ToJson(), jb = reused.decisions[i].ToJson();
    for (const auto& k : DecisionRow::WallClockFields()) ja.erase(k), jb.erase(k);
    EXPECT_NEAR(ja["target_xy_m"][0].get<double>(), jb["target_xy_m"][0].get<double>(), 1e-4) << i;
    EXPECT_NEAR(ja["target_xy_m"][1].get<double>(), jb["target_xy_m"][1].get<double>(), 1e-4) << i;
    // what the arm achieved, apart
    outcomes_apart += ja["status"] != jb["status"] || ja["execution_likert"] != jb["execution_likert"];
    for (const char* k : {"target_xy_m", "rest_xy_m", "rest_region", "status", "failure", "execution_likert", "execution_distance",
                          "execution_sim_s", "confirmed", "retried", "target_note", "made_room", "grasp"}) {
      ja.erase(k), jb.erase(k);
    }
    EXPECT_EQ(ja, jb) << i << ": " << nlohmann::json::diff(ja, jb).dump();
  }
  EXPECT_LE(outcomes_apart, 1) << "of " << every.decisions.size();
}

TEST(SessionEpisodes, ReuseOnePoolPerUserWithCorrectionsAfterEveryDecision) {
  const auto users = LoadUsers(DataRoot() / "scenes" / "users" / "dev");
  const auto library = sim::ObjectLibrary::LoadDefault();
  SessionOptions o;
  const auto episodes = SessionEpisodes(users, library, o, 0);
  ASSERT_EQ(episodes.size(), users.size());
  for (const auto& e : episodes) {
    const auto objects = e.AllObjects();
    const std::set<std::string> all(objects.begin(), objects.end());
    EXPECT_EQ(all.size(), size_t(o.pool_objects)) << e.name;
    std::map<int, int> tidies, corrections;
    for (size_t i = 0; i < e.steps.size(); ++i) {
      const auto& s = e.steps[i];
      EXPECT_GE(s.session, 1);
      if (s.kind == StepKind::kTidy) {
        ++tidies[s.session];
        ASSERT_LT(i + 1, e.steps.size());
        EXPECT_EQ(e.steps[i + 1].kind, StepKind::kCorrect);
      }
      corrections[s.session] += s.kind == StepKind::kCorrect;
    }
    EXPECT_EQ(tidies.size(), size_t(o.sessions)) << e.name;
    for (const auto& [k, n] : tidies) EXPECT_EQ(n, o.new_objects) << e.name << " session " << k;
  }
  o.pool_objects = 2;
  EXPECT_THROW(SessionEpisodes(users, library, o, 0), InputError);
}

TEST(SessionsProtocol, QuickRunReportsALearningCurve) {
  const auto dir = std::filesystem::temp_directory_path() / ("hitf_sessions_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  const auto out = dir / "results";
  const std::string cmd = std::string(HITF_BINARY) + " ablation --protocol sessions --quick --configs S3 --users " +
                          (DataRoot() / "scenes" / "users" / "dev" / "carol.json").string() + " --out " + out.string() + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string output;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) output.append(buf, n);
  ASSERT_EQ(pclose(p), 0) << output;
  EXPECT_NE(output.find("Learning curve"), std::string::npos) << output;
  const auto summary = ReadJsonFile(out / "summary.json");
  const auto& curve = summary["configs"]["S3"]["by_session"];
  ASSERT_EQ(curve.size(), 2u) << curve.dump();
  for (const char* k : {"1", "2"}) EXPECT_EQ(curve[k]["n"].get<int>(), 3) << k;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace hitf::harness
