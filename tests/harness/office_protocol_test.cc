// The office protocol: who is who (members, refusers, strangers, synthetic gallery members), the
// days it builds, and the identity counts of a run (the vote window by window against who sits,
// and nothing written to β while a stranger sits).
#include <unistd.h>

#include <set>

#include <gtest/gtest.h>

#include "harness/episode.h"
#include "harness/protocols.h"
#include "harness/users.h"

namespace hitf::harness {
namespace {

TEST(OfficeProtocol, StaffsTheOfficeFromTheProfilesAndBuildsDaysOfSittings) {
  const auto users = LoadUsers(DataRoot() / "scenes" / "users" / "dev");
  const auto library = sim::ObjectLibrary::LoadDefault();
  OfficeOptions o;
  const Office office = MakeOffice(users, library, o, 3);
  EXPECT_EQ(office.strangers.size(), size_t(o.strangers));
  EXPECT_EQ(office.refusers.size(), size_t(o.refusers));
  EXPECT_EQ(office.members.size() + office.gallery_only.size(), size_t(o.enrolled));
  EXPECT_EQ(office.members.size(), users.size() - size_t(o.strangers + o.refusers));
  for (const auto& id : office.refusers) {
    EXPECT_TRUE(users.at(id).SimulatedConsentBiometric()) << id << ": consents in its profile";
    EXPECT_FALSE(office.people.at(id).SimulatedConsentBiometric()) << id << ": refuses in the office";
  }
  for (const auto& id : office.gallery_only) EXPECT_TRUE(office.people.count(id) && !users.count(id)) << id;
  ASSERT_EQ(office.days.size(), size_t(o.days));
  for (const auto& day : office.days) {
    const std::set<std::string> enrolled(day.enrolled.begin(), day.enrolled.end());
    for (const auto& id : office.strangers) EXPECT_FALSE(enrolled.count(id)) << day.name << " " << id;
    for (const auto* list : {&office.members, &office.refusers, &office.gallery_only}) {
      for (const auto& id : *list) EXPECT_TRUE(enrolled.count(id)) << day.name << " " << id;
    }
    int tidies = 0, swaps = 0, earlier = 0;
    std::set<std::string> sat;
    for (const auto& s : day.steps) {
      tidies += s.kind == StepKind::kTidy;
      swaps += s.kind == StepKind::kSwap;
      earlier += s.kind == StepKind::kArrange && s.earlier_session;
      if ((s.kind == StepKind::kArrive || s.kind == StepKind::kSwap) && !s.earlier_session) sat.insert(s.user);
      if (s.kind == StepKind::kArrive || s.kind == StepKind::kSwap) {
        EXPECT_FALSE(office.people.at(s.user).source.rfind("office protocol", 0) == 0);
      }
    }
    EXPECT_EQ(tidies, o.visits * o.new_objects) << day.name;
    EXPECT_EQ(earlier, int(office.members.size()) * o.history_sessions) << day.name;
    EXPECT_GT(swaps, 0) << day.name;
    EXPECT_GT(sat.size(), 4u) << day.name;
  }
  // the same roles under every seed; the days differ
  const Office again = MakeOffice(users, library, o, 4);
  EXPECT_EQ(again.strangers, office.strangers);
  EXPECT_EQ(again.refusers, office.refusers);
  EXPECT_NE(again.days.front().AllObjects(), office.days.front().AllObjects());
  OfficeOptions crowded;
  crowded.strangers = int(users.size());
  EXPECT_THROW(MakeOffice(users, library, crowded, 0), InputError);
}

// a short day whose first sitting is a stranger's (found by seed), run under S3
struct StrangerFirst {
  Office office;
  EpisodeScript day;
};
StrangerFirst ShortDayWithAStrangerFirst() {
  const auto users = LoadUsers(DataRoot() / "scenes" / "users" / "dev");
  const auto library = sim::ObjectLibrary::LoadDefault();
  OfficeOptions o;
  o.days = 1;
  o.visits = 2;
  o.new_objects = 1;
  o.desk_objects = 3;
  o.history_sessions = 0;
  o.lighting_share = 0;
  o.swap_share = 1;
  for (uint64_t seed = 0; seed < 200; ++seed) {
    Office office = MakeOffice(users, library, o, seed);
    const EpisodeScript& day = office.days.front();
    const auto first = std::find_if(day.steps.begin(), day.steps.end(), [](const EpisodeStep& s) { return s.kind == StepKind::kArrive; });
    if (first != day.steps.end() && std::count(office.strangers.begin(), office.strangers.end(), first->user)) return {office, day};
  }
  throw std::logic_error("no seed seats a stranger first");
}

RunOptions OfficeRunOptions(const std::string& identity) {
  RunOptions o;
  o.config = reasoning::AblationConfig::kS3;
  o.identity = identity;
  o.new_only = true;
  o.human_move_s = 0.25;
  o.after_tidy_s = 1.0;
  o.executor = "kinematic";
  o.store_dir = std::filesystem::temp_directory_path() / ("hitf_office_protocol_" + identity + "_" + std::to_string(getpid()));
  return o;
}

// the short day run under S3 with `identity`, its store removed afterwards
EpisodeResult RunShortDay(const StrangerFirst& office_day, const std::string& identity) {
  const auto library = sim::ObjectLibrary::LoadDefault();
  auto reasoner = reasoning::MakeReasoner({});
  const RunOptions o = OfficeRunOptions(identity);
  auto result = RunEpisode(office_day.day, office_day.office.people, o, *reasoner, library);
  std::filesystem::remove_all(o.store_dir);
  return result;
}

TEST(OfficeProtocol, AStrangerIsNobodyToTheOracleAndNothingIsWrittenForThem) {
  const StrangerFirst office_day = ShortDayWithAStrangerFirst();
  const Office& office = office_day.office;
  const auto r = RunShortDay(office_day, "oracle");
  EXPECT_EQ(r.stranger_writes, 0);
  int stranger_rows = 0;
  for (const auto& row : r.decisions) {
    if (row.policy != "policy") continue;
    const bool stranger = std::count(office.strangers.begin(), office.strangers.end(), row.user) > 0;
    stranger_rows += stranger;
    if (stranger) EXPECT_EQ(row.believed_user, "") << row.object;
    else EXPECT_EQ(row.believed_user, row.user) << row.object;
  }
  EXPECT_GT(stranger_rows, 0);
  EXPECT_EQ(r.identity_windows.genuine + r.identity_windows.impostor, 0) << "the oracle sees no face frames";
}

TEST(OfficeProtocol, TheVoteIsCountedWindowByWindowAgainstWhoSits) {
  const auto r = RunShortDay(ShortDayWithAStrangerFirst(), "embedded");
  const IdentityWindows& w = r.identity_windows;
  EXPECT_GT(w.impostor, 0) << "the stranger sat for more than a window";
  EXPECT_GT(w.genuine, 0) << "a member took the seat from them";
  EXPECT_LE(w.false_accepts, w.impostor);
  EXPECT_LE(w.misidentified, w.false_rejects);
  EXPECT_LE(w.false_rejects, w.genuine);
  EXPECT_LE(w.genuine + w.impostor, r.face_frames);
}

}  // namespace
}  // namespace hitf::harness
