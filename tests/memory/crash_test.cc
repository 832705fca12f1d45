// Crash consistency and concurrent access of the store.
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <random>
#include <thread>

#include "tests/memory/memory_fixture.h"

namespace hitf::memory {
namespace {

using testing::Snapshot;
using testing::TempDir;

struct Check {
  std::string integrity;
  int64_t records = 0, partial = 0;
};

// inspects the file below the Store: integrity and records whose items are not all there
Check Inspect(const std::filesystem::path& db) {
  Check c;
  sqlite3* h = nullptr;
  sqlite3_open_v2(db.string().c_str(), &h, SQLITE_OPEN_READWRITE, nullptr);
  auto scalar = [&](const char* sql) {
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(h, sql, -1, &st, nullptr);
    std::string out;
    if (sqlite3_step(st) == SQLITE_ROW) out = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
    sqlite3_finalize(st);
    return out;
  };
  c.integrity = scalar("PRAGMA integrity_check");
  c.records = std::stoll(scalar("SELECT count(*) FROM records"));
  c.partial = std::stoll(scalar(
      "SELECT count(*) FROM records r WHERE r.item_count != (SELECT count(*) FROM items i WHERE i.record_id = r.record_id)"));
  sqlite3_close(h);
  return c;
}

TEST(StoreCrash, KilledWritersNeverLeavePartialRecords) {
  const auto db = TempDir() / "crash.db";
  {
    Store s = Store::Open(db);
    s.AddUser({"alice", "Alice"});
  }
  std::mt19937 rng(12345);
  std::uniform_int_distribution<int> delay_ms(5, 60);
  int64_t last_records = 0;
  constexpr int kKills = 25;
  for (int k = 0; k < kKills; ++k) {
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      // the child commits 10-item snapshots as fast as it can until it is killed
      try {
        Store s = Store::Open(db, {false, false, false});
        for (int i = 0;; ++i) s.AddRecord(Snapshot("alice", 10, "ABCDEFGHI", "obj", 1.7e9 + i));
      } catch (...) {
        _exit(3);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));
    kill(child, SIGKILL);
    int status = 0;
    waitpid(child, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the writer died on its own (exit " << WEXITSTATUS(status) << ")";
    const Check c = Inspect(db);
    EXPECT_EQ(c.integrity, "ok") << "after kill " << k;
    EXPECT_EQ(c.partial, 0) << "after kill " << k;
    EXPECT_GE(c.records, last_records) << "committed records were lost";
    last_records = c.records;
  }
  EXPECT_GT(last_records, kKills) << "the writers committed too little for the test to mean anything";
  Store s = Store::Open(db);  // and the store opens cleanly (quick_check included)
  for (const Record& r : s.History("alice")) ASSERT_EQ(r.items.size(), 10u);
}

TEST(StoreConcurrency, ReaderKeepsReadingWhileAWriterWrites) {
  const auto db = TempDir() / "wal.db";
  {
    Store s = Store::Open(db);
    s.AddUser({"alice", "Alice"});
  }
  constexpr int kWrites = 300;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    Store w = Store::Open(db, {false, false, false});
    for (int i = 0; i < kWrites; ++i) w.AddRecord(Snapshot("alice", 10, "ABC", "obj", 1.7e9 + i));
    done = true;
  });
  Store r = Store::Open(db, {true, false, false});
  // how many snapshots the reader sees (obj0 is in every one)
  auto seen = [&] {
    int64_t n = 0;
    const auto freq = r.Frequency("alice");  // never SQLITE_BUSY in WAL mode
    if (auto it = freq.find("obj0"); it != freq.end()) {
      for (const auto& rc : it->second) n += rc.count;
    }
    return n;
  };
  int64_t last = 0;
  int reads = 0;
  while (!done) {
    const int64_t now = seen();
    EXPECT_GE(now, last) << "a reader saw the history shrink";
    last = now;
    ++reads;
  }
  writer.join();
  EXPECT_EQ(seen(), kWrites);
  EXPECT_GT(reads, 5);
}

TEST(StoreConcurrency, APolicyOnAReaderConnectionSeesNewSnapshots) {
  const auto db = TempDir() / "policy.db";
  Store writer = Store::Open(db);
  writer.AddUser({"alice", "Alice"});
  writer.AddRecord(Snapshot("alice", 1, "A"));
  Store reader = Store::Open(db, {true, false, false});
  HistoryPolicy policy(reader);
  EXPECT_EQ(policy.TargetRegion("alice", "obj0"), 'A');
  // the reader holds no snapshot between calls: the writer can commit, and the policy sees it
  for (int k = 0; k < 3; ++k) writer.AddRecord(Snapshot("alice", 1, "G"));
  EXPECT_EQ(policy.TargetRegion("alice", "obj0"), 'G');
  EXPECT_EQ(policy.recomputations(), 2);
  // and the writer can still open write transactions while the reader's policy is alive
  EXPECT_NO_THROW(writer.AddRecord(Snapshot("alice", 1, "G")));
}

}  // namespace
}  // namespace hitf::memory
