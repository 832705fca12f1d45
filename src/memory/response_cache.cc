#include <ctime>

#include "memory/internal/database.h"
#include "common/enum_table.h"
#include "memory/memory.h"

namespace hitf::memory {
namespace {

const char* const kCacheMigrations[] = {
    R"sql(
CREATE TABLE responses (
  key_hash INTEGER NOT NULL,
  endpoint TEXT NOT NULL,
  model TEXT NOT NULL,
  parameters_json TEXT NOT NULL,
  prompt TEXT NOT NULL,
  reply TEXT NOT NULL,
  created_unix_s INTEGER NOT NULL,
  PRIMARY KEY (endpoint, model, parameters_json, prompt)
) STRICT;
CREATE INDEX responses_by_hash ON responses(key_hash);
)sql",
};
static_assert(std::size(kCacheMigrations) == ResponseCache::kSchemaVersion);

// FNV-1a over the four parts with separators (the full key is compared on every hit)
int64_t KeyHash(const CacheKey& k) {
  uint64_t h = 1469598103934665603ull;
  for (const std::string* part : {&k.endpoint, &k.model, &k.parameters_json, &k.prompt}) {
    for (unsigned char c : *part) h = (h ^ c) * 1099511628211ull;
    h = (h ^ 0xFF) * 1099511628211ull;
  }
  return int64_t(h >> 1);
}

}  // namespace

namespace {
constexpr auto kCacheModeNames =
    MakeEnumTable<CacheMode>({{CacheMode::kOff, "off"}, {CacheMode::kRead, "read"}, {CacheMode::kReadWrite, "readwrite"}});
}  // namespace

CacheMode ParseCacheMode(std::string_view name) { return kCacheModeNames.Parse(name, "--llm-cache-mode", "", "cache mode"); }

std::string_view CacheModeName(CacheMode mode) { return kCacheModeNames.Name(mode); }

struct ResponseCache::Impl {
  CacheMode mode = CacheMode::kOff;
  std::filesystem::path path;
  std::unique_ptr<internal::Database> db;
  int64_t hits = 0, misses = 0;

  void OpenDatabase() {
    const bool writes = mode == CacheMode::kReadWrite;
    auto opened = std::make_unique<internal::Database>();  // kept only once open: a failed open is retried
    opened->Open({path, !writes, writes, true, std::vector<const char*>(std::begin(kCacheMigrations), std::end(kCacheMigrations)),
                 "HITF response cache", "a readwrite run creates it", 0x48495443 /* "HITC" */});
    db = std::move(opened);
  }
};

ResponseCache::ResponseCache(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ResponseCache::ResponseCache(ResponseCache&&) noexcept = default;
ResponseCache& ResponseCache::operator=(ResponseCache&&) noexcept = default;
ResponseCache::~ResponseCache() = default;

ResponseCache ResponseCache::Open(const std::filesystem::path& path, CacheMode mode) {
  auto impl = std::make_unique<Impl>();
  impl->mode = mode;
  impl->path = path;
  // an existing file is checked now; a new one is created by the first reply stored, so a run
  // that stores nothing leaves no file behind
  std::error_code ec;
  if (mode == CacheMode::kRead || (mode == CacheMode::kReadWrite && std::filesystem::exists(path, ec))) {
    impl->OpenDatabase();
  } else if (mode == CacheMode::kReadWrite) {
    // the file will be made later: whether it can be is checked now, before any reply is paid for
    RequireCreatableFile(path, "a response cache");
  }
  return ResponseCache(std::move(impl));
}

CacheMode ResponseCache::mode() const { return impl_->mode; }

std::optional<std::string> ResponseCache::Find(const CacheKey& key) {
  if (!impl_->db) {
    if (impl_->mode != CacheMode::kOff) ++impl_->misses;  // readwrite, nothing stored yet
    return std::nullopt;
  }
  auto q = impl_->db->Sql(
      "SELECT reply FROM responses WHERE key_hash = ? AND endpoint = ? AND model = ? AND parameters_json = ? AND prompt = ?");
  q->Bind(1, KeyHash(key)).Bind(2, key.endpoint).Bind(3, key.model).Bind(4, key.parameters_json).Bind(5, key.prompt);
  if (q->Step()) {
    ++impl_->hits;
    return q->Text(0);
  }
  ++impl_->misses;
  return std::nullopt;
}

void ResponseCache::Put(const CacheKey& key, const std::string& reply) {
  if (impl_->mode != CacheMode::kReadWrite) return;
  if (!impl_->db) impl_->OpenDatabase();
  impl_->db
      ->Sql("INSERT OR REPLACE INTO responses (key_hash, endpoint, model, parameters_json, prompt, reply, created_unix_s)"
            " VALUES (?, ?, ?, ?, ?, ?, ?)")
      ->Bind(1, KeyHash(key))
      .Bind(2, key.endpoint)
      .Bind(3, key.model)
      .Bind(4, key.parameters_json)
      .Bind(5, key.prompt)
      .Bind(6, reply)
      .Bind(7, int64_t(std::time(nullptr)))
      .Run();
}

int64_t ResponseCache::hits() const { return impl_->hits; }
int64_t ResponseCache::misses() const { return impl_->misses; }
int64_t ResponseCache::size() const {
  if (!impl_->db) return 0;
  return std::stoll(impl_->db->Scalar("SELECT count(*) FROM responses").value_or("0"));
}

}  // namespace hitf::memory
