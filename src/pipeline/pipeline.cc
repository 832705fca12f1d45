#include "pipeline/pipeline.h"
#include "common/enum_table.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace hitf::pipeline {
namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

constexpr double kTimestampBase = 1.7e9;  // β timestamps: a fixed epoch plus simulated time (deterministic)
constexpr const char* kClassTag = "class";  // β items keep the detector's class word in their tags

nlohmann::json SnapshotJson(const perception::Observation& obs, const geometry::Desk& desk) {
  nlohmann::json objects = nlohmann::json::array();
  for (const auto& d : obs.detections) {
    const auto region = desk.RegionAt(d.position_world_m.x(), d.position_world_m.y());
    objects.push_back({{"name", d.label},
                       {"tags", d.tags},
                       {"position_m", {d.position_world_m.x(), d.position_world_m.y(), d.position_world_m.z()}},
                       {"region", region ? std::string(1, *region) : ""}});
  }
  return {{"sim_time_s", obs.sim_time_s}, {"objects", objects}};
}

// the evidence: every object the user was seen with (no caps), once per sighting in a desk
// region, oldest object first and its usual region last; reasoning summarizes it (one summary
// for the prompt and the embedded reasoner alike)
void AppendHistory(const memory::HistorySummary& all, std::vector<reasoning::ObjectView>* history) {
  for (auto o = all.objects.rbegin(); o != all.objects.rend(); ++o) {
    // named by the class word like the desk's objects; the library name stays in β
    auto tags = o->tags;
    const auto cls = tags.find(kClassTag);
    reasoning::ObjectView view{cls != tags.end() ? cls->second : std::string("object"), {}, ""};
    if (cls != tags.end()) tags.erase(cls);
    view.tags = std::move(tags);
    for (auto r = o->regions.rbegin(); r != o->regions.rend(); ++r) {
      view.location = std::string(1, r->region);
      for (int k = 0; k < r->count; ++k) history->push_back(view);
    }
  }
}

}  // namespace

constexpr auto kSceneEventKindNames = MakeEnumTable<SceneEventKind>({{SceneEventKind::kInitial, "O_initial"},
                                                                      {SceneEventKind::kNew, "O_new"},
                                                                      {SceneEventKind::kMoved, "O_moved"},
                                                                      {SceneEventKind::kChanged, "I_changed"}});

std::string_view SceneEventKindName(SceneEventKind kind) { return kSceneEventKindNames.Name(kind); }

// ---------------------------------------------------------------------------------------------
// SceneEventTracker

void SceneEventTracker::StartTask(double sim_time_s) {
  task_start_s_ = sim_time_s;
  started_ = true;
  initial_emitted_ = false;
  change_pending_ = false;
  object_memory_ = memory::ObjectMemory();
  last_xy_.clear();
  new_objects_.clear();
}

