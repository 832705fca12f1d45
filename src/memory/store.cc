#include <algorithm>
#include <cstring>
#include <ctime>
#include <iomanip>
#include <sstream>

#include "memory/internal/database.h"
#include "common/enum_table.h"
#include "memory/memory.h"

namespace hitf::memory {
namespace {

using internal::SqliteError;
using internal::Transaction;
using internal::Statement;

// Forward migrations: kMigrations[i] takes schema version i to i + 1.
const char* const kMigrations[] = {
    // v1: Users -> Records -> Items, Templates
    R"sql(
CREATE TABLE users (
  user_id TEXT PRIMARY KEY NOT NULL CHECK (length(user_id) > 0),
  display_name TEXT NOT NULL,
  created_unix_s INTEGER NOT NULL,
  consent_history INTEGER NOT NULL DEFAULT 1 CHECK (consent_history IN (0, 1)),
  consent_biometric INTEGER NOT NULL DEFAULT 0 CHECK (consent_biometric IN (0, 1))
) STRICT;
CREATE TABLE records (
  record_id INTEGER PRIMARY KEY AUTOINCREMENT,  -- ids are never reused, even after forget
  user_id TEXT NOT NULL REFERENCES users(user_id) ON DELETE CASCADE,
  timestamp_unix_s REAL NOT NULL,
  action_type TEXT NOT NULL CHECK (action_type IN ('scene_snapshot', 'placement', 'robot_action', 'rating')),
  episode TEXT NOT NULL DEFAULT '',
  task TEXT NOT NULL DEFAULT '',
  target TEXT NOT NULL DEFAULT '',
  status TEXT NOT NULL DEFAULT '',
  latency_s REAL,
  item_count INTEGER NOT NULL CHECK (item_count >= 0)
) STRICT;
CREATE INDEX records_by_user ON records(user_id, action_type, record_id, timestamp_unix_s);
CREATE TABLE items (
  item_id INTEGER PRIMARY KEY,
  record_id INTEGER NOT NULL REFERENCES records(record_id) ON DELETE CASCADE,
  object_name TEXT NOT NULL,
  tags_json TEXT NOT NULL CHECK (json_valid(tags_json)),
  x_m REAL NOT NULL,
  y_m REAL NOT NULL,
  z_m REAL NOT NULL,
  region TEXT CHECK (region IS NULL OR length(region) = 1),
  bbox_json TEXT CHECK (bbox_json IS NULL OR json_valid(bbox_json))
) STRICT;
CREATE INDEX items_by_record ON items(record_id, object_name, region);
CREATE TABLE templates (
  template_id INTEGER PRIMARY KEY,
  user_id TEXT NOT NULL REFERENCES users(user_id) ON DELETE CASCADE,
  embedding BLOB NOT NULL,
  model TEXT NOT NULL,
  created_unix_s INTEGER NOT NULL
) STRICT;
CREATE INDEX templates_by_user ON templates(user_id, created_unix_s);
-- consent is enforced by the database too: no template without biometric consent, and
-- withdrawing consent deletes the templates
CREATE TRIGGER templates_need_consent BEFORE INSERT ON templates
  WHEN (SELECT consent_biometric FROM users WHERE user_id = NEW.user_id) IS NOT 1
  BEGIN SELECT RAISE(ABORT, 'no biometric consent'); END;
CREATE TRIGGER templates_follow_consent AFTER UPDATE OF consent_biometric ON users
  WHEN NEW.consent_biometric = 0
  BEGIN DELETE FROM templates WHERE user_id = NEW.user_id; END;
-- history is append-only: records and items are facts; they go only with their user (forget)
CREATE TRIGGER records_append_only BEFORE DELETE ON records
  WHEN EXISTS (SELECT 1 FROM users WHERE user_id = OLD.user_id)
  BEGIN SELECT RAISE(ABORT, 'records are append-only (forget the user to delete them)'); END;
CREATE TRIGGER items_append_only BEFORE DELETE ON items
  WHEN EXISTS (SELECT 1 FROM records WHERE record_id = OLD.record_id)
  BEGIN SELECT RAISE(ABORT, 'items are append-only (forget the user to delete them)'); END;
CREATE TRIGGER records_immutable BEFORE UPDATE ON records
  BEGIN SELECT RAISE(ABORT, 'records are immutable'); END;
CREATE TRIGGER items_immutable BEFORE UPDATE ON items
  BEGIN SELECT RAISE(ABORT, 'items are immutable'); END;
-- freq(i, r) per user, updated by Store::AddRecord in the snapshot's own transaction (exact,
-- because history is append-only); it goes with its user
CREATE TABLE region_counts (
  user_id TEXT NOT NULL REFERENCES users(user_id) ON DELETE CASCADE,
  object_name TEXT NOT NULL,
  region TEXT NOT NULL,
  count INTEGER NOT NULL,
  last_record_id INTEGER NOT NULL,
  last_seen_unix_s REAL NOT NULL,
  PRIMARY KEY (user_id, object_name, region)
) STRICT, WITHOUT ROWID;
)sql",
};
static_assert(std::size(kMigrations) == Store::kSchemaVersion, "one migration per schema version");

