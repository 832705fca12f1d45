// hitf_memory: the short-term exchange cache (α, the role of the ROS Parameter Server), the
// per-episode object memory, the persistent per-user store (β: Users -> Records -> Items, plus
// identity Templates, in SQLite), and the history-driven placement policy. Independent of MuJoCo.
//
// Threading: ExchangeCache is thread-safe. ObjectMemory, Store and HistoryPolicy are used from one
// thread at a time; open one Store per thread (SQLite connections in WAL mode read while another
// connection writes).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/common.h"

namespace hitf::memory {

// ---------------------------------------------------------------------------------------------
// α: the exchange cache

/// Keys of the paper's exchange (the task namespace that ResetTask clears).
namespace keys {
inline constexpr char kSceneInitial[] = "/hitf/scene/initial";      // O_initial snapshot
inline constexpr char kSceneEvent[] = "/hitf/scene/event";          // latest O_new / O_moved / I_changed
inline constexpr char kActiveUser[] = "/identity/active_user";  // confirmed user id (survives task resets)
inline constexpr char kRecommend[] = "/recommend";                  // trigger: 1 = decide now
inline constexpr char kRecommendedPositionFlag[] = "/recommended_position_flag";  // 1 = answer ready
inline constexpr char kPlacementPrompt[] = "/placement_prompt";
inline constexpr char kRecommendedPosition[] = "/recommended_position";
}  // namespace keys

/// A typed-getter failure: the key is absent or holds another JSON type.
class CacheError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A hierarchical, namespaced key -> JSON store. Keys are absolute slash paths of segments made of
/// letters, digits, '_' and '-' ("/hitf/scene/initial"); anything else is std::invalid_argument.
/// Every mutation bumps a version counter that readers can poll or wait on. Thread-safe.
class ExchangeCache {
 public:
  void Set(std::string_view key, nlohmann::json value);
  std::optional<nlohmann::json> Get(std::string_view key) const;
  bool Has(std::string_view key) const;
  /// Returns whether the key existed.
  bool Erase(std::string_view key);
  /// Keys equal to `prefix` or below it ("/hitf" lists "/hitf/x" but not "/hitfx"); "/" lists all.
  std::vector<std::string> List(std::string_view prefix = "/") const;
  /// Erases the keys List(prefix) returns; returns how many.
  size_t ErasePrefix(std::string_view prefix);

  /// Typed getters; throw CacheError naming the key and what was found.
  std::string GetString(std::string_view key) const;
  double GetNumber(std::string_view key) const;
  int64_t GetInteger(std::string_view key) const;
  bool GetBool(std::string_view key) const;

  /// Atomic test-and-set: if the key's value equals `expected` (an absent key equals null), sets
  /// it to `desired` and returns true; otherwise changes nothing and returns false.
  bool CompareAndSet(std::string_view key, const nlohmann::json& expected, nlohmann::json desired);

  /// The version after the latest mutation (0 for a new cache).
  uint64_t version() const;
  /// The version at which `key` last changed; 0 if it was never set.
  uint64_t VersionOf(std::string_view key) const;
  /// Blocks until version() > `since` or `timeout` passes; returns version().
  uint64_t WaitForChange(uint64_t since, std::chrono::milliseconds timeout) const;

  /// Task reset: erases the task namespace ("/hitf/..." and the four control keys); other keys,
  /// such as the confirmed user (keys::kActiveUser) and configuration, stay.
  void ResetTask();
  /// The whole cache as nested JSON objects (one level per path segment) / as YAML.
  nlohmann::json DumpJson() const;
  std::string DumpYaml() const;

 private:
  struct Entry {
    nlohmann::json value;
    uint64_t version = 0;
  };
  void SetLocked(const std::string& key, nlohmann::json value);
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::map<std::string, Entry> entries_;
  std::map<std::string, uint64_t> erased_;  // key -> version of its erasure (for VersionOf)
  uint64_t version_ = 0;
};

/// One sighting of a labelled object (simulated time, and whatever the observer records).
struct Sighting {
  double time_s = 0;
  nlohmann::json data;
};

/// The per-episode object memory with the paper's is_new semantics: a label is new only at its
/// first sighting in the episode; later sightings append.
class ObjectMemory {
 public:
  /// Records a sighting; returns true (is_new) only for the label's first sighting.
  bool Observe(std::string_view label, Sighting sighting);
  bool Contains(std::string_view label) const;
  /// Sightings of a label in order (empty if never seen).
  const std::vector<Sighting>& Sightings(std::string_view label) const;
  std::vector<std::string> Labels() const;
  size_t size() const { return sightings_.size(); }
  /// Forgets everything (a new episode).
  void Clear() { sightings_.clear(); }