std::vector<SceneEvent> SceneEventTracker::Update(const perception::Observation& obs) {
  if (!started_) StartTask(obs.sim_time_s);
  std::vector<SceneEvent> events;
  const double t = obs.sim_time_s;
  SceneEvent initial{SceneEventKind::kInitial, t, {}}, fresh{SceneEventKind::kNew, t, {}}, moved{SceneEventKind::kMoved, t, {}};
  std::set<std::string> seen;
  for (const auto& d : obs.detections) {
    seen.insert(d.label);
    const Eigen::Vector2d xy = d.position_world_m.head<2>();
    const bool is_new = object_memory_.Observe(d.label, {t, {{"x_m", xy.x()}, {"y_m", xy.y()}}});
    if (is_new) {
      if (!initial_emitted_ || t - task_start_s_ < timing_.new_grace_s) {
        initial.objects.push_back(d.label);
      } else {
        fresh.objects.push_back(d.label);
        new_objects_.insert(d.label);
      }
    } else if (auto it = last_xy_.find(d.label); it != last_xy_.end() && (it->second - xy).norm() > timing_.move_threshold_m) {
      moved.objects.push_back(d.label);
    } else if (it == last_xy_.end()) {
      moved.objects.push_back(d.label);  // seen before in this task, gone for a while, back again
    }
    last_xy_[d.label] = xy;
  }
  // objects that vanished from view changed the scene too
  bool vanished = false;
  for (auto it = last_xy_.begin(); it != last_xy_.end();) {
    if (!seen.count(it->first)) {
      vanished = true;
      it = last_xy_.erase(it);
    } else {
      ++it;
    }
  }
  // the first look, and objects first seen later inside the grace window, are O_initial; objects
  // put down after the first look (a user setting the desk up) change the scene
  const bool late_initial = initial_emitted_ && !initial.objects.empty();
  if (!initial_emitted_ || !initial.objects.empty()) {
    initial_emitted_ = true;
    events.push_back(initial);
  }
  if (!fresh.objects.empty()) events.push_back(fresh);
  if (!moved.objects.empty()) events.push_back(moved);
  // I_changed follows moves (and removals); a new object alone is the reasoner's business (O_new)
  if (!moved.objects.empty() || vanished || late_initial) {
    change_pending_ = true;
    last_change_s_ = t;
  } else if (change_pending_ && t - last_change_s_ >= timing_.stillness_s) {
    change_pending_ = false;
    SceneEvent changed{SceneEventKind::kChanged, t, {}};
    for (const auto& d : obs.detections) changed.objects.push_back(d.label);
    events.push_back(changed);
  }
  return events;
}

// ---------------------------------------------------------------------------------------------
// DecisionPipeline

DecisionPipeline::DecisionPipeline(PipelineOptions options, reasoning::Reasoner& reasoner, memory::Store* store, const geometry::Desk& desk)
    : options_(std::move(options)), reasoner_(reasoner), store_(store), desk_(desk), resolver_(desk), tracker_(options_.timing) {
  if (options_.config == reasoning::AblationConfig::kS3 && !store_) throw InputError("pipeline", "store", "S3 needs a per-user store");
  if (options_.config != reasoning::AblationConfig::kS3) store_ = nullptr;  // S1 and S2 have no β
  if (store_) policy_.emplace(*store_);
}

void DecisionPipeline::StartTask(double sim_time_s) {
  alpha_.ResetTask();
  tracker_.StartTask(sim_time_s);
}

void DecisionPipeline::SwitchUser(const std::optional<std::string>& user) {
  if (user == user_) return;
  // tidy_ups: the desk as the leaving user left it, filed under that user before anything else
  if (unsaved_ && store_ && user_) Commit(*unsaved_, *user_);
  unsaved_.reset();
  after_trigger_ = false;
  first_of_visit_ = user.has_value();
  user_ = user;
  alpha_.ResetTask();  // the cache is flushed when the user changes
  if (user) alpha_.Set(memory::keys::kActiveUser, *user);
  else alpha_.Erase(memory::keys::kActiveUser);
  if (user && store_) store_->EnsureUser(*user, *user);  // a confirmed user has a (possibly empty) history
}

constexpr auto kCommitPolicyNames =
    MakeEnumTable<CommitPolicy>({{CommitPolicy::kEveryChange, "every_change"}, {CommitPolicy::kTidyUps, "tidy_ups"}});

CommitPolicy ParseCommitPolicy(std::string_view name, const std::string& field) {
  return kCommitPolicyNames.Parse(name, field, "", "commit policy");
}

std::string_view CommitPolicyName(CommitPolicy policy) { return kCommitPolicyNames.Name(policy); }

void DecisionPipeline::Commit(const perception::Observation& obs, const std::string& user) {
  store_->EnsureUser(user, user);
  memory::Record r;
  r.user_id = user;
  r.timestamp_unix_s = kTimestampBase + obs.sim_time_s;
  r.action_type = memory::ActionType::kSceneSnapshot;
  r.episode = options_.episode;
  for (const auto& d : obs.detections) {
    memory::Item it;
    it.object_name = d.label;
    it.tags = d.tags;
    it.tags[kClassTag] = d.class_name;  // the class word history views are named by
    it.x_m = d.position_world_m.x();
    it.y_m = d.position_world_m.y();
    it.z_m = d.position_world_m.z();
    it.region = desk_.RegionAt(it.x_m, it.y_m).value_or(0);
    it.bbox_px = d.bbox_px;
    r.items.push_back(std::move(it));
  }
  if (store_->AddRecord(r)) ++snapshots_committed_;
}

