#include <sstream>
#include <stdexcept>

#include "memory/memory.h"

namespace hitf::memory {
namespace {

void CheckKey(std::string_view key) {
  auto bad = [&](const char* why) {
    throw std::invalid_argument("exchange cache key '" + std::string(key) + "': " + why);
  };
  if (key.empty() || key.front() != '/') bad("must start with '/'");
  if (key.size() > 1 && key.back() == '/') bad("must not end with '/'");
  bool segment_start = true;
  for (size_t i = 1; i < key.size(); ++i) {
    const char c = key[i];
    if (c == '/') {
      if (segment_start) bad("empty path segment");
      segment_start = true;
    } else if (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-') {
      segment_start = false;
    } else {
      bad("segments may hold only letters, digits, '_' and '-'");
    }
  }
}

bool UnderPrefix(const std::string& key, std::string_view prefix) {
  if (prefix == "/") return true;
  return key.size() >= prefix.size() && key.compare(0, prefix.size(), prefix) == 0 &&
         (key.size() == prefix.size() || key[prefix.size()] == '/');
}

bool InTaskNamespace(const std::string& key) {
  for (const char* k : {keys::kRecommend, keys::kRecommendedPositionFlag, keys::kPlacementPrompt, keys::kRecommendedPosition}) {
    if (key == k) return true;
  }
  return UnderPrefix(key, "/hitf");
}

void EmitYaml(const nlohmann::json& v, int indent, std::ostringstream& out) {
  const std::string pad(indent, ' ');
  if (v.is_object()) {
    if (v.empty()) out << " {}\n";
    else out << "\n";
    for (const auto& [k, child] : v.items()) {
      out << pad << JsonText(nlohmann::json(k)) << ":";
      if (child.is_object() || (child.is_array() && !child.empty())) {
        EmitYaml(child, indent + 2, out);
      } else {
        out << " " << JsonText(child) << "\n";  // JSON scalars are valid YAML flow scalars
      }
    }
  } else if (v.is_array()) {
    out << "\n";
    for (const auto& child : v) {
      out << pad << "-";
      if (child.is_object() || (child.is_array() && !child.empty())) EmitYaml(child, indent + 2, out);
      else out << " " << JsonText(child) << "\n";
    }
  } else {
    out << " " << JsonText(v) << "\n";
  }
}

}  // namespace

void ExchangeCache::SetLocked(const std::string& key, nlohmann::json value) {
  Entry& e = entries_[key];
  e.value = std::move(value);
  e.version = ++version_;
  erased_.erase(key);
}

void ExchangeCache::Set(std::string_view key, nlohmann::json value) {
  CheckKey(key);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    SetLocked(std::string(key), std::move(value));
  }
  changed_.notify_all();
}

std::optional<nlohmann::json> ExchangeCache::Get(std::string_view key) const {
  CheckKey(key);
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = entries_.find(std::string(key));
  if (it == entries_.end()) return std::nullopt;
  return it->second.value;
}

bool ExchangeCache::Has(std::string_view key) const { return Get(key).has_value(); }

bool ExchangeCache::Erase(std::string_view key) {
  CheckKey(key);
  bool existed = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    existed = entries_.erase(std::string(key)) > 0;
    if (existed) erased_[std::string(key)] = ++version_;
  }
  if (existed) changed_.notify_all();
  return existed;
}

std::vector<std::string> ExchangeCache::List(std::string_view prefix) const {
  if (prefix != "/") CheckKey(prefix);
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> out;
  for (const auto& [k, unused] : entries_) {
    if (UnderPrefix(k, prefix)) out.push_back(k);
  }
  return out;
}

size_t ExchangeCache::ErasePrefix(std::string_view prefix) {
  if (prefix != "/") CheckKey(prefix);
  size_t n = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = entries_.begin(); it != entries_.end();) {
      if (UnderPrefix(it->first, prefix)) {
        erased_[it->first] = ++version_;
        it = entries_.erase(it);
        ++n;
      } else {
        ++it;
      }
    }
  }
  if (n) changed_.notify_all();
  return n;
}

namespace {
template <typename T>
T Typed(const std::optional<nlohmann::json>& v, std::string_view key, const char* want, bool ok) {
  if (!v) throw CacheError("exchange cache key '" + std::string(key) + "' is not set");
  if (!ok) throw CacheError("exchange cache key '" + std::string(key) + "': expected " + want + ", found " + v->type_name());
  return v->get<T>();
}
}  // namespace

