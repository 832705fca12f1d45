// Simulated user profiles and episode scripts: strict loading with errors that name the file,
// the field or step, and the valid choices.
#include <algorithm>
#include <cctype>
#include <random>
#include <set>

#include "harness/harness.h"

namespace hitf::harness {
namespace {

const std::vector<std::string> kRuleAttributes = {"category", "color", "shape", "material", "function", "name"};
const std::vector<std::string> kStepKinds = {"arrive", "swap", "leave", "arrange", "clear", "scatter", "add", "remove", "lighting", "wait", "tidy", "correct"};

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

std::vector<std::filesystem::path> JsonFilesIn(const std::filesystem::path& file_or_dir, const char* what) {
  std::error_code ec;
  if (!std::filesystem::exists(file_or_dir, ec)) throw InputError(file_or_dir.string(), "", std::string("no such ") + what + " file or folder");
  if (!std::filesystem::is_directory(file_or_dir, ec)) return {file_or_dir};
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(file_or_dir)) {
    if (e.path().extension() == ".json") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw InputError(file_or_dir.string(), "", std::string("the folder holds no ") + what + " files (*.json)");
  return files;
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
    u.consent_history = c.Bool("history", true);
    u.consent_biometric = c.Bool("biometric", true);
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

EpisodeScript EpisodeScript::FromJsonFile(const std::filesystem::path& path, const std::map<std::string, UserProfile>& users,
                                          const sim::ObjectLibrary& library, const JsonLimits& limits) {
  const auto json = ReadJsonFile(path, limits);
  const std::string file = path.string();
  JsonReader r(json, file);
  if (!json.is_object()) r.Fail("", "an episode script must be a JSON object");
  r.RejectUnknownKeys({"_doc", "name", "scene", "lighting", "seed", "objects", "steps"});
  EpisodeScript e;
  e.source = file;
  e.name = r.String("name");
  if (!IsSafeFileName(e.name)) r.Fail("name", kSafeFileNameRule);
  e.scene = r.String("scene", e.scene);
  e.lighting = r.String("lighting", e.lighting);
  const int64_t seed = r.Integer("seed", 0);
  if (seed < 0) r.Fail("seed", "must be a non-negative integer");
  e.seed = uint64_t(seed);
  sim::SceneManifest manifest;
  try {
    manifest = sim::SceneManifest::Resolve(e.scene);
  } catch (const InputError& err) {
    r.Fail("scene", err.what());
  }
  if (!manifest.lighting_presets.count(e.lighting)) {
    r.Fail("lighting", "unknown preset '" + e.lighting + "' (valid: " + JoinNames(KeysOf(manifest.lighting_presets)) + ")");
  }
  auto check_object = [&](const JsonReader& where, const std::string& key, const std::string& name) {
    if (!library.Find(name)) {
      const auto close = library.ClosestNames(name, 3);
      where.Fail(key, "unknown object '" + name + "' (closest: " + JoinNames(close) + "; see hitf objects)");
    }
  };
  const auto objects = r.Child("objects");
  if (!objects.value().is_array() || objects.value().empty()) r.Fail("objects", "must be a non-empty array of object names");
  std::set<std::string> on_desk;
  for (size_t i = 0; i < objects.value().size(); ++i) {
    const std::string key = "objects[" + std::to_string(i) + "]";
    if (!objects.value()[i].is_string()) r.Fail(key, "must be an object name");
    const std::string name = objects.value()[i].get<std::string>();
    check_object(r, key, name);
    if (!on_desk.insert(name).second) r.Fail(key, "'" + name + "' is listed twice");
    e.objects.push_back(name);
  }
  const auto steps = r.Child("steps");
  if (!steps.value().is_array() || steps.value().empty()) r.Fail("steps", "must be a non-empty array of steps");
  std::optional<std::string> seated;
  std::set<std::string> ever = on_desk;
  for (size_t i = 0; i < steps.value().size(); ++i) {
    const auto s = steps.Element(i);
    EpisodeStep step;
    step.kind = s.String("do");
    const std::string where = "steps[" + std::to_string(i) + "]";
    auto fail = [&](const std::string& reason) -> void { throw InputError(file, where, reason); };
    if (std::find(kStepKinds.begin(), kStepKinds.end(), step.kind) == kStepKinds.end()) {
      fail("unknown step '" + step.kind + "' (valid: " + JoinNames(kStepKinds) + ")");
    }
    if (step.kind == "arrive" || step.kind == "swap") {
      s.RejectUnknownKeys({"do", "user"});
      step.user = s.String("user");
      if (!users.count(step.user)) fail("unknown user '" + step.user + "' (valid: " + JoinNames(KeysOf(users)) + ")");
      for (const auto& rule : users.at(step.user).rules) {
        if (!manifest.desk.Region(rule.region)) {
          fail("user '" + step.user + "' (" + users.at(step.user).source + ") wants region " + std::string(1, rule.region) +
               ", which scene '" + e.scene + "' does not have");
        }
      }
      if (step.kind == "arrive" && seated) fail("'" + step.user + "' arrives while '" + *seated + "' is still seated (add a leave step, or swap)");
      if (step.kind == "swap" && !seated) fail("'" + step.user + "' swaps in while nobody is seated (use arrive)");
      if (step.kind == "swap" && *seated == step.user) fail("'" + step.user + "' swaps in for themselves");
      seated = step.user;
    } else if (step.kind == "leave") {
      s.RejectUnknownKeys({"do"});
      if (!seated) fail("nobody is seated to leave");
      seated.reset();
    } else if (step.kind == "arrange" || step.kind == "tidy" || step.kind == "correct") {
      s.RejectUnknownKeys(step.kind == "arrange" ? std::initializer_list<std::string_view>{"do", "objects"} : std::initializer_list<std::string_view>{"do"});
      if (!seated) fail("'" + step.kind + "' needs a seated user (add an arrive step before it)");
      if (step.kind == "arrange" && s.Has("objects")) {
        const auto list = s.Child("objects");
        if (!list.value().is_array()) fail("objects must be an array of object names");
        for (size_t k = 0; k < list.value().size(); ++k) {
          const std::string key = "objects[" + std::to_string(k) + "]";
          if (!list.value()[k].is_string()) list.Fail(key, "must be an object name");
          const std::string name = list.value()[k].get<std::string>();
          check_object(list, key, name);
          if (on_desk.count(name)) list.Fail(key, "'" + name + "' is already on the desk");
          on_desk.insert(name);
          ever.insert(name);
          step.objects.push_back(name);
        }
      }
    } else if (step.kind == "clear") {
      s.RejectUnknownKeys({"do"});
      on_desk.clear();
    } else if (step.kind == "scatter") {
      s.RejectUnknownKeys({"do", "fraction"});
      step.fraction = s.Number("fraction");
      if (step.fraction <= 0 || step.fraction > 1) fail("fraction must lie in (0, 1]");
    } else if (step.kind == "add" || step.kind == "remove") {
      s.RejectUnknownKeys({"do", "object"});
      step.object = s.String("object");
      check_object(s, "object", step.object);
      if (step.kind == "add") {
        if (on_desk.count(step.object)) fail("'" + step.object + "' is already on the desk");
        if (ever.count(step.object) && !on_desk.count(step.object)) {
          // re-adding a removed object is fine
        }
        on_desk.insert(step.object);
        ever.insert(step.object);
      } else {
        if (!on_desk.erase(step.object)) fail("'" + step.object + "' is not on the desk (on it: " + JoinNames({on_desk.begin(), on_desk.end()}) + ")");
      }
    } else if (step.kind == "wait") {
      s.RejectUnknownKeys({"do", "seconds"});
      step.seconds = s.Number("seconds");
      if (step.seconds <= 0 || step.seconds > 600) fail("seconds must lie in (0, 600]");
    } else if (step.kind == "lighting") {
      s.RejectUnknownKeys({"do", "preset"});
      step.preset = s.String("preset");
      if (!manifest.lighting_presets.count(step.preset)) {
        fail("unknown lighting preset '" + step.preset + "' (valid: " + JoinNames(KeysOf(manifest.lighting_presets)) + ")");
      }
    }
    e.steps.push_back(std::move(step));
  }
  return e;
}

std::vector<std::string> EpisodeScript::AllObjects() const {
  std::vector<std::string> all = objects;
  for (const auto& s : steps) {
    if (s.kind == "add" && std::find(all.begin(), all.end(), s.object) == all.end()) all.push_back(s.object);
    for (const auto& o : s.objects) {
      if (std::find(all.begin(), all.end(), o) == all.end()) all.push_back(o);
    }
  }
  return all;
}

std::vector<EpisodeScript> LoadEpisodes(const std::filesystem::path& file_or_dir, const std::map<std::string, UserProfile>& users,
                                        const sim::ObjectLibrary& library, const JsonLimits& limits) {
  std::vector<EpisodeScript> out;
  std::set<std::string> names;
  for (const auto& f : JsonFilesIn(file_or_dir, "episode script")) {
    out.push_back(EpisodeScript::FromJsonFile(f, users, library, limits));
    if (!names.insert(out.back().name).second) throw InputError(f.string(), "name", "episode name '" + out.back().name + "' is used twice");
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// The paper protocol's trials

namespace {

// a task at the user's own desk: they arrange `desk`, step away and sit down again, so the
// arrangement is the task's O_initial; then the 5 s grace passes. `arrive` is the template step.
void SitDownToOwnDesk(std::vector<EpisodeStep>& steps, const EpisodeStep& arrive, std::vector<std::string> desk) {
  EpisodeStep s = arrive;
  steps.push_back(s);
  s.kind = "arrange";
  s.objects = std::move(desk);
  steps.push_back(s);
  s.objects.clear();
  s.kind = "leave";
  steps.push_back(s);
  s.kind = "arrive";
  steps.push_back(s);
  s.kind = "wait";
  s.seconds = 5.0;
  steps.push_back(s);
}

}  // namespace

Protocol ParseProtocol(std::string_view name, const std::string& field) {
  if (name == "paper") return Protocol::kPaper;
  if (name == "tidy") return Protocol::kTidy;
  if (name == "sessions") return Protocol::kSessions;
  throw InputError(field, "", "unknown protocol '" + std::string(name) + "' (valid: paper, tidy, sessions)");
}

std::string_view ProtocolName(Protocol protocol) {
  switch (protocol) {
    case Protocol::kPaper: return "paper";
    case Protocol::kTidy: return "tidy";
    case Protocol::kSessions: return "sessions";
  }
  return "?";
}

std::vector<EpisodeScript> SessionEpisodes(const std::map<std::string, UserProfile>& users, const sim::ObjectLibrary& library,
                                           const SessionOptions& o, uint64_t seed) {
  if (o.sessions < 1 || o.desk_objects < 1 || o.new_objects < 1 || o.pool_objects < o.desk_objects + o.new_objects) {
    throw InputError("sessions protocol", "options", "sessions and object counts must be positive, the pool at least desk + new objects");
  }
  if (library.objects().size() < size_t(o.pool_objects)) throw InputError("sessions protocol", "options", "the library is smaller than the pool");
  std::vector<EpisodeScript> out;
  for (const auto& [id, user] : users) {
    std::mt19937_64 rng(SubSeed(seed, "sessions." + id));
    std::vector<std::string> pool;
    for (const auto& obj : library.objects()) pool.push_back(obj.name);
    std::shuffle(pool.begin(), pool.end(), rng);
    pool.resize(size_t(o.pool_objects));
    EpisodeScript e;
    e.name = "sessions_" + id;
    e.seed = SubSeed(seed, e.name);
    e.source = "sessions protocol (generated)";
    for (int session = 1; session <= o.sessions; ++session) {
      auto step = [&, &id = id](std::string kind, std::string object = "") {
        EpisodeStep st;
        st.kind = std::move(kind);
        st.user = id;
        st.object = std::move(object);
        st.session = session;
        return st;
      };
      std::shuffle(pool.begin(), pool.end(), rng);
      // the user sets the desk up with some of their things, steps away and sits down to it
      SitDownToOwnDesk(e.steps, step("arrive"), {pool.begin(), pool.begin() + o.desk_objects});
      for (int k = 0; k < o.new_objects; ++k) {
        const std::string& name = pool[size_t(o.desk_objects + k)];
        e.steps.push_back(step("add", name));
        e.steps.push_back(step("tidy"));
        e.steps.push_back(step("correct"));
        e.steps.push_back(step("remove", name));
      }
      e.steps.push_back(step("leave"));
      e.steps.push_back(step("clear"));
    }
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<EpisodeScript> PaperTrials(const std::map<std::string, UserProfile>& users, const sim::ObjectLibrary& library,
                                       const PaperTrialOptions& o, uint64_t seed) {
  if (o.trials_per_user < 1 || o.desk_objects < 1 || o.new_objects < 1 || o.history_sessions < 0 || o.history_objects < 1 ||
      o.history_pool < o.history_objects || o.inferable_share < 0 || o.inferable_share > 1 || o.handover_share < 0 || o.handover_share > 1) {
    throw InputError("paper protocol", "options", "trials, desk, new and history object counts must be positive, the history pool "
                                                  "at least a session's objects, and the inferable and handover shares in [0, 1]");
  }
  const size_t needed = size_t(o.desk_objects + o.new_objects + o.history_pool);
  if (library.objects().size() < needed) {
    throw InputError("paper protocol", "options", "the library has " + std::to_string(library.objects().size()) + " objects; a trial needs " +
                                                      std::to_string(needed));
  }
  std::vector<EpisodeScript> out;
  for (const auto& [id, user] : users) {
    std::mt19937_64 rng(SubSeed(seed, "paper.trials." + id));
    for (int t = 0; t < o.trials_per_user; ++t) {
      std::vector<const sim::ObjectInfo*> pool;
      for (const auto& obj : library.objects()) pool.push_back(&obj);
      std::shuffle(pool.begin(), pool.end(), rng);
      auto take = [&](size_t i) {
        const auto* p = pool[i];
        pool.erase(pool.begin() + std::ptrdiff_t(i));
        return p->name;
      };
      std::vector<std::string> desk;
      for (int k = 0; k < o.desk_objects; ++k) desk.push_back(take(0));
      std::set<size_t> desk_rules;
      for (const auto& name : desk) desk_rules.insert(user.RuleIndex(library.Get(name)));
      // new objects: with probability inferable_share one whose rule some desk object shares
      std::vector<std::string> fresh;
      std::bernoulli_distribution inferable(o.inferable_share);
      for (int k = 0; k < o.new_objects; ++k) {
        const bool want = inferable(rng);
        size_t pick = pool.size();
        for (size_t i = 0; i < pool.size() && pick == pool.size(); ++i) {
          if (bool(desk_rules.count(user.RuleIndex(*pool[i]))) == want) pick = i;
        }
        fresh.push_back(take(pick == pool.size() ? 0 : pick));  // none of the wanted kind: the next one
      }
      EpisodeScript e;
      e.name = "paper_" + id + "_t" + std::to_string(t);
      e.seed = SubSeed(seed, e.name);
      e.source = "paper protocol (generated)";
      auto step = [&, &id = id](std::string kind) {  // (a structured binding is captured by name)
        EpisodeStep st;
        st.kind = std::move(kind);
        st.user = id;
        return st;
      };
      // earlier sessions with other objects (subsets of one pool, so habits repeat): what β holds for S3
      std::vector<std::string> history_pool;
      for (int k = 0; k < o.history_pool; ++k) history_pool.push_back(take(0));
      for (int h = 0; h < o.history_sessions; ++h) {
        e.steps.push_back(step("arrive"));
        auto arrange = step("arrange");
        std::shuffle(history_pool.begin(), history_pool.end(), rng);
        arrange.objects.assign(history_pool.begin(), history_pool.begin() + o.history_objects);
        e.steps.push_back(std::move(arrange));
        e.steps.push_back(step("leave"));
        e.steps.push_back(step("clear"));
        for (size_t k = e.steps.size() - 4; k < e.steps.size(); ++k) e.steps[k].earlier_session = true;
      }
      // the trial: the user arranges the desk and steps away; sitting down again starts the task at
      // their own arrangement (O_initial); after the grace, each new object is decided and taken away
      SitDownToOwnDesk(e.steps, step("arrive"), desk);
      // an unannounced change of user (its own stream, so the trials' draws stay as they are):
      // someone else of the same split sits down first, and the user takes the seat from them with
      // no new task; only identity can tell the pipeline who sits now
      std::mt19937_64 handover_rng(SubSeed(seed, "paper.handover." + e.name));
      std::vector<std::string> others;
      for (const auto& [other_id, other] : users) {
        if (other_id != id && other.split == user.split) others.push_back(other_id);
      }
      if (!others.empty() && std::bernoulli_distribution(o.handover_share)(handover_rng)) {
        const std::string other = others[std::uniform_int_distribution<size_t>(0, others.size() - 1)(handover_rng)];
        // SitDownToOwnDesk ended with the user sitting down (arrive) and the grace (wait): the
        // other person sits down instead, and the user takes the seat from them
        const EpisodeStep grace = e.steps.back();
        e.steps.pop_back();
        if (e.steps.back().kind != "arrive" || grace.kind != "wait") throw std::logic_error("PaperTrials: unexpected set-up steps");
        e.steps.back().user = other;
        e.steps.push_back(grace);
        e.steps.push_back(step("swap"));
        e.steps.push_back(grace);
      }
      for (const auto& name : fresh) {
        auto add = step("add");
        add.object = name;
        e.steps.push_back(std::move(add));
        e.steps.push_back(step("tidy"));
        auto remove = step("remove");
        remove.object = name;
        e.steps.push_back(std::move(remove));
      }
      e.steps.push_back(step("leave"));
      out.push_back(std::move(e));
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// The rater

int RegionDistance(char a, char b) {
  const int ia = a - 'A', ib = b - 'A';
  return std::abs(ia / 3 - ib / 3) + std::abs(ia % 3 - ib % 3);
}

int LikertOfDistance(int distance) { return distance == 0 ? 5 : distance == 1 ? 4 : distance == 2 ? 2 : 1; }

Rating Rate(const UserProfile& user, const sim::ObjectInfo& object, const sim::ObjectState& rest, bool placed) {
  Rating r;
  r.preferred = user.PreferredRegion(object);
  r.rest = rest.on_desk && rest.region ? *rest.region : 0;
  if (!placed) {
    r.reason = "not placed";
    return r;
  }
  if (!rest.on_desk || !rest.region) {
    r.reason = "left the desk";
    return r;
  }
  if (!rest.upright) {
    r.reason = "fell over";
    return r;
  }
  r.distance = RegionDistance(r.rest, r.preferred);
  r.likert = LikertOfDistance(r.distance);
  r.reason = "placed";
  return r;
}

}  // namespace hitf::harness
