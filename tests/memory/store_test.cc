#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <random>

#include "tests/memory/memory_fixture.h"

namespace hitf::memory {
namespace {

using testing::Snapshot;
using testing::TempDir;

// runs raw SQL against a database file (for checks below the Store's API); returns the error or ""
std::string RawSql(const std::filesystem::path& db, const std::string& sql) {
  sqlite3* h = nullptr;
  sqlite3_open(db.string().c_str(), &h);
  char* err = nullptr;
  sqlite3_exec(h, ("PRAGMA foreign_keys = ON; " + sql).c_str(), nullptr, nullptr, &err);
  std::string out = err ? err : "";
  sqlite3_free(err);
  sqlite3_close(h);
  return out;
}

std::string FileBytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(Store, SchemaHasTheChainAndRejectsOrphans) {
  const auto db = TempDir() / "h.db";
  {
    Store s = Store::Open(db);
    s.AddUser({"alice", "Alice"});
    ASSERT_TRUE(s.AddRecord(Snapshot("alice", 3)).has_value());
  }
  // an Items row without a Record, and a Record without a User, are refused by the foreign keys
  EXPECT_NE(RawSql(db, "INSERT INTO items (record_id, object_name, tags_json, x_m, y_m, z_m) VALUES (999, 'x', '{}', 0, 0, 0)")
                .find("FOREIGN KEY"),
            std::string::npos);
  EXPECT_NE(RawSql(db, "INSERT INTO records (user_id, timestamp_unix_s, action_type, item_count) VALUES ('nobody', 0, 'rating', 0)")
                .find("FOREIGN KEY"),
            std::string::npos);
  EXPECT_NE(RawSql(db, "INSERT INTO records (user_id, timestamp_unix_s, action_type, item_count) VALUES ('alice', 0, 'dance', 0)")
                .find("CHECK"),
            std::string::npos);
  // history is append-only: no deletes or edits below the API, only forget
  EXPECT_NE(RawSql(db, "DELETE FROM records").find("append-only"), std::string::npos);
  EXPECT_NE(RawSql(db, "DELETE FROM items").find("append-only"), std::string::npos);
  EXPECT_NE(RawSql(db, "UPDATE items SET region = 'Z'").find("immutable"), std::string::npos);
  Store s = Store::Open(db);
  EXPECT_EQ(s.Stats().schema_version, Store::kSchemaVersion);
  EXPECT_EQ(s.Stats().items, 3);
}

TEST(Store, MaintainedFrequencyEqualsTheAggregateOverItems) {
  const auto db = TempDir() / "h.db";
  {
    Store s = Store::Open(db);
    std::mt19937 rng(3);
    for (const char* u : {"alice", "bob"}) s.AddUser({u, u});
    for (int k = 0; k < 120; ++k) {
      Record r = Snapshot(k % 2 ? "alice" : "bob", 1 + int(rng() % 6), "", "obj", 1.7e9 + k);
      for (auto& it : r.items) it.region = rng() % 5 == 0 ? 0 : "ABCDEFGHI"[rng() % 9];
      if (k % 7 == 0) r.action_type = ActionType::kPlacement;  // not snapshots: not counted
      s.AddRecord(r);
    }
  }
  Store s = Store::Open(db);
  for (const char* u : {"alice", "bob"}) {
    // the same counts straight from the Users -> Records -> Items chain
    sqlite3* h = nullptr;
    sqlite3_open(db.string().c_str(), &h);
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(h,
                       "SELECT i.object_name, i.region, count(*), max(r.record_id) FROM records r JOIN items i USING (record_id)"
                       " WHERE r.user_id = ? AND r.action_type = 'scene_snapshot' AND i.region IS NOT NULL"
                       " GROUP BY i.object_name, i.region",
                       -1, &st, nullptr);
    sqlite3_bind_text(st, 1, u, -1, SQLITE_STATIC);
    std::map<std::pair<std::string, char>, std::pair<int, int64_t>> expected;
    while (sqlite3_step(st) == SQLITE_ROW) {
      expected[{reinterpret_cast<const char*>(sqlite3_column_text(st, 0)), char(sqlite3_column_text(st, 1)[0])}] = {
          sqlite3_column_int(st, 2), sqlite3_column_int64(st, 3)};
    }
    sqlite3_finalize(st);
    sqlite3_close(h);
    std::map<std::pair<std::string, char>, std::pair<int, int64_t>> got;
    for (const auto& [name, regions] : s.Frequency(u)) {
      for (const auto& rc : regions) got[{name, rc.region}] = {rc.count, rc.last_record_id};
    }
    EXPECT_FALSE(expected.empty());
    EXPECT_EQ(got, expected) << u;
  }
}

TEST(Store, ForgetCascadesToRecordsItemsAndTemplatesInOneTransaction) {
  Store s = Store::Open(TempDir() / "h.db");
  s.AddUser({"alice", "Alice", 0, true, true});
  s.AddUser({"bob", "Bob"});
  s.AddRecord(Snapshot("alice", 4));
  s.AddRecord(Snapshot("bob", 2));
  ASSERT_TRUE(s.AddTemplate("alice", {0.1f, 0.2f}, "sface").has_value());
  EXPECT_TRUE(s.Forget("alice"));
  EXPECT_FALSE(s.FindUser("alice"));
  const StoreStats st = s.Stats();
  EXPECT_EQ(st.users, 1);
  EXPECT_EQ(st.records, 1);
  EXPECT_EQ(st.items, 2);
  EXPECT_EQ(st.templates, 0);
  EXPECT_FALSE(s.Forget("alice"));
}

TEST(Store, NoTemplateWithoutBiometricConsentAndWithdrawalDeletesThem) {
  const auto db = TempDir() / "h.db";
  Store s = Store::Open(db);
  s.AddUser({"alice", "Alice"});  // no biometric consent by default
  EXPECT_FALSE(s.AddTemplate("alice", {1, 2, 3}, "sface").has_value());
  EXPECT_EQ(s.Stats().templates, 0);
  // the database refuses too, whatever the caller does
  EXPECT_NE(RawSql(db, "INSERT INTO templates (user_id, embedding, model, created_unix_s) VALUES ('alice', x'00', 'm', 0)")
                .find("no biometric consent"),
            std::string::npos);
  s.SetConsent("alice", true, true);
  ASSERT_TRUE(s.AddTemplate("alice", {1, 2, 3}, "sface").has_value());
  EXPECT_EQ(s.Templates("alice")[0].embedding, (std::vector<float>{1, 2, 3}));
  s.SetConsent("alice", true, false);
  EXPECT_TRUE(s.Templates("alice").empty());
  // history consent withheld: records are not stored
  s.SetConsent("alice", false, false);
  EXPECT_FALSE(s.AddRecord(Snapshot("alice", 2)).has_value());
  EXPECT_EQ(s.Stats().records, 0);
}

TEST(Store, TemplatesOlderThanTheMaximumAgeArePurged) {
  Store s = Store::Open(TempDir() / "h.db");
  s.AddUser({"alice", "Alice", 0, true, true});
  s.AddTemplate("alice", {1}, "m");
  const int64_t now = int64_t(std::time(nullptr));
  EXPECT_EQ(s.PurgeTemplatesOlderThan(3600, now), 0);
  EXPECT_EQ(s.PurgeTemplatesOlderThan(3600, now + 7200), 1);
  EXPECT_TRUE(s.Templates("alice").empty());
}

TEST(Store, HistoryReturnsWholeRecordsOldestFirst) {
  Store s = Store::Open(TempDir() / "h.db");
  s.AddUser({"alice", "Alice"});
  for (int k = 1; k <= 3; ++k) s.AddRecord(Snapshot("alice", k));
  Record rating;
  rating.user_id = "alice";
  rating.action_type = ActionType::kRating;
  rating.status = "5";
  rating.latency_s = 0.25;
  s.AddRecord(rating);
  const auto h = s.History("alice");
  ASSERT_EQ(h.size(), 3u);
  EXPECT_EQ(h[0].items.size(), 1u);
  EXPECT_EQ(h[2].items.size(), 3u);
  EXPECT_EQ(h[2].items[1].region, 'B');
  EXPECT_EQ(h[2].items[1].tags.at("material"), "glass");
  EXPECT_EQ(h[2].items[1].bbox_px->at(3), 4.0);
  EXPECT_EQ(s.History("alice", ActionType::kSceneSnapshot, 1).front().record_id, h[2].record_id);
  const auto ratings = s.History("alice", ActionType::kRating);
  ASSERT_EQ(ratings.size(), 1u);
  EXPECT_EQ(*ratings[0].latency_s, 0.25);
  EXPECT_THROW(s.History("nobody"), InputError);
}

TEST(Store, FrequencyArgmaxBreaksTiesByMostRecent) {
  Store s = Store::Open(TempDir() / "h.db");
  s.AddUser({"alice", "Alice"});
  // cup: A twice, then C twice (tie; C is more recent); pen: B three times, E once
  for (const char* regions : {"AB", "AB", "CB", "CE"}) s.AddRecord(Snapshot("alice", 2, regions, "obj"));
  const RegionFrequency f = s.Frequency("alice");
  ASSERT_EQ(f.at("obj0").size(), 2u);
  EXPECT_EQ(f.at("obj0")[0].count, 2);
  EXPECT_EQ(f.at("obj0")[0].region, 'C') << "tie goes to the most recent region";
  EXPECT_EQ(f.at("obj1")[0].region, 'B');
  EXPECT_EQ(f.at("obj1")[0].count, 3);

  // the other direction: C first, then A; the tie now goes to A
  s.AddUser({"carol", "Carol"});
  for (const char* regions : {"C", "C", "A", "A"}) s.AddRecord(Snapshot("carol", 1, regions));
  EXPECT_EQ(s.Frequency("carol").at("obj0")[0].region, 'A');

  HistoryPolicy policy(s);
  EXPECT_EQ(policy.TargetRegion("alice", "obj0"), 'C');
  EXPECT_EQ(policy.TargetRegion("alice", "obj1"), 'B');
  EXPECT_FALSE(policy.TargetRegion("alice", "never_seen"));
  EXPECT_EQ(policy.recomputations(), 1) << "cached per user";
  // a new snapshot that makes A the mode again invalidates the cache
  s.AddRecord(Snapshot("alice", 1, "A"));
  s.AddRecord(Snapshot("alice", 1, "A"));
  EXPECT_EQ(policy.TargetRegion("alice", "obj0"), 'A');
  EXPECT_EQ(policy.recomputations(), 2);
  // another user: recomputed; back to alice: recomputed again
  s.AddUser({"bob", "Bob"});
  s.AddRecord(Snapshot("bob", 1, "I"));
  EXPECT_EQ(policy.TargetRegion("bob", "obj0"), 'I');
  EXPECT_EQ(policy.TargetRegion("alice", "obj0"), 'A');
  EXPECT_EQ(policy.recomputations(), 4);
}

TEST(Store, SummaryIsDataPerObjectAndBoundedInObjects) {
  Store s = Store::Open(TempDir() / "h.db");
  s.AddUser({"alice", "Alice"});
  // 40 objects seen 30 times each; object i always in region "ABCDEFGHI"[i % 9]
  for (int k = 0; k < 30; ++k) s.AddRecord(Snapshot("alice", 40, "ABCDEFGHI", "object_with_a_long_name_", 1.7e9 + k));
  const HistorySummary full = s.Summarize("alice");
  ASSERT_EQ(full.objects.size(), 40u);
  EXPECT_EQ(full.omitted_objects, 0u);
  for (const ObjectSummary& o : full.objects) {
    const int i = std::stoi(o.object_name.substr(o.object_name.rfind('_') + 1));
    EXPECT_EQ(o.sightings, 30);
    EXPECT_EQ(o.modal_region, "ABCDEFGHI"[i % 9]) << o.object_name;
    EXPECT_EQ(o.modal_count, 30);
    ASSERT_EQ(o.regions.size(), 1u);
    EXPECT_EQ(o.regions[0].region, o.modal_region);
    EXPECT_EQ(o.tags.at("material"), "glass");
  }

  // a later snapshot that sees object 7 alone puts it first (most recent first)
  Record late = Snapshot("alice", 8, "ABCDEFGHI", "object_with_a_long_name_", 1.8e9);
  late.items.erase(late.items.begin(), late.items.begin() + 7);
  s.AddRecord(late);
  const HistorySummary recent = s.Summarize("alice");
  EXPECT_EQ(recent.objects[0].object_name, "object_with_a_long_name_7");
  EXPECT_EQ(recent.objects[0].sightings, 31);
  EXPECT_DOUBLE_EQ(recent.objects[0].last_seen_unix_s, 1.8e9);

  // seen once elsewhere: two regions, the usual one first
  Record moved = Snapshot("alice", 1, "E", "object_with_a_long_name_", 1.9e9);
  s.AddRecord(moved);
  const ObjectSummary zero = s.Summarize("alice").objects[0];
  EXPECT_EQ(zero.object_name, "object_with_a_long_name_0");
  ASSERT_EQ(zero.regions.size(), 2u);
  EXPECT_EQ(zero.regions[0].region, 'A');
  EXPECT_EQ(zero.regions[0].count, 30);
  EXPECT_EQ(zero.regions[1].region, 'E');
  EXPECT_EQ(zero.regions[1].count, 1);

  for (size_t cap : {0, 5, 39, 100}) {
    const HistorySummary capped = s.Summarize("alice", cap);
    EXPECT_EQ(capped.objects.size(), std::min<size_t>(cap, 40));
    EXPECT_EQ(capped.objects.size() + capped.omitted_objects, 40u);
  }
}

TEST(Store, RecordIdsAreNeverReusedAndOldTemplatesExpire) {
  const auto db = TempDir() / "h.db";
  int64_t last = 0;
  {
    Store s = Store::Open(db);
    s.AddUser({"alice", "Alice", 0, true, true});
    last = *s.AddRecord(Snapshot("alice", 1));
    s.Forget("alice");
    s.AddUser({"alice", "Alice", 0, true, true});
    EXPECT_GT(*s.AddRecord(Snapshot("alice", 1)), last) << "a forgotten user's ids are not handed out again";
    s.AddTemplate("alice", {1, 2}, "m");
  }
  StoreOptions aged;
  aged.max_template_age_s = 3600;
  {
    Store s = Store::Open(db, aged);
    EXPECT_EQ(s.Templates("alice").size(), 1u) << "a fresh template is within the age";
  }
  // make the template two hours old below the API (templates are not history: they may change)
  RawSql(db, "UPDATE templates SET created_unix_s = created_unix_s - 7200");
  StoreOptions ro = aged;
  ro.read_only = true;
  EXPECT_TRUE(Store::Open(db, ro).Templates("alice").empty()) << "expired templates are never returned";
  EXPECT_EQ(Store::Open(db).Stats().templates, 1) << "a read-only open deleted nothing";
  EXPECT_EQ(Store::Open(db, aged).Stats().templates, 0) << "a writable open deletes expired templates";
}

TEST(Store, NamesWithQuotesAndSqlAreStoredVerbatim) {
  Store s = Store::Open(TempDir() / "h.db");
  const std::string evil_user = "o'brien\"; DROP TABLE users; --";
  const std::string evil_object = "Robert'); DROP TABLE items;-- \xE2\x98\x95";
  s.AddUser({evil_user, "O'Brien"});
  Record r = Snapshot(evil_user, 1);
  r.items[0].object_name = evil_object;
  r.items[0].tags["note"] = "it's \"quoted\"";
  s.AddRecord(r);
  const auto h = s.History(evil_user);
  ASSERT_EQ(h.size(), 1u);
  EXPECT_EQ(h[0].items[0].object_name, evil_object);
  EXPECT_EQ(h[0].items[0].tags.at("note"), "it's \"quoted\"");
  EXPECT_EQ(s.GetUser(evil_user).display_name, "O'Brien");
  EXPECT_EQ(s.Stats().items, 1);
}

TEST(Store, BadFilesGiveClearErrorsAndStayUnchanged) {
  const auto dir = TempDir();
  // not a database
  std::ofstream(dir / "text.db") << "hello, I am not a database\n";
  const std::string before = FileBytes(dir / "text.db");
  try {
    Store::Open(dir / "text.db");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a database"), std::string::npos) << e.what();
  }
  EXPECT_EQ(FileBytes(dir / "text.db"), before);

  // a real store, truncated to half its size
  {
    Store s = Store::Open(dir / "full.db");
    s.AddUser({"alice", "Alice"});
    for (int k = 0; k < 200; ++k) s.AddRecord(Snapshot("alice", 10));
  }
  std::filesystem::resize_file(dir / "full.db", std::filesystem::file_size(dir / "full.db") / 2);
  const std::string truncated = FileBytes(dir / "full.db");
  try {
    Store::Open(dir / "full.db");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("full.db"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("malformed"), std::string::npos) << e.what();
  }
  EXPECT_EQ(FileBytes(dir / "full.db"), truncated);

  // a page header overwritten
  {
    Store s = Store::Open(dir / "garbled.db");
    s.AddUser({"alice", "Alice"});
    for (int k = 0; k < 200; ++k) s.AddRecord(Snapshot("alice", 10));
  }
  {
    std::fstream f(dir / "garbled.db", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(4096 * 2);
    const std::string junk(3000, '\x5a');
    f.write(junk.data(), std::streamsize(junk.size()));
  }
  const std::string garbled = FileBytes(dir / "garbled.db");
  try {
    Store::Open(dir / "garbled.db");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("garbled.db"), std::string::npos) << e.what();
  }
  EXPECT_EQ(FileBytes(dir / "garbled.db"), garbled);

  // a database from a newer build
  {
    Store s = Store::Open(dir / "newer.db");
  }
  RawSql(dir / "newer.db", "PRAGMA user_version = 99");
  const std::string newer = FileBytes(dir / "newer.db");
  try {
    Store::Open(dir / "newer.db");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("schema version 99 is newer"), std::string::npos) << e.what();
  }
  EXPECT_EQ(FileBytes(dir / "newer.db"), newer);

