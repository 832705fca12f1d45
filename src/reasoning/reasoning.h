// hitf_reasoning: the placement reasoner. The paper's prompt (per ablation config) and the parser
// of its three-line answer contract; and the Reasoner interface with its backends, chosen by
// name: embedded (offline, deterministic, WordNet-based; the default), openai (any
// OpenAI-compatible endpoint, with a response cache and a fallback to embedded), replay (answers
// recorded in a file), exec (a policy in any language over a JSONL pipe). The OpenAI-compatible
// chat client and its LlmConfig are in reasoning/llm_client.h. Independent of MuJoCo.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/common.h"
#include "memory/memory.h"
#include "reasoning/llm_client.h"  // LlmConfig, held by ReasonerOptions

namespace hitf::reasoning {

/// Which evidence the reasoner may see (the paper's ablations): S1 names and positions only, S2
/// adds attribute tags, S3 adds the per-user history summary.
enum class AblationConfig { kS1, kS2, kS3 };
/// "S1" | "S2" | "S3" (case-insensitive); throws InputError otherwise.
AblationConfig ParseAblationConfig(std::string_view name);
std::string_view AblationConfigName(AblationConfig config);

/// An object as the reasoner sees it: name, attribute tags, and where it is (a desk region
/// letter or a named receptacle; empty when unknown).
struct ObjectView {
  std::string name;
  std::map<std::string, std::string> tags;
  std::string location;
};

/// The prompt template with the paper's placeholders {history_summary}, {current_objects_summary},
/// {new_object['name']} and {new_object['tags']} ({new_object_name} / {new_object_tags} also work).
class PromptTemplate {
 public:
  /// Reads a template file; InputError if unreadable or a placeholder is missing.
  static PromptTemplate Load(const std::filesystem::path& path);
  /// The shipped template, assets/prompts/placement.txt: the paper's Appendix-B prompt word for word.
  static PromptTemplate LoadDefault();
  /// The shipped alternative, assets/prompts/placement_strict.txt: the paper's prompt with an
  /// instruction that <OBJECT_NAME> be a desk item spelled as listed and tighter wording of the
  /// Analysis and Rationale lines (fewer unparseable answers from small models).
  static PromptTemplate LoadStrict();
  /// The prompt for a new object. The history summary is used only in S3 and tags only from S2
  /// on; what a config may not see is left out, not merely hidden.
  std::string Build(AblationConfig config, const std::string& history_summary,
                    const std::vector<ObjectView>& current_objects, const ObjectView& new_object) const;
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

/// A parsed answer: the three lines, with the recommended object resolved to a desk object.
struct ParsedAnswer {
  std::string analysis, rationale;
  std::string recommended_text;  // what the model wrote after "next to"
  std::string next_to;           // the desk object it resolves to, spelled as on the desk
};

/// Why an answer could not be used.
enum class ParseErrorKind { kEmpty, kNoRecommendation, kNoObjectNamed, kObjectNotOnDesk, kAmbiguous };
std::string_view ParseErrorKindName(ParseErrorKind kind);

struct ParseError {
  ParseErrorKind kind = ParseErrorKind::kEmpty;
  std::string detail;
};

/// Either a ParsedAnswer or a ParseError.
struct ParseResult {
  std::optional<ParsedAnswer> answer;
  ParseError error;
  bool ok() const { return answer.has_value(); }
};

/// Parses an answer against the objects on the desk. It accepts the exact three-line form, and
/// the deviations real models produce: markdown bold/italics, code fences, blank lines, missing or
/// other numbering, any letter case, trailing periods, quotes or angle brackets around the name,
/// and chatter before or after. The recommended object is matched case-insensitively, with '_',
/// '-' and spaces alike, then by containment, then by close spelling. Never throws on any input;
/// never returns an object that is not in `desk_objects`.
ParseResult ParseAnswer(std::string_view text, const std::vector<std::string>& desk_objects);

// ---------------------------------------------------------------------------------------------
// The Reasoner: one placement decision for a new object

/// What a reasoner is asked. Locations are free strings: desk region letters ("A".."I") or named
/// receptacles ("drawer"). `history` holds the user's seen placements (object, tags, where it
/// was), `current_objects` what is on the desk now and where; both are evidence.
struct PlacementQuery {
  std::string user_id;                      // optional
  std::vector<ObjectView> history;          // seen placements; only S3 may see them
  std::string history_summary;              // prompt text for the history; built from `history` if empty
  std::vector<ObjectView> current_objects;  // on the desk now
  std::vector<std::string> candidates;      // optional closed set: the answer's location is one of them
  ObjectView new_object;                    // the object to place (its location is ignored)
};

/// The attribute vocabularies of the paper's attribute head (colour, shape, material), read once
/// from assets/vocab/{colors,materials,shapes}.json with their synonyms and adjectives. Every
/// word maps to its canonical value ("gray" -> "grey", "wooden" -> "wood"). Read-only after the
/// first call, which throws InputError naming the file if one is malformed.
struct AttributeVocabulary {
  std::map<std::string, std::string> colors, materials, shapes;  // word -> canonical value
  /// The tag keys an attribute head produces: "color", "shape", "material".
  static const std::vector<std::string>& Keys();
  /// The shipped vocabularies (loaded on first use, shared by every caller).
  static const AttributeVocabulary& Shipped();
  /// True when `word` (any case) is a colour, shape or material word.
  bool Contains(std::string_view word) const;
};

/// True for the tag keys every config may see (the attribute head's: color, shape, material);
/// VisibleQuery drops every other key.
bool IsVisibleTag(std::string_view key);

/// The query as `config` may see it, the paper's way; every backend gets the query through this,
/// so none sees more than the ablation allows:
/// - every config: tags are only the attribute head's (color, shape, material); any other key
///   (category, function, ...) is dropped, since it is the user's hidden logic;
/// - S1: no tags at all, and every colour, shape or material word is removed from names
///   ("red mug" -> "mug"; names that become equal on the desk are told apart as "mug 2"); no history;
/// - S2: the attribute tags; no history;
/// - S3: S2 plus the history and its summary text.
PlacementQuery VisibleQuery(const PlacementQuery& query, AblationConfig config);

/// Reads a query from JSON (the `hitf place` format; see README). Unknown keys, missing or
/// mistyped fields are InputErrors naming `file` (e.g. "queries.jsonl:3") and the field (under
/// `where`, the query's own path in a larger document, e.g. "query").
PlacementQuery PlacementQueryFromJson(const nlohmann::json& json, const std::string& file, const std::string& where = "");
nlohmann::json PlacementQueryToJson(const PlacementQuery& query);

/// The objects a recommendation may name ("place next to X"): the desk's objects, or when the
/// desk is empty, the history's objects at their most frequent location (ties: the latest).
std::vector<ObjectView> Anchors(const PlacementQuery& query);

/// A decision. `ok()` when a location was chosen; otherwise `error` says why (no evidence, or
/// the backend and the fallback both failed).
struct PlacementDecision {
  std::string location;                // where the object goes (one of the candidates if given)
  std::string next_to;                 // the anchor it goes beside; may be empty
  std::string analysis, rationale;     // lines 1 and 3 of the answer
  std::string answer_text;             // the three lines as written by the backend
  std::string prompt;                  // the prompt sent, for text backends; empty for embedded
  std::string backend;                 // the backend that made the decision
  bool fallback = false;               // true when the requested backend failed and embedded decided
  std::string fallback_reason;         // the requested backend's error ("llm timeout: ...")
  bool cache_hit = false;              // the answer came from the response cache
  double latency_ms = 0;               // wall clock of Decide
  std::string error;                   // non-empty when !ok()
  bool ok() const { return !location.empty(); }
};
nlohmann::json PlacementDecisionToJson(const PlacementDecision& decision);

/// A placement policy. Decide() never throws for anything a query or a backend can do wrong
/// (failures are values); one thread at a time per instance.
class Reasoner {
 public:
  virtual ~Reasoner() = default;
  /// The backend's name ("embedded", "openai", "replay").
  virtual std::string_view name() const = 0;
  /// Decides where `query.new_object` goes, seeing only what `config` allows.
  virtual PlacementDecision Decide(const PlacementQuery& query, AblationConfig config) = 0;
};

/// The exec backend's command: a policy in any language, started once and spoken to in JSONL on
/// its stdin and stdout (docs/policies.md). Times in seconds.
struct PolicyCommandOptions {
  std::string command;              // run through /bin/sh -c, in the current folder
  double timeout_s = 10;            // per decision; past it the policy is stopped and restarted
  double startup_timeout_s = 30;    // for the handshake (an interpreter loading its libraries)
  int max_restarts = 3;             // after crashes, hangs and garbage; then the fallback decides alone
  size_t max_answer_bytes = 1 << 20;
  std::filesystem::path stderr_log;  // where the command's stderr goes (appended); "" = hitf's own stderr
  size_t max_stderr_log_bytes = size_t(16) << 20;  // the log file's cap: past it the stderr is read and dropped
};

/// How to build a reasoner. `FromJson` rejects unknown keys; `ToJson` is what result files
/// record (it never contains an API key: keys come only from the environment).
struct ReasonerOptions {
  std::string backend = "embedded";
  LlmConfig llm;                                  // openai
  std::filesystem::path llm_cache;                // openai: response cache file ("" = none)
  memory::CacheMode cache_mode = memory::CacheMode::kReadWrite;  // used when llm_cache is set
  std::filesystem::path replay_file;              // replay: JSONL of {"prompt", "answer"}
  std::filesystem::path prompt_template;          // "" = assets/prompts/placement.txt
  PolicyCommandOptions policy;                    // exec
  bool fallback_to_embedded = true;               // openai/replay/exec failures: embedded decides
  JsonLimits json_limits;                         // caps on the replay file's lines
  static ReasonerOptions FromJson(const nlohmann::json& json, const std::string& file);
  nlohmann::json ToJson() const;
};

/// A policy given as a function from the query JSON (the `hitf place` query as `config` sees it,
/// with an "id") to the answer JSON (the `hitf place` answer: "location" and/or "next_to", optional
/// "analysis" and "rationale", or "error" to decline). The checks, the fallback and its counting
/// are the exec backend's; an exception from `policy` is a failed answer, never a failed run. This
/// is how the Python module runs a Python callable; `name` is what decisions record as the backend.
std::unique_ptr<Reasoner> MakeCallableReasoner(std::string name, std::function<nlohmann::json(const nlohmann::json& query)> policy,
                                               bool fallback_to_embedded = true);

/// The backend names, default first.
std::vector<std::string> ReasonerBackendNames();
/// Builds the named backend; InputError for an unknown name (listing the valid ones), a missing
/// or malformed replay file, an unreadable cache or template, or a missing WordNet database.
std::unique_ptr<Reasoner> MakeReasoner(const ReasonerOptions& options);
/// Whether the named backend runs the policy as a process of its own (exec): costly to start, so
/// a harness keeps one per config and logs its stderr. False for unknown names.
bool ReasonerRunsAsProcess(std::string_view backend);

// ---------------------------------------------------------------------------------------------
// Baselines: a ceiling and a floor for the benchmark, through the same interface

/// Ground truth for the oracle baseline: where the seated user's hidden rules put the query's new
/// object (nullopt when unknown). Supplied by whoever built the scene (the harness), never by a query.
using GroundTruthFn = std::function<std::optional<std::string>(const PlacementQuery& query)>;
/// The ceiling, named `oracle`: answers with the ground truth, next to a visible desk object there
/// if one exists. Not in the factory table, since only the harness has ground truth to give it.
std::unique_ptr<Reasoner> MakeOracleReasoner(GroundTruthFn truth);
/// The floor, named `random`: a location drawn uniformly from the candidates (without
/// candidates: from the visible objects' locations), from its own RNG seeded with `seed`.
std::unique_ptr<Reasoner> MakeRandomReasoner(uint64_t seed);
/// `majority`: the location holding the most visible desk objects (with an empty desk: history
/// objects), ties to the one first in the candidates, else in alphabetical order.
std::unique_ptr<Reasoner> MakeMajorityReasoner();
/// The baselines every ablation summary shows beside a policy: "oracle", "random", "majority".
const std::vector<std::string>& BaselineNames();

/// One recorded answer for the replay backend: the exact prompt and the model's reply.
struct RecordedAnswer {
  std::string prompt, answer;
};
/// Reads a replay file (JSONL, one {"prompt": ..., "answer": ...} per line); InputError naming
/// the file and line.
std::vector<RecordedAnswer> ReadReplayFile(const std::filesystem::path& path, const JsonLimits& limits = {});
/// The JSONL line that records a prompt and its answer (what `hitf place --record` writes).
std::string ReplayLine(const std::string& prompt, const std::string& answer);

/// One object of a user's history as every backend reads it: the object (its name, the tags of its
/// latest sighting, and its most frequent location, ties to the one seen latest), how often it was
/// seen there and in all.
struct HistoryObject {
  ObjectView object;
  int modal_count = 0, sightings = 0;
  size_t last_index = 0;  // index of its latest sighting in the history
};
/// Which tag keys take part (nullptr: all of them).
using TagFilter = bool (*)(std::string_view key);
/// The history per object, told apart by name and by the tags `keep_tag` keeps (others are left
/// out of the result too), in order of first sighting. The one summary of a history: the prompt's
/// text and the embedded reasoner's evidence are both made from it. Sightings without a location
/// are skipped.
std::vector<HistoryObject> SummarizeHistory(const std::vector<ObjectView>& history, TagFilter keep_tag = nullptr);

/// Caps for the prompt's history text.
struct HistoryTextLimits {
  size_t max_objects = 20;
  size_t max_chars = 2000;
};
/// The history as prompt text, from SummarizeHistory: one line per object (tags, most frequent
/// location, how often), the most recently seen first, within `limits`, then how many were left out.
std::string HistorySummaryText(const std::vector<ObjectView>& history, const HistoryTextLimits& limits = {});

/// The prompt a text backend sends for a query as `config` sees it (apply VisibleQuery first):
/// the anchors as the desk's items, and in S3 the history summary (query.history_summary, or
/// HistorySummaryText of the history).
std::string BuildPrompt(const PromptTemplate& prompt_template, const PlacementQuery& visible_query, AblationConfig config);

}  // namespace hitf::reasoning
