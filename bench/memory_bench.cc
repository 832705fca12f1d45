// The persistent store: snapshot commits and history / freq queries for one user among 50.
#include <unistd.h>

#include <benchmark/benchmark.h>

#include "memory/memory.h"

namespace hitf::memory {
namespace {

constexpr int kUsers = 50;
constexpr int kItemsPerSnapshot = 10;

Record SnapshotFor(const std::string& user, int serial) {
  Record r;
  r.user_id = user;
  r.timestamp_unix_s = 1.7e9 + serial;
  r.episode = "bench";
  for (int i = 0; i < kItemsPerSnapshot; ++i) {
    Item it;
    it.object_name = "object_" + std::to_string(i);
    it.tags = {{"category", "cup"}, {"color", "red"}, {"material", "ceramic"}};
    it.x_m = 0.01 * i;
    it.y_m = 0.02 * i;
    it.z_m = 0.75;
    it.region = "ABCDEFGHI"[(serial + i) % 9];
    r.items.push_back(it);
  }
  return r;
}

// temporary database files of this process, removed at exit
struct TempDbs {
  std::vector<std::filesystem::path> paths;
  std::filesystem::path Make(const std::string& name) {
    auto p = std::filesystem::temp_directory_path() / ("hitf_bench_" + std::to_string(getpid()) + "_" + name + ".db");
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(p.string() + suffix);
    paths.push_back(p);
    return p;
  }
  ~TempDbs() {
    for (const auto& p : paths) {
      for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(p.string() + suffix);
    }
  }
};
TempDbs& Temp() {
  static TempDbs dbs;
  return dbs;
}

// a store with `total_items` items spread evenly over 50 users (built once per size)
const std::filesystem::path& PopulatedDb(int total_items) {
  static std::map<int, std::filesystem::path> built;
  if (auto it = built.find(total_items); it != built.end()) return it->second;
  const auto path = Temp().Make("items" + std::to_string(total_items));
  Store s = Store::Open(path);
  for (int u = 0; u < kUsers; ++u) s.AddUser({"user" + std::to_string(u), "User " + std::to_string(u)});
  for (int k = 0; k < total_items / kItemsPerSnapshot; ++k) s.AddRecord(SnapshotFor("user" + std::to_string(k % kUsers), k));
  return built[total_items] = path;
}

void BM_Store_SnapshotCommit10Items(benchmark::State& state) {
  Store s = Store::Open(Temp().Make("commit"));
  s.AddUser({"alice", "Alice"});
  int serial = 0;
  const Record r = SnapshotFor("alice", 0);
  for (auto _ : state) benchmark::DoNotOptimize(s.AddRecord(r));
  serial += int(state.iterations());
  state.SetItemsProcessed(state.iterations());
  state.counters["commits_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Store_SnapshotCommit10Items)->MinTime(2.0)->UseRealTime();

void BM_Store_Frequency(benchmark::State& state) {
  Store s = Store::Open(PopulatedDb(int(state.range(0))), {true, false, false});
  for (auto _ : state) benchmark::DoNotOptimize(s.Frequency("user7"));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Store_Frequency)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMicrosecond);

void BM_Store_History(benchmark::State& state) {
  Store s = Store::Open(PopulatedDb(int(state.range(0))), {true, false, false});
  for (auto _ : state) benchmark::DoNotOptimize(s.History("user7"));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Store_History)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMicrosecond);

void BM_Store_Summarize(benchmark::State& state) {
  Store s = Store::Open(PopulatedDb(int(state.range(0))), {true, false, false});
  for (auto _ : state) benchmark::DoNotOptimize(s.Summarize("user7"));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Store_Summarize)->Arg(100000)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace hitf::memory
