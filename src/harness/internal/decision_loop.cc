#include "harness/internal/decision_loop.h"

#include "harness/internal/feasibility.h"
#include "harness/rater.h"

namespace hitf::harness::internal {
namespace {

// rates the region a decision names against the row's preferred region (none named: 1)
void RateDecision(char region, DecisionRow& row) {
  row.distance = region ? RegionDistance(region, row.preferred_region[0]) : -1;
  row.likert = region ? LikertOfDistance(row.distance) : 1;
}

char RegionOf(const reasoning::PlacementDecision& d) { return d.ok() ? d.location[0] : char(0); }

// the reasoner's part of a row (or "history" for a decision from β's frequencies)
void FillReasoning(const pipeline::Decision& d, DecisionRow& row) {
  row.source = d.source;
  row.is_new = d.is_new;
  row.already_in_place = d.already_in_place;
  row.decided_region = EpisodeState::Letter(d.decided_region);
  row.failure = d.failure;
  if (d.reasoning) {
    row.backend = d.reasoning->backend;
    row.next_to = d.reasoning->next_to;
    row.fallback = d.reasoning->fallback;
    row.fallback_reason = d.reasoning->fallback_reason;
    row.analysis = d.reasoning->analysis;
    row.rationale = d.reasoning->rationale;
  } else {
    row.backend = "history";
  }
  row.perception_ms = d.perception_ms;
  row.memory_ms = d.memory_ms;
  row.reasoning_ms = d.reasoning_ms;
  row.latency_ms = d.latency_ms();
}

}  // namespace

DecisionLoop::DecisionLoop(EpisodeState& state, Sensing& sensing, Recorder& recorder)
    : s_(state), sensing_(sensing), recorder_(recorder), feasibility_(*state.world, *state.executor) {
  s_.pipeline->SetPlacementCheck(&feasibility_);
  if (s_.options.baselines) {
    // the ceiling reads the seated user's hidden rules for the object being decided (set in AskBaselines)
    oracle_ = reasoning::MakeOracleReasoner([this](const reasoning::PlacementQuery&) { return truth_; });
    majority_ = reasoning::MakeMajorityReasoner();
  }
}

void DecisionLoop::Tidy(int index) {
  const UserProfile& rater = s_.users.at(*s_.seated);
  recorder_.Picture(index, "before");
  const auto first = sensing_.Look();
  // the objects this tidy should decide, by ground truth: every object on the desk, or (new
  // objects only) those added in this task; one perception misses gets a row rated 1
  std::set<std::string> expected;
  for (const auto& state : s_.world->ObjectStates()) {
    if (state.on_desk && (!s_.options.new_only || s_.added_this_task.count(state.name))) expected.insert(state.name);
  }
  for (const auto& label : s_.pipeline->TidySet(first)) DecideAndExecute(index, rater, label, expected);
  for (const auto& object : expected) s_.result.decisions.push_back(MissedRow(index, rater, object));
  s_.pipeline->FinishTrigger(s_.world->time_s());
  recorder_.Picture(index, "after");
  sensing_.Wait(s_.options.after_tidy_s);
}

// one object of the tidy: the decision on a fresh look, its execution, the user's ratings of both
// and the baselines at the same point
void DecisionLoop::DecideAndExecute(int index, const UserProfile& rater, const std::string& label, std::set<std::string>& expected) {
  const auto obs = sensing_.Look();
  const auto believed = sensing_.Believed();
  const auto d = [&] {
    auto timed = s_.result.stages.Time("decide");
    return s_.pipeline->Decide(label, obs, believed);
  }();
  const auto truth = sensing_.truth_of_label().find(label);
  if (truth == sensing_.truth_of_label().end()) {
    // the desk holds nothing where perception saw this: nothing to move and nothing to rate
    ++s_.result.phantom_decisions;
    s_.Event("phantom " + label);
    return;
  }
  const std::string object = truth->second;
  if (!expected.erase(object)) {
    // a second detection of an object already decided in this tidy, or (new objects only) an
    // object perception took for new that is not: not executed, not rated, counted
    ++s_.result.extra_decisions;
    return;
  }
  DecisionRow row = RowAt(index, rater, object);
  row.perceived = label;
  row.believed_user = believed.value_or("");
  FillReasoning(d, row);
  row.user_split = rater.split;
  // the decision is rated on the region it names; the execution below on where the object rests
  row.preferred_region = EpisodeState::Letter(rater.PreferredRegion(s_.library.Get(object)));
  RateDecision(d.decided_region, row);
  if (d.query) row.stratum = Inferable(object, obs, believed, rater) ? "inferable" : "not_inferable";
  recorder_.ShowDecision(object, row, rater, false);  // while the arm acts on it
  bool placed = false;
  Execute(label, object, d, obs, believed, row, placed);
  RateRest(rater, object, placed, row);
  // the baselines at the same point, on the same query (rated, never executed)
  if (d.query && oracle_) {
    auto timed = s_.result.stages.Time("baselines");
    AskBaselines(*d.query, row, index);
  }
  recorder_.ShowDecision(object, row, rater, true);
  s_.result.decisions.push_back(std::move(row));
}

// the executor on the decided target (when there is one): room made first where the target asks
// for it, then the placement, confirmed by the next desk look and retried once where that look
// does not find the object at its target; the row's status and timings
void DecisionLoop::Execute(const std::string& label, const std::string& object, const pipeline::Decision& d,
                           const perception::Observation& obs, const std::optional<std::string>& believed, DecisionRow& row, bool& placed) {
  if (d.target.found) {
    row.target_region = EpisodeState::Letter(d.target.region);
    row.target_x_m = d.target.xy_m.x();
    row.target_y_m = d.target.xy_m.y();
    if (d.target.region != d.decided_region) row.target_note = d.target.reason;
  }
  if (d.already_in_place) {
    placed = true;
    row.status = DecisionOutcome::kAlreadyInPlace;
    return;
  }
  if (!d.target.found) {
    row.status = DecisionOutcome::kNoTarget;
    return;
  }
  perception::Observation now = obs;
  pipeline::Target target = d.target;
  if (!d.target.make_room.empty()) {
    bool slid = true;
    for (const auto& move : d.target.make_room) {
      if (!(slid = SlideAside(move, now, row))) break;
      ++row.made_room;
    }
    now = sensing_.Look();  // the desk after the slides
    // the target asked again of the new look: a slide that failed leaves it taken, and one that
    // went may have left the moved object where the fingers need room; the planned spot stands
    // where the region has no other and the room was made
    const pipeline::Target again = s_.pipeline->Retarget(label, d.decided_region, now);
    if (again.found && (again.region == d.decided_region || !slid)) {
      target = again;
      row.target_region = EpisodeState::Letter(target.region);
      row.target_x_m = target.xy_m.x();
      row.target_y_m = target.xy_m.y();
      if (target.region != d.decided_region) row.target_note += "; " + target.reason;
    }
  }
  const geometry::Footprint at{target.xy_m, target.half_extents_m, target.yaw_rad};
  auto outcome = PlaceOnce(label, object, at, now, row);
  placed = planning::ObjectMayHaveMoved(outcome.status);
  if (placed) {
    auto after = sensing_.Look();
    row.confirmed = SeenAt(after, at);
    // the object where the look found it (perception kept its label), away from its target
    const auto truth = sensing_.truth_of_label().find(label);
    if (!row.confirmed && pipeline::FindDetection(after.detections, label) && truth != sensing_.truth_of_label().end() &&
        truth->second == object) {
      // placed again, once; a retry that moves nothing (refused, or the grasp failed) leaves the
      // first outcome standing
      row.retried = true;
      const auto retry = PlaceOnce(label, object, at, after, row);
      row.target_note += (row.target_note.empty() ? "" : "; ") + std::string("retried: ") +
                         std::string(planning::ExecutionStatusName(retry.status));
      if (planning::ObjectMayHaveMoved(retry.status)) {
        outcome = retry;
        row.confirmed = SeenAt(sensing_.Look(), at);
      }
    }
  }
  row.status = OutcomeOf(outcome.status);
  if (!outcome.ok()) row.failure = outcome.detail;
  row.grasp = outcome.grasp;
  if (believed && s_.HasStore() && sensing_.StrangerSeated()) ++s_.result.stranger_writes;  // the robot_action record below
  s_.pipeline->RecordExecution(believed, label, target.region, std::string(DecisionOutcomeName(row.status)), row.latency_ms / 1000,
                               s_.world->time_s());
}

// one placement through the executor, its timings added to the row's
planning::ExecutionOutcome DecisionLoop::PlaceOnce(const std::string& label, const std::string& object, const geometry::Footprint& at,
                                                   const perception::Observation& obs, DecisionRow& row) {
  const auto outcome = [&] {
    auto timed = s_.result.stages.Time("arm");
    return s_.executor->Place(*s_.world, PlaceRequestFor(label, object, at, obs.detections));
  }();
  row.plan_ms += 1000 * outcome.plan_time_s;
  row.execution_sim_s += outcome.sim_time_s;
  row.execution_wall_s += outcome.wall_s;
  return outcome;
}

// slides one of the region's objects aside (to make room), through the executor; whether it went
bool DecisionLoop::SlideAside(const pipeline::MakeRoomMove& move, const perception::Observation& obs, DecisionRow& row) {
  const auto truth = sensing_.truth_of_label().find(move.object);
  if (truth == sensing_.truth_of_label().end()) return false;  // nothing there to move
  const geometry::Footprint at{move.xy_m, move.half_extents_m, move.yaw_rad};
  const auto outcome = PlaceOnce(move.object, truth->second, at, obs, row);
  row.target_note += (row.target_note.empty() ? "" : "; ") + std::string("slid ") + move.object + " aside: " +
                     std::string(planning::ExecutionStatusName(outcome.status));
  s_.Event("make room: " + move.object + " " + std::string(planning::ExecutionStatusName(outcome.status)));
  return outcome.ok();
}

// whether a look shows an object at the target: a detection centred within the executor's
// tolerance of it, plus perception's own error (an object that fell over where it was set down
// counts: this arm cannot stand it up again)
bool DecisionLoop::SeenAt(const perception::Observation& look, const geometry::Footprint& at) const {
  constexpr double kPerceptionSlack_m = 0.01;
  for (const auto& det : look.detections) {
    if ((det.footprint.center_xy_m - at.center_xy_m).norm() <= planning::ExecutorConfig{}.max_target_error_m + kPerceptionSlack_m) return true;
  }
  return false;
}

// the user's rating of where the object came to rest
void DecisionLoop::RateRest(const UserProfile& rater, const std::string& object, bool placed, DecisionRow& row) const {
  const auto rest = s_.world->ObjectStateOf(object);
  const Rating rating = Rate(rater, s_.library.Get(object), rest, placed);
  row.rest_x_m = rest.position_world_m.x();
  row.rest_y_m = rest.position_world_m.y();
  row.rest_region = EpisodeState::Letter(rating.rest);
  row.execution_likert = rating.likert;
  row.execution_distance = rating.distance;
}

// a row for deciding `object` at step `index`, rated by `rater`: where and when, nothing decided yet
DecisionRow DecisionLoop::RowAt(int index, const UserProfile& rater, const std::string& object) const {
  DecisionRow row;
  row.episode = s_.script.name;
  row.config = s_.ConfigLabel();
  row.seed = s_.options.seed;
  row.step = index;
  row.session = s_.script.steps[size_t(index)].session;
  row.user = rater.user_id;
  row.object = object;
  row.lighting = s_.world->lighting().name;
  return row;
}

// a decision perception made impossible: an object on the desk that no detection was; rated 1
DecisionRow DecisionLoop::MissedRow(int index, const UserProfile& rater, const std::string& object) {
  DecisionRow row = RowAt(index, rater, object);
  row.source = row.backend = "not_perceived";
  row.is_new = s_.added_this_task.count(object) > 0;
  row.user_split = rater.split;
  row.preferred_region = EpisodeState::Letter(rater.PreferredRegion(s_.library.Get(object)));
  row.status = DecisionOutcome::kNotPerceived;
  row.failure = "perception did not see it";
  RateDecision(0, row);
  RateRest(rater, object, false, row);
  return row;
}

// the oracle, random and majority baselines on the policy's query at the policy's decision point
// (`row`): one row each, rated and never executed. The random floor draws kRandomDraws times from
// a stream seeded by the point alone, not by how many decisions came before.
void DecisionLoop::AskBaselines(const reasoning::PlacementQuery& query, const DecisionRow& row, int index) {
  truth_ = row.preferred_region;
  const auto random = reasoning::MakeRandomReasoner(SubSeed(s_.base_seed, "baseline.random." + std::to_string(index) + "." + row.object));
  for (reasoning::Reasoner* baseline : {oracle_.get(), random.get(), majority_.get()}) {
    s_.result.decisions.push_back(BaselineRow(*baseline, query, row, baseline == random.get()));
  }
  truth_.reset();
}

// one baseline's row at the policy's decision point: its decision, no execution; with `draws`, the
// mean rating of its further draws (the first is the row's decision)
DecisionRow DecisionLoop::BaselineRow(reasoning::Reasoner& baseline, const reasoning::PlacementQuery& query, const DecisionRow& row,
                                      bool draws) {
  const auto bd = baseline.Decide(query, s_.options.config);
  const char region = RegionOf(bd);
  DecisionRow br = row;
  br.policy = br.backend = std::string(baseline.name());
  br.source = "baseline";
  br.status = DecisionOutcome::kNotExecuted;
  br.fallback = br.already_in_place = false;
  br.fallback_reason.clear();
  br.next_to = bd.next_to;
  br.analysis = bd.analysis;
  br.rationale = bd.rationale;
  br.target_region.clear();
  br.rest_region.clear();
  br.target_x_m = br.target_y_m = br.rest_x_m = br.rest_y_m = 0;
  br.execution_likert = 1;
  br.execution_distance = -1;
  br.perception_ms = br.memory_ms = 0;
  br.grasp.clear();
  br.target_note.clear();
  br.made_room = 0;
  br.retried = br.confirmed = false;
  br.plan_ms = br.execution_sim_s = br.execution_wall_s = 0;
  br.latency_ms = br.reasoning_ms = bd.latency_ms;
  br.decided_region = region ? std::string(1, region) : std::string();
  br.failure = bd.ok() ? std::string() : bd.error;
  RateDecision(region, br);
  br.draws_mean_likert = br.likert;
  if (draws) {
    double sum = br.likert;
    DecisionRow draw = br;
    for (int k = 1; k < kRandomDraws; ++k) {
      RateDecision(RegionOf(baseline.Decide(query, s_.options.config)), draw);
      sum += draw.likert;
    }
    br.draws_mean_likert = sum / kRandomDraws;
  }
  return br;
}

// does the evidence this config sees (the desk's other objects; in S3 also the believed user's
// history in β, at each object's modal region) hold an object that the rater's rules send to the
// same region by the same rule, shown in that region?
bool DecisionLoop::Inferable(const std::string& object, const perception::Observation& obs, const std::optional<std::string>& believed,
                             const UserProfile& rater) const {
  const size_t rule = rater.RuleIndex(s_.library.Get(object));
  const char region = rater.rules[rule].region;
  // an object of the same rule shown where that rule puts it
  auto shows_rule = [&](const std::string& name, std::optional<char> at) {
    const auto* info = s_.library.Find(name);
    return name != object && info && at == region && rater.RuleIndex(*info) == rule;
  };
  const auto& desk = s_.world->manifest().desk;
  const auto& truth_of_label = sensing_.truth_of_label();
  for (const auto& d : obs.detections) {
    const auto truth = truth_of_label.find(d.label);
    if (truth != truth_of_label.end() && shows_rule(truth->second, desk.RegionAt(d.position_world_m.x(), d.position_world_m.y()))) return true;
  }
  if (s_.store && believed && s_.options.config == reasoning::AblationConfig::kS3) {
    // β keeps perceived labels: the objects they were when last seen
    const auto& ever = sensing_.ever_truth_of_label();
    for (const auto& o : s_.store->Summarize(*believed).objects) {
      const auto truth = ever.find(o.object_name);
      if (o.modal_region && truth != ever.end() && shows_rule(truth->second, o.modal_region)) return true;
    }
  }
  return false;
}

}  // namespace hitf::harness::internal