 private:
  std::map<std::string, std::vector<Sighting>, std::less<>> sightings_;
};

// ---------------------------------------------------------------------------------------------
// β: the persistent store

/// What a record is about.
enum class ActionType { kSceneSnapshot, kPlacement, kRobotAction, kRating };
/// "scene_snapshot" | "placement" | "robot_action" | "rating".
std::string_view ActionTypeName(ActionType type);
/// Throws InputError for an unknown name.
ActionType ParseActionType(std::string_view name);

/// A user. Consent flags: `consent_history` allows storing records; `consent_biometric` allows
/// identity templates (without it none is ever stored).
struct User {
  std::string user_id, display_name;
  int64_t created_unix_s = 0;
  bool consent_history = true;
  bool consent_biometric = false;
};

/// One object in a record: name, attribute tags, position (world frame, metres), desk region
/// letter (0 when off the desk or unknown) and image box (pixels u0, v0, u1, v1; optional).
struct Item {
  std::string object_name;
  std::map<std::string, std::string> tags;
  double x_m = 0, y_m = 0, z_m = 0;
  char region = 0;
  std::optional<std::array<double, 4>> bbox_px;
};

/// One record of a user's history with its items.
struct Record {
  int64_t record_id = 0;  // assigned by the store
  std::string user_id;
  double timestamp_unix_s = 0;
  ActionType action_type = ActionType::kSceneSnapshot;
  std::string episode;
  std::string task, target, status;  // outcome fields ("" when not applicable)
  std::optional<double> latency_s;
  std::vector<Item> items;
};

/// An identity template (face embedding).
struct Template {
  int64_t template_id = 0;
  std::string user_id;
  std::vector<float> embedding;
  std::string model;
  int64_t created_unix_s = 0;
};

/// freq(i, r) for one item and region, with when it was last seen there.
struct RegionCount {
  char region = 0;
  int count = 0;
  double last_seen_unix_s = 0;
  int64_t last_record_id = 0;
};
/// object name -> its regions, most frequent first (ties: most recent first).
using RegionFrequency = std::map<std::string, std::vector<RegionCount>>;

/// One object of a user's history, as data (no prompt text: reasoning formats it once for every
/// backend).
struct ObjectSummary {
  std::string object_name;
  std::map<std::string, std::string> tags;  // from its latest sighting
  std::vector<RegionCount> regions;         // every desk region it was seen in, most frequent first
  char modal_region = 0;                    // regions.front(), or 0 when never seen in a region
  int modal_count = 0, sightings = 0;
  double last_seen_unix_s = 0;
};

/// A user's history per object, the most recently seen first; `max_objects` caps it.
struct HistorySummary {
  std::vector<ObjectSummary> objects;
  size_t omitted_objects = 0;  // objects left out by the cap
};

/// Counts for `hitf db stats`.
struct StoreStats {
  int64_t users = 0, records = 0, items = 0, templates = 0;
  int schema_version = 0;
  int64_t file_bytes = 0;
};

/// How to open a store.
struct StoreOptions {
  bool read_only = false;  // read-only: the file is never modified (and must exist)
  bool create = true;      // create the file when absent (ignored when read_only)
  bool verify = true;      // run PRAGMA quick_check on open (catches corrupt and truncated files)
  /// Maximum identity-template age in seconds (0: no limit). Older templates are never returned,
  /// and a writable open deletes them.
  int64_t max_template_age_s = 0;
};

/// A record (with its items) as JSON, the form `hitf db` prints and exports.
nlohmann::json RecordJson(const Record& record);

/// The persistent per-user store: SQLite with foreign keys on, WAL, synchronous=NORMAL, schema
/// version in user_version with forward migrations. History is append-only (records and items
/// go only with their user), so the per-user freq(i, r) counts kept beside them stay exact. Bad input (not a database, corrupt,
/// truncated, newer schema, unknown user) throws InputError naming the file; the file is left
/// unchanged. Every write is one transaction: a record is stored with all its items or not at
/// all. Move-only; one thread at a time.
class Store {
 public:
  /// The schema version this build writes.
  static constexpr int kSchemaVersion = 1;

  static Store Open(const std::filesystem::path& path, const StoreOptions& options = {});
  Store(Store&&) noexcept;
  Store& operator=(Store&&) noexcept;
  ~Store();

  const std::filesystem::path& path() const;

  /// Adds a user (InputError if the id exists or is empty); `created_unix_s` 0 means now.
  void AddUser(User user);
  /// Adds the user if absent; returns whether it was added.
  bool EnsureUser(const std::string& user_id, const std::string& display_name);
  std::optional<User> FindUser(std::string_view user_id) const;
  /// Throws InputError naming the user and the file when absent.
  User GetUser(std::string_view user_id) const;
  std::vector<User> Users() const;
  /// Sets the consent flags; withdrawing biometric consent deletes the user's templates.
  void SetConsent(std::string_view user_id, bool history, bool biometric);

