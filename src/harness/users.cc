// Simulated user profiles: strict loading with errors that name the file, the field and the
// valid choices.
#include <algorithm>
#include <cctype>
#include <set>

#include "harness/internal/json_files.h"
#include "harness/users.h"

namespace hitf::harness {
namespace {

using internal::JsonFilesIn;

const std::vector<std::string> kRuleAttributes = {"category", "color", "shape", "material", "function", "name"};

std::string AttributeOf(const sim::ObjectInfo& o, const std::string& key) {
  if (key == "name") return o.name;
  if (key == "category") return o.category;
  if (key == "color") return o.color;
  if (key == "shape") return o.shape;
  if (key == "material") return o.material;
  if (key == "function") return o.function;
  return "";
}

sim::Rgb ReadRgb(const JsonReader& r, std::string_view key, sim::Rgb fallback) {
  if (!r.Has(key)) return fallback;
  const auto v = r.Numbers(key, 3);
  for (double c : v) {
    if (c < 0 || c > 1) r.Fail(key, "colour components must lie in [0, 1]");
  }
  return {float(v[0]), float(v[1]), float(v[2])};
}

}  // namespace

UserProfile UserProfile::FromJsonFile(const std::filesystem::path& path, const JsonLimits& limits) {
  const auto json = ReadJsonFile(path, limits);
  const std::string file = path.string();
  JsonReader r(json, file);
  if (!json.is_object()) r.Fail("", "a user profile must be a JSON object");
  r.RejectUnknownKeys({"_doc", "user_id", "display_name", "face", "consent", "rules", "arrange_jitter_m"});
  UserProfile u;
  u.source = file;
  u.user_id = r.String("user_id");
  if (!IsSafeFileName(u.user_id)) r.Fail("user_id", kSafeFileNameRule);
  u.display_name = r.String("display_name", u.user_id);
  if (r.Has("face")) {
    const auto f = r.Child("face");
    f.RejectUnknownKeys({"seed", "skin", "hair", "hair_color", "glasses"});
    u.face.seed = uint64_t(f.Integer("seed", 0));
    u.face.skin = ReadRgb(f, "skin", u.face.skin);
    u.face.hair = f.String("hair", u.face.hair);
    if (u.face.hair != "short" && u.face.hair != "long" && u.face.hair != "bald") f.Fail("hair", "must be short, long or bald");
    u.face.hair_color = ReadRgb(f, "hair_color", u.face.hair_color);
    u.face.glasses = f.Bool("glasses", false);
  }
  if (r.Has("consent")) {
    const auto c = r.Child("consent");
    c.RejectUnknownKeys({"history", "biometric"});
    if (c.Has("history")) u.consent_history = c.Bool("history");
    if (c.Has("biometric")) u.consent_biometric = c.Bool("biometric");
  }
  u.arrange_jitter_m = r.Number("arrange_jitter_m", u.arrange_jitter_m);
  if (u.arrange_jitter_m < 0 || u.arrange_jitter_m > 0.1) r.Fail("arrange_jitter_m", "must lie in [0, 0.1] metres");
  const auto rules = r.Child("rules");
  if (!rules.value().is_array() || rules.value().empty()) r.Fail("rules", "must be a non-empty array of {\"when\": {...}, \"region\": \"A\"..\"I\"}");
  for (size_t i = 0; i < rules.value().size(); ++i) {
    const auto rule = rules.Element(i);
    rule.RejectUnknownKeys({"when", "region"});
    PlacementRule pr;
    const std::string region = rule.String("region");
    if (region.size() != 1 || region[0] < 'A' || region[0] > 'I') rule.Fail("region", "must be one desk region letter A-I");
    pr.region = region[0];
    const auto when = rule.Child("when");
    if (!when.value().is_object()) rule.Fail("when", "must be an object of attribute -> value");
    for (const auto& [k, v] : when.value().items()) {
      if (std::find(kRuleAttributes.begin(), kRuleAttributes.end(), k) == kRuleAttributes.end()) {
        when.Fail(k, "unknown attribute (valid: " + JoinNames(kRuleAttributes) + ")");
      }
      if (!v.is_string()) when.Fail(k, "must be a string");
      pr.when[k] = v.get<std::string>();
    }
    u.rules.push_back(std::move(pr));
  }
  if (!u.rules.back().when.empty()) {
    r.Fail("rules", "the last rule must match anything ({\"when\": {}, ...}) so that every object has a preferred region");
  }
  return u;
}

size_t UserProfile::RuleIndex(const sim::ObjectInfo& object) const {
  for (size_t i = 0; i < rules.size(); ++i) {
    bool match = true;
    for (const auto& [k, v] : rules[i].when) match = match && AttributeOf(object, k) == v;
    if (match) return i;
  }
  return rules.size() - 1;
}

char UserProfile::PreferredRegion(const sim::ObjectInfo& object) const { return rules[RuleIndex(object)].region; }

std::map<std::string, UserProfile> LoadUsers(const std::filesystem::path& file_or_dir, const JsonLimits& limits) {
  std::map<std::string, UserProfile> users;
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  if (std::filesystem::is_directory(file_or_dir, ec)) {
    // the folder's own profiles and those of its dev/ and test/ splits
    for (const char* split : {"", "dev", "test"}) {
      const auto dir = file_or_dir / split;
      if (!std::filesystem::is_directory(dir, ec)) continue;
      bool any = false;
      for (const auto& e : std::filesystem::directory_iterator(dir, ec)) any = any || e.path().extension() == ".json";
      if (ec) throw InputError(dir.string(), "", "cannot read the folder: " + ec.message());
      if (any) {
        for (auto& f : JsonFilesIn(dir, "user profile")) files.push_back(std::move(f));
      }
    }
    if (files.empty()) throw InputError(file_or_dir.string(), "", "the folder holds no user profile files (*.json, also in dev/ and test/)");
  } else {
    files = JsonFilesIn(file_or_dir, "user profile");
  }
  for (const auto& f : files) {
    UserProfile u = UserProfile::FromJsonFile(f, limits);
    const auto parent = f.parent_path().filename().string();
    if (parent == "dev" || parent == "test") u.split = parent;
    if (users.count(u.user_id)) throw InputError(f.string(), "user_id", "'" + u.user_id + "' is also defined in " + users.at(u.user_id).source);
    users.emplace(u.user_id, std::move(u));
  }
  return users;
}

}  // namespace hitf::harness
