// Decision rows as results files hold them (decisions.jsonl), and back.
#include "common/enum_table.h"
#include "harness/episode.h"

namespace hitf::harness {
namespace {

constexpr auto kDecisionOutcomeNames = MakeEnumTable<DecisionOutcome>({
    {DecisionOutcome::kPlaced, "placed"},
    {DecisionOutcome::kTargetOccupied, "target_occupied"},
    {DecisionOutcome::kOffDesk, "off_desk"},
    {DecisionOutcome::kOutsideWorkspace, "outside_workspace"},
    {DecisionOutcome::kFellOver, "fell_over"},
    {DecisionOutcome::kMissedTarget, "missed_target"},
    {DecisionOutcome::kUnknownObject, "unknown_object"},
    {DecisionOutcome::kNotSeen, "not_seen"},
    {DecisionOutcome::kNoIk, "no_ik"},
    {DecisionOutcome::kNoPlan, "no_plan"},
    {DecisionOutcome::kGraspFailed, "grasp_failed"},
    {DecisionOutcome::kDropped, "dropped"},
    {DecisionOutcome::kCollision, "collision"},
    {DecisionOutcome::kAlreadyInPlace, "already_in_place"},
    {DecisionOutcome::kNoTarget, "no_target"},
    {DecisionOutcome::kNotPerceived, "not_perceived"},
    {DecisionOutcome::kNotExecuted, "not_executed"},
});

}  // namespace

std::string_view DecisionOutcomeName(DecisionOutcome outcome) { return kDecisionOutcomeNames.Name(outcome); }

DecisionOutcome ParseDecisionOutcome(std::string_view name, const std::string& file, const std::string& field) {
  return kDecisionOutcomeNames.Parse(name, file, field, "outcome");
}

DecisionOutcome OutcomeOf(planning::ExecutionStatus status) {
  // the executor's statuses carry the same names
  return ParseDecisionOutcome(planning::ExecutionStatusName(status), "ExecutionStatus", "");
}

bool IsAttempt(DecisionOutcome outcome) {
  return outcome != DecisionOutcome::kAlreadyInPlace && outcome != DecisionOutcome::kNoTarget && outcome != DecisionOutcome::kNotPerceived &&
         outcome != DecisionOutcome::kNotExecuted;
}

nlohmann::json DecisionRow::ToJson() const {
  return {{"episode", episode}, {"seed", seed}, {"step", step}, {"config", config}, {"user", user}, {"believed_user", believed_user},
          {"object", object}, {"perceived", perceived}, {"is_new", is_new}, {"source", source}, {"backend", backend}, {"fallback", fallback},
          {"fallback_reason", fallback_reason}, {"next_to", next_to}, {"decided_region", decided_region},
          {"target_region", target_region}, {"target_xy_m", {target_x_m, target_y_m}}, {"status", DecisionOutcomeName(status)}, {"failure", failure},
          {"already_in_place", already_in_place}, {"rest_xy_m", {rest_x_m, rest_y_m}}, {"rest_region", rest_region},
          {"preferred_region", preferred_region}, {"analysis", analysis}, {"rationale", rationale}, {"likert", likert}, {"distance", distance},
          {"execution_likert", execution_likert}, {"execution_distance", execution_distance},
          {"draws_mean_likert", draws_mean_likert}, {"policy", policy}, {"user_split", user_split}, {"session", session},
          {"stratum", stratum}, {"lighting", lighting},
          {"latency_ms", latency_ms}, {"perception_ms", perception_ms}, {"memory_ms", memory_ms}, {"reasoning_ms", reasoning_ms},
          {"grasp", grasp}, {"plan_ms", plan_ms}, {"execution_sim_s", execution_sim_s}, {"execution_wall_s", execution_wall_s},
          {"target_note", target_note}, {"made_room", made_room}, {"retried", retried}, {"confirmed", confirmed}};
}

DecisionRow DecisionRow::FromJson(const nlohmann::json& j, const std::string& where) {
  JsonReader r(j, where);
  if (!j.is_object()) r.Fail("", "a decision row must be a JSON object");
  DecisionRow d;
  for (auto [key, field] : {std::pair<const char*, std::string*>{"episode", &d.episode}, {"config", &d.config}, {"user", &d.user},
                            {"believed_user", &d.believed_user}, {"object", &d.object}, {"perceived", &d.perceived},
                            {"source", &d.source}, {"backend", &d.backend}, {"fallback_reason", &d.fallback_reason},
                            {"next_to", &d.next_to}, {"decided_region", &d.decided_region}, {"target_region", &d.target_region},
                            {"failure", &d.failure}, {"rest_region", &d.rest_region},
                            {"preferred_region", &d.preferred_region}, {"analysis", &d.analysis}, {"rationale", &d.rationale},
                            {"policy", &d.policy}, {"user_split", &d.user_split}, {"stratum", &d.stratum}, {"lighting", &d.lighting},
                            {"grasp", &d.grasp}}) {
    *field = r.String(key);
  }
  d.status = ParseDecisionOutcome(r.String("status"), where, r.PathOf("status"));
  const int64_t seed = r.Integer("seed");
  if (seed < 0) r.Fail("seed", "must not be negative");
  d.seed = uint64_t(seed);
  for (auto [key, field] : {std::pair<const char*, int*>{"step", &d.step}, {"likert", &d.likert}, {"distance", &d.distance},
                            {"execution_likert", &d.execution_likert}, {"execution_distance", &d.execution_distance},
                            {"session", &d.session}}) {
    *field = int(r.Integer(key));
  }
  for (auto [key, field] : {std::pair<const char*, bool*>{"is_new", &d.is_new}, {"fallback", &d.fallback},
                            {"already_in_place", &d.already_in_place}}) {
    *field = r.Bool(key);
  }
  for (auto [key, field] : {std::pair<const char*, double*>{"draws_mean_likert", &d.draws_mean_likert}, {"latency_ms", &d.latency_ms},
                            {"perception_ms", &d.perception_ms}, {"memory_ms", &d.memory_ms}, {"reasoning_ms", &d.reasoning_ms},
                            {"plan_ms", &d.plan_ms}, {"execution_sim_s", &d.execution_sim_s}, {"execution_wall_s", &d.execution_wall_s}}) {
    *field = r.Number(key);
  }
  // the closed loop's fields came later: rows without them read as before it
  d.target_note = r.String("target_note", "");
  d.made_room = int(r.Integer("made_room", 0));
  d.retried = r.Bool("retried", false);
  d.confirmed = r.Bool("confirmed", false);
  const auto target = r.Numbers("target_xy_m", 2), rest = r.Numbers("rest_xy_m", 2);
  d.target_x_m = target[0], d.target_y_m = target[1], d.rest_x_m = rest[0], d.rest_y_m = rest[1];
  return d;
}

const std::vector<std::string>& DecisionRow::WallClockFields() {
  static const std::vector<std::string> fields = {"latency_ms", "perception_ms", "memory_ms", "reasoning_ms", "plan_ms", "execution_wall_s"};
  return fields;
}

nlohmann::json IdentityWindows::ToJson() const {
  return {{"genuine", genuine}, {"false_rejects", false_rejects}, {"misidentified", misidentified}, {"impostor", impostor},
          {"false_accepts", false_accepts}};
}

IdentityWindows IdentityWindows::FromJson(const nlohmann::json& json) {
  return {json.value("genuine", 0), json.value("false_rejects", 0), json.value("misidentified", 0), json.value("impostor", 0),
          json.value("false_accepts", 0)};
}

IdentityWindows& IdentityWindows::operator+=(const IdentityWindows& other) {
  genuine += other.genuine;
  false_rejects += other.false_rejects;
  misidentified += other.misidentified;
  impostor += other.impostor;
  false_accepts += other.false_accepts;
  return *this;
}

}  // namespace hitf::harness