int64_t NowUnix() { return int64_t(std::time(nullptr)); }

[[noreturn]] void Corrupt(const std::filesystem::path& db, const std::string& field, const std::string& what) {
  throw InputError(db.string(), field, "database is corrupt: " + what);
}

char RegionFromText(const std::string& text, const std::filesystem::path& db) {
  if (text.size() != 1) Corrupt(db, "region", "a stored region is not one letter");
  return text[0];
}

std::array<double, 4> BboxFromJson(const std::string& text, const std::filesystem::path& db) {
  try {
    return nlohmann::json::parse(text).get<std::array<double, 4>>();
  } catch (const nlohmann::json::exception&) {
    Corrupt(db, "items.bbox_json", "a stored box is not four numbers");
  }
}

// tags as stored JSON; names and values must be valid UTF-8 (they are read back verbatim)
std::string TagsToJson(const std::map<std::string, std::string>& tags, const std::filesystem::path& db) {
  try {
    return nlohmann::json(tags).dump();  // strict: bad bytes are refused, never rewritten
  } catch (const nlohmann::json::exception&) {
    throw InputError(db.string(), "items.tags", "tag names and values must be valid UTF-8");
  }
}

// the stored tags object; the store writes an object of strings, so anything else means the
// file was damaged in a way the page checks could not see
std::map<std::string, std::string> TagsFromJson(const std::string& text, const std::filesystem::path& db) {
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    return j.get<std::map<std::string, std::string>>();
  } catch (const nlohmann::json::exception&) {
    Corrupt(db, "items.tags_json", "a stored tags value is not a JSON object of strings");
  }
}

}  // namespace

nlohmann::json RecordJson(const Record& r) {
  nlohmann::json jr = {{"record_id", r.record_id}, {"user_id", r.user_id}, {"timestamp_unix_s", r.timestamp_unix_s},
                       {"action_type", ActionTypeName(r.action_type)}, {"episode", r.episode},
                       {"task", r.task}, {"target", r.target}, {"status", r.status}};
  jr["latency_s"] = r.latency_s ? nlohmann::json(*r.latency_s) : nlohmann::json();
  jr["items"] = nlohmann::json::array();
  for (const Item& it : r.items) {
    jr["items"].push_back({{"object_name", it.object_name},
                           {"tags", it.tags},
                           {"position_m", {it.x_m, it.y_m, it.z_m}},
                           {"region", it.region ? std::string(1, it.region) : std::string()},
                           {"bbox_px", it.bbox_px ? nlohmann::json(*it.bbox_px) : nlohmann::json()}});
  }
  return jr;
}

constexpr auto kActionTypeNames = MakeEnumTable<ActionType>({{ActionType::kSceneSnapshot, "scene_snapshot"},
                                                              {ActionType::kPlacement, "placement"},
                                                              {ActionType::kRobotAction, "robot_action"},
                                                              {ActionType::kRating, "rating"}});