  /// Stores a record with its items atomically and returns its id. Throws InputError for an
  /// unknown user; returns std::nullopt (storing nothing) when the user withheld history consent.
  std::optional<int64_t> AddRecord(const Record& record);
  /// A user's records of one type, oldest first, with their items (all post-change snapshots by
  /// default). `limit` 0 = all; otherwise the newest `limit`.
  std::vector<Record> History(std::string_view user_id, ActionType type = ActionType::kSceneSnapshot,
                              size_t limit = 0) const;
  /// freq(i, r) over the user's snapshot items that lie in a region (an indexed read of the
  /// counts the database maintains).
  RegionFrequency Frequency(std::string_view user_id) const;
  /// The id of the user's newest snapshot record (0 when none): a cheap change marker.
  int64_t LatestSnapshotId(std::string_view user_id) const;
  /// The user's history per object (tags, regions with counts, sightings), most recent first, at
  /// most `max_objects` of them. Data only: the prompt's text is reasoning's to write.
  HistorySummary Summarize(std::string_view user_id, size_t max_objects = std::numeric_limits<size_t>::max()) const;

  /// Stores a template; returns std::nullopt (storing nothing) without biometric consent.
  std::optional<int64_t> AddTemplate(std::string_view user_id, const std::vector<float>& embedding,
                                     std::string_view model);
  std::vector<Template> Templates(std::string_view user_id) const;
  /// Deletes templates created more than `max_age_s` before `now_unix_s`; returns how many.
  int64_t PurgeTemplatesOlderThan(int64_t max_age_s, int64_t now_unix_s);

  /// Deletes the user with all their records, items and templates in one transaction; returns
  /// whether the user existed.
  bool Forget(std::string_view user_id);
  /// Everything stored about a user as JSON (user, records with items, template metadata).
  nlohmann::json ExportUser(std::string_view user_id) const;
  StoreStats Stats() const;

 private:
  struct Impl;
  explicit Store(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// ---------------------------------------------------------------------------------------------
// The LLM response cache

/// How a response cache is used: off (never read or written), read (answers from the cache, no
/// new entries), readwrite (answers from the cache; new replies are stored).
enum class CacheMode { kOff, kRead, kReadWrite };
/// "off" | "read" | "readwrite"; throws InputError otherwise.
CacheMode ParseCacheMode(std::string_view name);
/// "off" | "read" | "readwrite".
std::string_view CacheModeName(CacheMode mode);

/// What identifies a reply: the endpoint, the model, the request parameters (canonical JSON) and
/// the prompt. Two requests hit the same entry only if all four are equal, byte for byte.
struct CacheKey {
  std::string endpoint, model, parameters_json, prompt;
};

/// A persistent cache of LLM replies (SQLite, its own file), so reruns of an ablation are
/// deterministic and free. Entries are looked up by a 64-bit hash of the key and then compared
/// in full, so a hash collision can never return another prompt's reply. Bad files are refused
/// like the Store's (InputError naming the file). One thread at a time.
class ResponseCache {
 public:
  static constexpr int kSchemaVersion = 1;
  /// Opens the cache file (InputError for a bad one); kOff opens nothing, and kReadWrite creates
  /// a missing file only when the first reply is stored.
  static ResponseCache Open(const std::filesystem::path& path, CacheMode mode);
  ResponseCache(ResponseCache&&) noexcept;
  ResponseCache& operator=(ResponseCache&&) noexcept;
  ~ResponseCache();

  CacheMode mode() const;
  /// The stored reply; std::nullopt on a miss or when the mode is kOff.
  std::optional<std::string> Find(const CacheKey& key);
  /// Stores a reply (kReadWrite only; a no-op otherwise); an existing entry is replaced.
  void Put(const CacheKey& key, const std::string& reply);
  int64_t hits() const;
  int64_t misses() const;
  int64_t size() const;

 private:
  struct Impl;
  explicit ResponseCache(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// ---------------------------------------------------------------------------------------------
// The history-driven placement policy

/// For a user, r_i* = argmax_r freq(i, r) per item, ties broken by the most recent sighting (then
/// by letter). Cached per user; the cache is dropped when the active user changes or a new
/// snapshot for that user lands in the store.
class HistoryPolicy {
 public:
  explicit HistoryPolicy(const Store& store) : store_(store) {}
  /// The target region of `object_name` for `user_id`; std::nullopt when it has no history.
  std::optional<char> TargetRegion(std::string_view user_id, std::string_view object_name);
  /// The whole map object -> region for the user.
  const std::map<std::string, char>& TargetMap(std::string_view user_id);
  /// How many times the map was (re)computed (for tests and profiling).
  int recomputations() const { return recomputations_; }

 private:
  const Store& store_;
  std::string user_;
  int64_t latest_snapshot_ = -1;
  std::map<std::string, char> map_;
  int recomputations_ = 0;
};

}  // namespace hitf::memory