  // somebody else's SQLite database is not taken over
  RawSql(dir / "other.db", "CREATE TABLE photos (id INTEGER)");
  EXPECT_THROW(Store::Open(dir / "other.db"), InputError);
  // missing file in read-only mode
  StoreOptions ro;
  ro.read_only = true;
  EXPECT_THROW(Store::Open(dir / "absent.db", ro), InputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "absent.db"));
  EXPECT_THROW(Store::Open(dir), InputError) << "a directory";
}

TEST(Store, UnknownUsersAndDuplicatesAreInputErrors) {
  Store s = Store::Open(TempDir() / "h.db");
  s.AddUser({"alice", "Alice"});
  EXPECT_THROW(s.AddUser({"alice", "Again"}), InputError);
  EXPECT_THROW(s.AddUser({"", "Nobody"}), InputError);
  EXPECT_THROW(s.AddRecord(Snapshot("bob", 1)), InputError);
  EXPECT_THROW(s.ExportUser("bob"), InputError);
  EXPECT_THROW(ParseActionType("dance"), InputError);
  const auto exported = s.ExportUser("alice");
  EXPECT_EQ(exported["user"]["display_name"], "Alice");
}

TEST(Store, IdsAndNamesMustBeUtf8) {
  Store s = Store::Open(TempDir() / "h.db");
  EXPECT_THROW(s.AddUser({"u\xff", "Bad id"}), InputError);
  EXPECT_THROW(s.AddUser({"ok", "Bad \xc3 name"}), InputError);
  EXPECT_THROW(s.EnsureUser("x\xfe", "x"), InputError);
  s.AddUser({"caf\xc3\xa9", "Caf\xc3\xa9"});
  EXPECT_EQ(s.Users().size(), 1u);
}