std::string_view ActionTypeName(ActionType type) { return kActionTypeNames.Name(type); }

ActionType ParseActionType(std::string_view name) { return kActionTypeNames.Parse(name, "action_type", "", "action type"); }

struct Store::Impl {
  std::filesystem::path path;
  bool read_only = false;
  int64_t max_template_age_s = 0;
  internal::Database db;
  internal::ScopedStatement Sql(std::string_view sql) { return db.Sql(sql); }
  [[noreturn]] void Fail(const std::string& field, const std::string& reason) const {
    throw InputError(path.string(), field, reason);
  }
  void RequireWritable() const {
    if (read_only) throw std::logic_error("store " + path.string() + " was opened read-only");
  }
  void RequireUser(std::string_view user_id) {
    auto s_use = Sql("SELECT 1 FROM users WHERE user_id = ?");
    Statement& s = *s_use;
    s.Bind(1, user_id);
    if (!s.Step()) Fail("user", "no user '" + std::string(user_id) + "'");
  }
  std::vector<Item> ItemsOf(int64_t record_id) {
    auto s_use = Sql(
        "SELECT object_name, tags_json, x_m, y_m, z_m, region, bbox_json FROM items WHERE record_id = ? ORDER BY item_id");
    Statement& s = *s_use;
    s.Bind(1, record_id);
    std::vector<Item> items;
    while (s.Step()) {
      Item it;
      it.object_name = s.Text(0);
      it.tags = TagsFromJson(s.Text(1), path);
      it.x_m = s.Real(2);
      it.y_m = s.Real(3);
      it.z_m = s.Real(4);
      if (!s.IsNull(5)) it.region = RegionFromText(s.Text(5), path);
      if (!s.IsNull(6)) it.bbox_px = BboxFromJson(s.Text(6), path);
      items.push_back(std::move(it));
    }
    return items;
  }
};

