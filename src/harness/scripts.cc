// Episode scripts: strict loading with errors that name the file, the step and the valid choices.
#include <algorithm>
#include <set>

#include "common/enum_table.h"
#include "harness/internal/json_files.h"
#include "harness/scripts.h"

namespace hitf::harness {
namespace {

using internal::JsonFilesIn;

constexpr auto kStepKindNames = MakeEnumTable<StepKind>({{StepKind::kArrive, "arrive"},   {StepKind::kSwap, "swap"},
                                                          {StepKind::kLeave, "leave"},     {StepKind::kArrange, "arrange"},
                                                          {StepKind::kClear, "clear"},     {StepKind::kScatter, "scatter"},
                                                          {StepKind::kAdd, "add"},         {StepKind::kRemove, "remove"},
                                                          {StepKind::kLighting, "lighting"}, {StepKind::kWait, "wait"},
                                                          {StepKind::kTidy, "tidy"},       {StepKind::kCorrect, "correct"}});

}  // namespace

std::string_view StepKindName(StepKind kind) { return kStepKindNames.Name(kind); }

StepKind ParseStepKind(std::string_view name, const std::string& file, const std::string& field) {
  return kStepKindNames.Parse(name, file, field, "step");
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
    const std::string where = "steps[" + std::to_string(i) + "]";
    auto fail = [&](const std::string& reason) -> void { throw InputError(file, where, reason); };
    step.kind = ParseStepKind(s.String("do"), file, where);
    if (step.kind == StepKind::kArrive || step.kind == StepKind::kSwap) {
      s.RejectUnknownKeys({"do", "user"});
      step.user = s.String("user");
      if (!users.count(step.user)) fail("unknown user '" + step.user + "' (valid: " + JoinNames(KeysOf(users)) + ")");
      for (const auto& rule : users.at(step.user).rules) {
        if (!manifest.desk.Region(rule.region)) {
          fail("user '" + step.user + "' (" + users.at(step.user).source + ") wants region " + std::string(1, rule.region) +
               ", which scene '" + e.scene + "' does not have");
        }
      }
      if (step.kind == StepKind::kArrive && seated) fail("'" + step.user + "' arrives while '" + *seated + "' is still seated (add a leave step, or swap)");
      if (step.kind == StepKind::kSwap && !seated) fail("'" + step.user + "' swaps in while nobody is seated (use arrive)");
      if (step.kind == StepKind::kSwap && *seated == step.user) fail("'" + step.user + "' swaps in for themselves");
      seated = step.user;
    } else if (step.kind == StepKind::kLeave) {
      s.RejectUnknownKeys({"do"});
      if (!seated) fail("nobody is seated to leave");
      seated.reset();
    } else if (step.kind == StepKind::kArrange || step.kind == StepKind::kTidy || step.kind == StepKind::kCorrect) {
      s.RejectUnknownKeys(step.kind == StepKind::kArrange ? std::initializer_list<std::string_view>{"do", "objects"} : std::initializer_list<std::string_view>{"do"});
      if (!seated) fail("'" + std::string(StepKindName(step.kind)) + "' needs a seated user (add an arrive step before it)");
      if (step.kind == StepKind::kArrange && s.Has("objects")) {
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
    } else if (step.kind == StepKind::kClear) {
      s.RejectUnknownKeys({"do"});
      on_desk.clear();
    } else if (step.kind == StepKind::kScatter) {
      s.RejectUnknownKeys({"do", "fraction"});
      step.fraction = s.Number("fraction");
      if (step.fraction <= 0 || step.fraction > 1) fail("fraction must lie in (0, 1]");
    } else if (step.kind == StepKind::kAdd || step.kind == StepKind::kRemove) {
      s.RejectUnknownKeys({"do", "object"});
      step.object = s.String("object");
      check_object(s, "object", step.object);
      if (step.kind == StepKind::kAdd) {
        if (on_desk.count(step.object)) fail("'" + step.object + "' is already on the desk");
        if (ever.count(step.object) && !on_desk.count(step.object)) {
          // re-adding a removed object is fine
        }
        on_desk.insert(step.object);
        ever.insert(step.object);
      } else {
        if (!on_desk.erase(step.object)) fail("'" + step.object + "' is not on the desk (on it: " + JoinNames({on_desk.begin(), on_desk.end()}) + ")");
      }
    } else if (step.kind == StepKind::kWait) {
      s.RejectUnknownKeys({"do", "seconds"});
      step.seconds = s.Number("seconds");
      if (step.seconds <= 0 || step.seconds > 600) fail("seconds must lie in (0, 600]");
    } else if (step.kind == StepKind::kLighting) {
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
    if (s.kind == StepKind::kAdd && std::find(all.begin(), all.end(), s.object) == all.end()) all.push_back(s.object);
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

}  // namespace hitf::harness