void DecisionPipeline::RecordExecution(const std::optional<std::string>& user, const std::string& label, char target_region,
                                       std::string_view status, double latency_s, double sim_time_s) {
  if (!store_ || !user) return;
  store_->EnsureUser(*user, *user);
  memory::Record r;
  r.user_id = *user;
  r.timestamp_unix_s = kTimestampBase + sim_time_s;
  r.action_type = memory::ActionType::kRobotAction;
  r.episode = options_.episode;
  r.task = "place " + label;
  r.target = target_region ? std::string(1, target_region) : std::string();
  r.status = std::string(status);
  r.latency_s = latency_s;
  store_->AddRecord(r);
}

std::vector<SceneEvent> DecisionPipeline::Observe(const perception::Observation& obs, const std::optional<std::string>& active_user) {
  SwitchUser(active_user);
  auto events = tracker_.Update(obs);
  for (const auto& e : events) {
    alpha_.Set(memory::keys::kSceneEvent, {{"kind", SceneEventKindName(e.kind)}, {"sim_time_s", e.sim_time_s}, {"objects", e.objects}});
    if (e.kind == SceneEventKind::kInitial) alpha_.Set(memory::keys::kSceneInitial, SnapshotJson(obs, desk_));
    if (e.kind != SceneEventKind::kChanged || !store_ || !user_) continue;
    if (options_.commit_policy == CommitPolicy::kEveryChange || after_trigger_ || first_of_visit_) {
      Commit(obs, *user_);
      unsaved_.reset();
      after_trigger_ = first_of_visit_ = false;
    } else {
      unsaved_ = obs;
    }
  }
  // a tidy that changed nothing has no outcome to commit
  if (after_trigger_ && !tracker_.change_pending() && obs.sim_time_s - trigger_time_s_ >= tracker_.timing().stillness_s) {
    after_trigger_ = false;
  }
  return events;
}

std::vector<std::string> DecisionPipeline::TidySet(const perception::Observation& obs) const {
  std::vector<std::string> fresh, known;
  for (const auto& d : obs.detections) {
    if (!desk_.RegionAt(d.position_world_m.x(), d.position_world_m.y())) continue;
    (tracker_.new_objects().count(d.label) ? fresh : known).push_back(d.label);
  }
  if (options_.scope == DecideScope::kNewOnly) return fresh;
  fresh.insert(fresh.end(), known.begin(), known.end());
  return fresh;
}