std::string ExchangeCache::GetString(std::string_view key) const {
  auto v = Get(key);
  return Typed<std::string>(v, key, "a string", v && v->is_string());
}
double ExchangeCache::GetNumber(std::string_view key) const {
  auto v = Get(key);
  return Typed<double>(v, key, "a number", v && v->is_number());
}
int64_t ExchangeCache::GetInteger(std::string_view key) const {
  auto v = Get(key);
  return Typed<int64_t>(v, key, "an integer", v && v->is_number_integer());
}
bool ExchangeCache::GetBool(std::string_view key) const {
  auto v = Get(key);
  return Typed<bool>(v, key, "true or false", v && v->is_boolean());
}

bool ExchangeCache::CompareAndSet(std::string_view key, const nlohmann::json& expected, nlohmann::json desired) {
  CheckKey(key);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string k(key);
    auto it = entries_.find(k);
    const nlohmann::json current = it == entries_.end() ? nlohmann::json() : it->second.value;
    if (current != expected) return false;
    SetLocked(k, std::move(desired));
  }
  changed_.notify_all();
  return true;
}

uint64_t ExchangeCache::version() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return version_;
}

uint64_t ExchangeCache::VersionOf(std::string_view key) const {
  CheckKey(key);
  std::lock_guard<std::mutex> lock(mutex_);
  if (auto it = entries_.find(std::string(key)); it != entries_.end()) return it->second.version;
  if (auto it = erased_.find(std::string(key)); it != erased_.end()) return it->second;
  return 0;
}

uint64_t ExchangeCache::WaitForChange(uint64_t since, std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait_for(lock, timeout, [&] { return version_ > since; });
  return version_;
}

void ExchangeCache::ResetTask() {
  bool any = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = entries_.begin(); it != entries_.end();) {
      if (InTaskNamespace(it->first)) {
        erased_[it->first] = ++version_;
        it = entries_.erase(it);
        any = true;
      } else {
        ++it;
      }
    }
  }
  if (any) changed_.notify_all();
}

namespace {
// every key is a node {"_value": v, child segments...}; nodes holding only a value collapse to it
void Collapse(nlohmann::json& node) {
  if (!node.is_object()) return;
  for (auto& [k, child] : node.items()) {
    if (k != "_value") Collapse(child);
  }
  if (node.size() == 1 && node.contains("_value")) node = nlohmann::json(node["_value"]);
}
}  // namespace

nlohmann::json ExchangeCache::DumpJson() const {
  std::lock_guard<std::mutex> lock(mutex_);
  nlohmann::json root = nlohmann::json::object();
  for (const auto& [k, e] : entries_) {
    nlohmann::json* node = &root;
    std::stringstream path(k.substr(1));
    for (std::string segment; std::getline(path, segment, '/');) node = &(*node)[segment];
    (*node)["_value"] = e.value;
  }
  Collapse(root);
  return root;
}

std::string ExchangeCache::DumpYaml() const {
  std::ostringstream out;
  const nlohmann::json j = DumpJson();
  if (j.empty()) return "{}\n";
  EmitYaml(j, 0, out);
  std::string s = out.str();
  return s.substr(s.find_first_not_of('\n'));
}

bool ObjectMemory::Observe(std::string_view label, Sighting sighting) {
  auto it = sightings_.find(label);
  const bool is_new = it == sightings_.end();
  if (is_new) it = sightings_.emplace(std::string(label), std::vector<Sighting>{}).first;
  it->second.push_back(std::move(sighting));
  return is_new;
}

bool ObjectMemory::Contains(std::string_view label) const { return sightings_.find(label) != sightings_.end(); }

const std::vector<Sighting>& ObjectMemory::Sightings(std::string_view label) const {
  static const std::vector<Sighting> kNone;
  auto it = sightings_.find(label);
  return it == sightings_.end() ? kNone : it->second;
}

std::vector<std::string> ObjectMemory::Labels() const {
  std::vector<std::string> out;
  for (const auto& [k, unused] : sightings_) out.push_back(k);
  return out;
}

}  // namespace hitf::memory