// Opens `path` read-only as a user who cannot write its folder (nobody, when run as root) in a
// child process, lists the users there and returns what it found, or "error: ..." .
std::string ReadUsersWithoutWriteAccess(const std::filesystem::path& path) {
  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) return "error: pipe";
  const pid_t child = fork();
  if (child == 0) {
    close(pipe_fds[0]);
    std::string answer;
    if (getuid() == 0 && (setgid(65534) != 0 || setuid(65534) != 0)) {
      answer = "error: cannot drop to nobody";
    } else {
      try {
        Store store = Store::Open(path, {.read_only = true});
        for (const auto& u : store.Users()) answer += u.user_id + ";";
        answer += "history=" + std::to_string(store.History("alice").size());
      } catch (const std::exception& e) {
        answer = std::string("error: ") + e.what();
      }
    }
    (void)!write(pipe_fds[1], answer.data(), answer.size());
    _exit(0);
  }
  close(pipe_fds[1]);
  std::string answer;
  char buf[4096];
  for (ssize_t n; (n = read(pipe_fds[0], buf, sizeof buf)) > 0;) answer.append(buf, size_t(n));
  close(pipe_fds[0]);
  int status = 0;
  waitpid(child, &status, 0);
  return answer;
}

TEST(Store, ReadsOnReadOnlyMediaAsAUserWithoutWriteAccess) {
  const auto dir = TempDir() / "readonly";
  std::filesystem::create_directories(dir);
  const auto path = dir / "h.db";
  {
    Store s = Store::Open(path);
    s.AddUser({"alice", "Alice"});
    s.AddRecord(Snapshot("alice", 3));
  }  // the last connection merges the WAL and removes it
  ASSERT_FALSE(std::filesystem::exists(dir / "h.db-wal"));
  using std::filesystem::perms;
  std::filesystem::permissions(path, perms::owner_read | perms::group_read | perms::others_read);
  const auto read_only = [&] {
    std::filesystem::permissions(dir, perms::owner_read | perms::owner_exec | perms::group_read | perms::group_exec |
                                          perms::others_read | perms::others_exec);
  };
  // a file beside the store, put there while the folder is writable; then read as nobody
  const auto read_with = [&](const char* suffix, const char* content) {
    std::filesystem::permissions(dir, perms::owner_all);
    for (const char* s : {"-wal", "-journal"}) std::filesystem::remove(dir / (std::string("h.db") + s));
    if (suffix) std::ofstream(dir / (std::string("h.db") + suffix)) << content;
    read_only();
    return ReadUsersWithoutWriteAccess(path);
  };
  EXPECT_EQ(read_with(nullptr, ""), "alice;history=1");
  EXPECT_FALSE(std::filesystem::exists(dir / "h.db-shm")) << "nothing was created beside the store";
  EXPECT_FALSE(std::filesystem::exists(dir / "h.db-wal"));
  // a store whose -wal still holds changes (a writer was killed) cannot be read there: said plainly
  const std::string pending = read_with("-wal", "pending");
  EXPECT_NE(pending.find("-wal file holds changes not yet merged"), std::string::npos) << pending;
  // so is an unfinished rollback-journal write
  const std::string journal = read_with("-journal", "hot");
  EXPECT_NE(journal.find("-journal file beside the database holds an unfinished write"), std::string::npos) << journal;
  read_with(nullptr, "");
  std::filesystem::permissions(dir, perms::owner_all);
}

}  // namespace
}  // namespace hitf::memory