Decision DecisionPipeline::Decide(const std::string& object, const perception::Observation& obs, const std::optional<std::string>& user) {
  SwitchUser(user);
  Decision d;
  d.object = object;
  d.user = user.value_or("");
  d.perception_ms = obs.elapsed_ms;
  alpha_.Set(memory::keys::kRecommend, 1);
  const perception::Detection* self = FindDetection(obs.detections, object);
  if (!self) {
    d.failure = "not seen on the desk";
    return d;
  }
  const auto current_region = desk_.RegionAt(self->position_world_m.x(), self->position_world_m.y());
  d.is_new = tracker_.new_objects().count(object) > 0;

  // S3, a known object: the history map, no reasoner
  if (store_ && user_ && !d.is_new) {
    const auto t0 = Clock::now();
    const auto region = policy_->TargetRegion(*user_, object);
    d.memory_ms = MsSince(t0);
    if (region) {
      d.source = "history";
      d.decided_region = *region;
    }
  }
  if (!d.decided_region) {
    d.source = "reasoner";
    reasoning::PlacementQuery q;
    q.user_id = d.user;
    ReasonerScene scene = ViewScene(obs.detections, desk_, object);
    q.current_objects = scene.objects;
    q.new_object = ViewOf(*self);
    for (const auto& [letter, _] : desk_.LetterToCoord()) q.candidates.push_back(std::string(1, letter));
    if (store_ && user_) {
      const auto t0 = Clock::now();
      AppendHistory(store_->Summarize(*user_), &q.history);
      // the prompt's summary is built from these views (HistorySummaryText), never from β's names
      d.memory_ms += MsSince(t0);
    }
    auto decision = reasoner_.Decide(q, options_.config);
    if (decision.ok() && !decision.next_to.empty()) {
      const auto it = scene.label_of.find(decision.next_to);
      decision.next_to = it != scene.label_of.end() ? it->second : std::string();
    }
    d.query = std::move(q);
    d.reasoning_ms = decision.latency_ms;
    if (decision.ok()) d.decided_region = decision.location[0];
    else d.failure = "reasoner: " + decision.error;
    alpha_.Set(memory::keys::kPlacementPrompt, decision.prompt.empty() ? decision.answer_text : decision.prompt);
    d.reasoning = std::move(decision);
  }
  if (!d.decided_region) return d;

  if (current_region && *current_region == d.decided_region) {
    d.already_in_place = true;
    d.target = {true, self->footprint.center_xy_m, self->footprint.yaw_rad, self->footprint.half_extents_m, d.decided_region, ""};
  } else {
    if (d.reasoning && !d.reasoning->next_to.empty()) d.target = resolver_.NextTo(object, d.reasoning->next_to, obs.detections, obs.sim_time_s);
    if (!d.target.found || d.target.region != d.decided_region) {
      // beside the neighbour but outside the decided region is not what was decided
      d.target = resolver_.InRegionOrNearest(object, d.decided_region, obs.detections, obs.sim_time_s);
    }
    if (!d.target.found) d.failure = d.target.reason;
  }
  alpha_.Set(memory::keys::kRecommendedPosition, {{"object", object},
                                                  {"region", std::string(1, d.decided_region)},
                                                  {"xy_m", {d.target.xy_m.x(), d.target.xy_m.y()}},
                                                  {"source", d.source}});
  alpha_.Set(memory::keys::kRecommendedPositionFlag, 1);
  return d;
}

// ---------------------------------------------------------------------------------------------
// What a reasoner is shown

reasoning::ObjectView ViewOf(const perception::Detection& detection) {
  return {detection.class_name.empty() ? std::string("object") : detection.class_name, detection.tags, ""};
}

ReasonerScene ViewScene(const std::vector<perception::Detection>& detections, const geometry::Desk& desk, const std::string& exclude) {
  ReasonerScene scene;
  std::map<std::string, int> namesakes;
  // namesakes are numbered by where they are (x, then y), never by their labels, which are
  // library names that sort by colour and material
  std::vector<const perception::Detection*> order;
  for (const auto& d : detections) order.push_back(&d);
  std::stable_sort(order.begin(), order.end(), [](const perception::Detection* a, const perception::Detection* b) {
    if (a->position_world_m.x() != b->position_world_m.x()) return a->position_world_m.x() < b->position_world_m.x();
    return a->position_world_m.y() < b->position_world_m.y();
  });
  for (const auto* dp : order) {
    const auto& d = *dp;
    if (d.label == exclude) continue;
    const auto r = desk.RegionAt(d.position_world_m.x(), d.position_world_m.y());
    if (!r) continue;
    reasoning::ObjectView v = ViewOf(d);
    const int n = ++namesakes[v.name];
    if (n > 1) v.name += " " + std::to_string(n);
    v.location = std::string(1, *r);
    scene.label_of[v.name] = d.label;
    scene.objects.push_back(std::move(v));
  }
  return scene;
}

void DecisionPipeline::FinishTrigger(double sim_time_s) {
  after_trigger_ = options_.commit_policy == CommitPolicy::kTidyUps;
  trigger_time_s_ = sim_time_s;
  alpha_.Set(memory::keys::kRecommend, 0);
  alpha_.Set(memory::keys::kRecommendedPositionFlag, 0);
}

}  // namespace hitf::pipeline