Store::Store(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Store::Store(Store&&) noexcept = default;
Store& Store::operator=(Store&&) noexcept = default;
Store::~Store() = default;
const std::filesystem::path& Store::path() const { return impl_->path; }

Store Store::Open(const std::filesystem::path& path, const StoreOptions& options) {
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->read_only = options.read_only;
  impl->max_template_age_s = options.max_template_age_s;
  impl->db.Open({path, options.read_only, options.create, options.verify,
                  std::vector<const char*>(std::begin(kMigrations), std::end(kMigrations)), "HITF store",
                  "create one with `hitf db --db " + path.string() + " init`", 0x48495446 /* "HITF" */});
  Store store(std::move(impl));
  if (!options.read_only && options.max_template_age_s > 0) {
    store.PurgeTemplatesOlderThan(options.max_template_age_s, NowUnix());
  }
  return store;
}

void Store::AddUser(User user) {
  impl_->RequireWritable();
  if (user.user_id.empty()) impl_->Fail("user_id", "must not be empty");
  // ids and names are text: they are printed and exported as JSON
  if (!IsValidUtf8(user.user_id)) impl_->Fail("user_id", "is not valid UTF-8");
  if (!IsValidUtf8(user.display_name)) impl_->Fail("display_name", "is not valid UTF-8");
  if (FindUser(user.user_id)) impl_->Fail("user", "user '" + user.user_id + "' already exists");
  if (user.created_unix_s == 0) user.created_unix_s = NowUnix();
  impl_->Sql("INSERT INTO users (user_id, display_name, created_unix_s, consent_history, consent_biometric) VALUES (?, ?, ?, ?, ?)")
      ->Bind(1, user.user_id)
      .Bind(2, user.display_name)
      .Bind(3, user.created_unix_s)
      .Bind(4, int64_t(user.consent_history))
      .Bind(5, int64_t(user.consent_biometric))
      .Run();
}

bool Store::EnsureUser(const std::string& user_id, const std::string& display_name) {
  if (FindUser(user_id)) return false;
  AddUser({user_id, display_name, 0, true, false});
  return true;
}

std::optional<User> Store::FindUser(std::string_view user_id) const {
  auto s_use = impl_->Sql(
      "SELECT user_id, display_name, created_unix_s, consent_history, consent_biometric FROM users WHERE user_id = ?");
  Statement& s = *s_use;
  s.Bind(1, user_id);
  if (!s.Step()) return std::nullopt;
  return User{s.Text(0), s.Text(1), s.Int(2), s.Int(3) != 0, s.Int(4) != 0};
}

User Store::GetUser(std::string_view user_id) const {
  auto u = FindUser(user_id);
  if (!u) impl_->Fail("user", "no user '" + std::string(user_id) + "'");
  return *u;
}

std::vector<User> Store::Users() const {
  auto s_use = impl_->Sql(
      "SELECT user_id, display_name, created_unix_s, consent_history, consent_biometric FROM users ORDER BY user_id");
  Statement& s = *s_use;
  std::vector<User> out;
  while (s.Step()) out.push_back({s.Text(0), s.Text(1), s.Int(2), s.Int(3) != 0, s.Int(4) != 0});
  return out;
}

void Store::SetConsent(std::string_view user_id, bool history, bool biometric) {
  impl_->RequireWritable();
  impl_->RequireUser(user_id);
  impl_->Sql("UPDATE users SET consent_history = ?, consent_biometric = ? WHERE user_id = ?")
      ->Bind(1, int64_t(history))
      .Bind(2, int64_t(biometric))
      .Bind(3, user_id)
      .Run();
}

std::optional<int64_t> Store::AddRecord(const Record& record) {
  impl_->RequireWritable();
  const User user = GetUser(record.user_id);
  if (!user.consent_history) return std::nullopt;
  Transaction tx = impl_->db.Begin();
  auto r_use = impl_->Sql(
      "INSERT INTO records (user_id, timestamp_unix_s, action_type, episode, task, target, status, latency_s, item_count)"
      " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)");
  Statement& r = *r_use;
  r.Bind(1, record.user_id)
      .Bind(2, record.timestamp_unix_s)
      .Bind(3, ActionTypeName(record.action_type))
      .Bind(4, record.episode)
      .Bind(5, record.task)
      .Bind(6, record.target)
      .Bind(7, record.status)
      .Bind(9, int64_t(record.items.size()));
  if (record.latency_s) r.Bind(8, *record.latency_s);
  r.Run();
  const int64_t id = sqlite3_last_insert_rowid(impl_->db.handle());
  for (const Item& item : record.items) {
    auto s_use = impl_->Sql(
        "INSERT INTO items (record_id, object_name, tags_json, x_m, y_m, z_m, region, bbox_json) VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
    Statement& s = *s_use;
    s.Bind(1, id).Bind(2, item.object_name).Bind(3, TagsToJson(item.tags, impl_->path));
    s.Bind(4, item.x_m).Bind(5, item.y_m).Bind(6, item.z_m);
    if (item.region) s.Bind(7, std::string_view(&item.region, 1));
    if (item.bbox_px) s.Bind(8, nlohmann::json(*item.bbox_px).dump());
    s.Run();
  }
  if (record.action_type == ActionType::kSceneSnapshot) {
    impl_->Sql(
             "INSERT INTO region_counts (user_id, object_name, region, count, last_record_id, last_seen_unix_s)"
             " SELECT ?1, object_name, region, count(*), ?2, ?3 FROM items WHERE record_id = ?2 AND region IS NOT NULL"
             " GROUP BY object_name, region"
             " ON CONFLICT (user_id, object_name, region) DO UPDATE SET count = count + excluded.count,"
             " last_record_id = max(last_record_id, excluded.last_record_id),"
             " last_seen_unix_s = max(last_seen_unix_s, excluded.last_seen_unix_s)")
        ->Bind(1, record.user_id)
        .Bind(2, id)
        .Bind(3, record.timestamp_unix_s)
        .Run();
  }
  tx.Commit();
  return id;
}

std::vector<Record> Store::History(std::string_view user_id, ActionType type, size_t limit) const {
  impl_->RequireUser(user_id);
  auto s_use = impl_->Sql(
      "SELECT record_id, user_id, timestamp_unix_s, action_type, episode, task, target, status, latency_s FROM records"
      " WHERE user_id = ? AND action_type = ? ORDER BY record_id DESC LIMIT ?");
  Statement& s = *s_use;
  s.Bind(1, user_id).Bind(2, ActionTypeName(type)).Bind(3, limit ? int64_t(limit) : int64_t(-1));
  std::vector<Record> out;
  while (s.Step()) {
    Record r;
    r.record_id = s.Int(0);
    r.user_id = s.Text(1);
    r.timestamp_unix_s = s.Real(2);
    r.action_type = ParseActionType(s.Text(3));
    r.episode = s.Text(4);
    r.task = s.Text(5);
    r.target = s.Text(6);
    r.status = s.Text(7);
    if (!s.IsNull(8)) r.latency_s = s.Real(8);
    out.push_back(std::move(r));
  }
  std::reverse(out.begin(), out.end());
  for (Record& r : out) r.items = impl_->ItemsOf(r.record_id);
  return out;
}

RegionFrequency Store::Frequency(std::string_view user_id) const {
  impl_->RequireUser(user_id);
  auto s_use = impl_->Sql(
      "SELECT object_name, region, count, last_record_id, last_seen_unix_s FROM region_counts WHERE user_id = ?");
  Statement& s = *s_use;
  s.Bind(1, user_id);
  RegionFrequency freq;
  while (s.Step()) {
    freq[s.Text(0)].push_back({RegionFromText(s.Text(1), impl_->path), int(s.Int(2)), s.Real(4), s.Int(3)});
  }
  for (auto& [name, regions] : freq) {
    std::sort(regions.begin(), regions.end(), [](const RegionCount& a, const RegionCount& b) {
      if (a.count != b.count) return a.count > b.count;
      if (a.last_record_id != b.last_record_id) return a.last_record_id > b.last_record_id;
      return a.region < b.region;
    });
  }
  return freq;
}

int64_t Store::LatestSnapshotId(std::string_view user_id) const {
  auto s_use = impl_->Sql(
      "SELECT coalesce(max(record_id), 0) FROM records WHERE user_id = ? AND action_type = 'scene_snapshot'");
  Statement& s = *s_use;
  s.Bind(1, user_id);
  s.Step();
  return s.Int(0);
}

HistorySummary Store::Summarize(std::string_view user_id, size_t max_objects) const {
  const RegionFrequency freq = Frequency(user_id);
  // per object: sightings, and tags and time of the latest sighting (SQLite takes the bare
  // columns from the row holding max(record_id))
  auto s_use = impl_->Sql(
      "SELECT i.object_name, count(*), max(r.record_id), r.timestamp_unix_s, i.tags_json"
      " FROM records r JOIN items i ON i.record_id = r.record_id"
      " WHERE r.user_id = ? AND r.action_type = 'scene_snapshot'"
      " GROUP BY i.object_name ORDER BY max(r.record_id) DESC, i.object_name");
  Statement& s = *s_use;
  s.Bind(1, user_id);
  HistorySummary out;
  while (s.Step()) {
    if (out.objects.size() >= max_objects) {
      ++out.omitted_objects;
      continue;
    }
    ObjectSummary o;
    o.object_name = s.Text(0);
    o.sightings = int(s.Int(1));
    o.last_seen_unix_s = s.Real(3);
    o.tags = TagsFromJson(s.Text(4), impl_->path);
    if (auto it = freq.find(o.object_name); it != freq.end() && !it->second.empty()) {
      o.regions = it->second;
      o.modal_region = o.regions.front().region;
      o.modal_count = o.regions.front().count;
    }
    out.objects.push_back(std::move(o));
  }
  return out;
}

std::optional<int64_t> Store::AddTemplate(std::string_view user_id, const std::vector<float>& embedding,
                                          std::string_view model) {
  impl_->RequireWritable();
  const User user = GetUser(user_id);
  if (!user.consent_biometric) return std::nullopt;
  if (embedding.empty()) impl_->Fail("embedding", "must not be empty");
  impl_->Sql("INSERT INTO templates (user_id, embedding, model, created_unix_s) VALUES (?, ?, ?, ?)")
      ->Bind(1, user_id)
      .BindBlob(2, embedding.data(), embedding.size() * sizeof(float))
      .Bind(3, model)
      .Bind(4, NowUnix())
      .Run();
  return sqlite3_last_insert_rowid(impl_->db.handle());
}

std::vector<Template> Store::Templates(std::string_view user_id) const {
  impl_->RequireUser(user_id);
  auto s_use = impl_->Sql(
      "SELECT template_id, user_id, embedding, model, created_unix_s FROM templates WHERE user_id = ?"
      " AND created_unix_s >= ? ORDER BY template_id");
  Statement& s = *s_use;
  s.Bind(1, user_id).Bind(2, impl_->max_template_age_s > 0 ? NowUnix() - impl_->max_template_age_s : int64_t(INT64_MIN));
  std::vector<Template> out;
  while (s.Step()) {
    Template t;
    t.template_id = s.Int(0);
    t.user_id = s.Text(1);
    const auto blob = s.Blob(2);
    t.embedding.resize(blob.size() / sizeof(float));
    std::memcpy(t.embedding.data(), blob.data(), t.embedding.size() * sizeof(float));
    t.model = s.Text(3);
    t.created_unix_s = s.Int(4);
    out.push_back(std::move(t));
  }
  return out;
}

int64_t Store::PurgeTemplatesOlderThan(int64_t max_age_s, int64_t now_unix_s) {
  impl_->RequireWritable();
  impl_->Sql("DELETE FROM templates WHERE created_unix_s < ?")->Bind(1, now_unix_s - max_age_s).Run();
  return sqlite3_changes(impl_->db.handle());
}

bool Store::Forget(std::string_view user_id) {
  impl_->RequireWritable();
  Transaction tx = impl_->db.Begin();
  impl_->Sql("DELETE FROM users WHERE user_id = ?")->Bind(1, user_id).Run();  // cascades
  const bool existed = sqlite3_changes(impl_->db.handle()) > 0;
  tx.Commit();
  return existed;
}

nlohmann::json Store::ExportUser(std::string_view user_id) const {
  const User u = GetUser(user_id);
  nlohmann::json j;
  j["user"] = {{"user_id", u.user_id},
               {"display_name", u.display_name},
               {"created_unix_s", u.created_unix_s},
               {"consent_history", u.consent_history},
               {"consent_biometric", u.consent_biometric}};
  j["records"] = nlohmann::json::array();
  for (ActionType t : {ActionType::kSceneSnapshot, ActionType::kPlacement, ActionType::kRobotAction, ActionType::kRating}) {
    for (const Record& r : History(user_id, t)) j["records"].push_back(RecordJson(r));
  }
  std::sort(j["records"].begin(), j["records"].end(),
            [](const nlohmann::json& a, const nlohmann::json& b) { return a["record_id"] < b["record_id"]; });
  j["templates"] = nlohmann::json::array();
  for (const Template& t : Templates(user_id)) {
    j["templates"].push_back({{"template_id", t.template_id}, {"model", t.model}, {"dimensions", t.embedding.size()},
                              {"created_unix_s", t.created_unix_s}});
  }
  return j;
}

StoreStats Store::Stats() const {
  StoreStats st;
  auto count = [&](const char* sql) {
    auto s_use = impl_->Sql(sql);
    Statement& s = *s_use;
    s.Step();
    return s.Int(0);
  };
  st.users = count("SELECT count(*) FROM users");
  st.records = count("SELECT count(*) FROM records");
  st.items = count("SELECT count(*) FROM items");
  st.templates = count("SELECT count(*) FROM templates");
  st.schema_version = int(count("PRAGMA user_version"));
  std::error_code ec;
  st.file_bytes = int64_t(std::filesystem::file_size(impl_->path, ec));
  return st;
}

}  // namespace hitf::memory
