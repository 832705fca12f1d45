// hitf place: the placement policy on JSON queries (one, or one per line with --jsonl).
#include <fstream>
#include <iostream>

#include "app/internal/args.h"
#include "app/internal/reasoner_args.h"
#include "app/internal/commands.h"
#include "reasoning/reasoning.h"

namespace hitf::app {
namespace {

struct PlaceSession {
  std::unique_ptr<reasoning::Reasoner> reasoner;
  reasoning::AblationConfig config;
  std::optional<reasoning::PromptTemplate> prompt_template;  // for --record
  std::string record_path;  // --record: opened at the first decision worth recording
  std::ofstream record;
};

nlohmann::json Answer(PlaceSession& s, const nlohmann::json& json, const std::string& where) {
  const auto query = reasoning::PlacementQueryFromJson(json, where);
  const auto decision = s.reasoner->Decide(query, s.config);
  nlohmann::json answer = reasoning::PlacementDecisionToJson(decision);
  if (json.contains("id")) answer["id"] = json["id"];
  // a fallback's answer is the embedded reasoner's, not the model's: it is not recorded as one
  if (!s.record_path.empty() && decision.ok() && !decision.fallback) {
    if (!s.record.is_open()) {
      s.record.open(s.record_path, std::ios::app);
      if (!s.record) throw std::runtime_error(s.record_path + ": cannot open the record file for appending");
    }
    const std::string prompt = !decision.prompt.empty() ? decision.prompt
                                                        : reasoning::BuildPrompt(*s.prompt_template, reasoning::VisibleQuery(query, s.config), s.config);
    s.record << reasoning::ReplayLine(prompt, decision.answer_text) << "\n" << std::flush;
  }
  return answer;
}

// the reasoner and, with --record, the replay file the decisions are appended to
PlaceSession SessionFrom(const Args& args) {
  reasoning::ReasonerOptions options = ReasonerOptionsFromArgs(args);
  if (auto file = args.Get("policy-log")) {
    RequireCreatableFile(*file, "a policy log");
    options.policy.stderr_log = *file;
  }
  if (options.backend == "exec" && args.Get("record")) {
    throw UsageError("--record writes replay lines of three-line answers; the exec backend answers in JSON (its answers are on stdout)");
  }

  PlaceSession session;
  session.config = reasoning::ParseAblationConfig(args.Require("config"));
  session.reasoner = reasoning::MakeReasoner(options);
  if (auto file = args.Get("record")) {
    session.prompt_template = options.prompt_template.empty() ? reasoning::PromptTemplate::LoadDefault()
                                                              : reasoning::PromptTemplate::Load(options.prompt_template);
    session.record_path = *file;
    RequireCreatableFile(*file, "a record file");  // made at the first decision worth recording
  }
  return session;
}

}  // namespace

int PlaceCommand(int argc, char** argv, int first) {
  std::vector<OptionSpec> specs = {
      {"in", "FILE", "read queries from FILE instead of standard input", ""},
      {"jsonl", "", "one query per line; a bad line gives an error object and the rest go on", ""},
      {"config", "S1|S2|S3", "what the reasoner may see: S1 names and locations, S2 + tags, S3 + history", "S3"},
      {"record", "FILE", "append each decision's prompt and answer as a replay line (text backends: embedded, openai, replay)", ""},
      {"policy-log", "FILE", "exec backend: append the policy's stderr to FILE (default: this command's stderr)", ""},
  };
  for (auto& s : ReasonerOptionSpecs()) specs.push_back(std::move(s));
  specs.push_back(MaxInputOption());
  return RunCommand(specs, argc, argv, first, 0, {"hitf place [--in FILE] [--jsonl] [--backend NAME] [--config S1|S2|S3] [OPTIONS]",
      "Decides where a new object goes. A query is a JSON object:\n"
      "  {\"user_id\": \"u1\", \"history\": [{\"object\": \"banana\", \"tags\": {...}, \"location\": \"coffee table\"}],\n"
      "   \"current_objects\": [{\"name\": \"mug\", \"tags\": {...}, \"location\": \"B\"}],\n"
      "   \"candidates\": [\"coffee table\", \"storage box\"], \"query\": {\"name\": \"orange\", \"tags\": {...}}}\n"
      "and the answer one JSON line: {\"location\", \"next_to\", \"analysis\", \"rationale\", \"backend\",\n"
      "\"fallback\", \"latency_ms\"} (or \"error\" when no decision could be made). The API key of the\n"
      "openai backend comes only from $HITF_LLM_API_KEY or $OPENAI_API_KEY.\n"
      "Exit 0 when every query was read; 2 for bad input (in --jsonl mode after the other lines)."},
      [&](const Args& args) -> int {
    PlaceSession session = SessionFrom(args);
    const JsonLimits limits = JsonLimitsFromArgs(args);

    const auto in_file = args.Get("in");
    const std::string source = in_file ? *in_file : "stdin";
    std::ifstream file_stream;
    if (in_file) {
      std::error_code ec;
      if (std::filesystem::is_directory(*in_file, ec)) throw InputError(*in_file, "", "cannot read queries: it is a folder");
      file_stream.open(*in_file, std::ios::binary);
      if (!file_stream) throw InputError(*in_file, "", "cannot open the query file");
    }
    std::istream& in = in_file ? static_cast<std::istream&>(file_stream) : std::cin;

    if (!args.Flag("jsonl")) {
      const std::string text = ReadAllBounded(in, source, limits);
      nlohmann::json json;
      try {
        json = ParseJsonText(text, limits.max_depth);
      } catch (const JsonParseFailure& e) {
        throw InputError(source + ":" + std::to_string(LineOfByte(text, e.byte())), "", std::string("malformed JSON: ") + e.what());
      }
      // (raw bytes of bad UTF-8 in an answer are replaced, never a reason to fail)
      std::cout << JsonText(Answer(session, json, source)) << "\n";
      return 0;
    }

    bool any_bad = false;
    std::string line;
    bool too_long = false;
    int last_line = 0;
    for (int number = 1; ReadLineBounded(in, line, limits.max_line_bytes, too_long); ++number) {
      last_line = number;
      if (!too_long && line.find_first_not_of(" \t\r") == std::string::npos) continue;
      const std::string where = source + ":" + std::to_string(number);
      nlohmann::json answer;
      try {
        if (too_long) throw LineTooLongError(where, limits);  // read and dropped, never held
        answer = Answer(session, ParseJsonLine(line, where, limits), where);
      } catch (const InputError& e) {
        answer = {{"error", e.what()}};
        any_bad = true;
      }
      answer["line"] = number;
      std::cout << JsonText(answer) << "\n" << std::flush;
    }
    if (in.bad()) throw InputError(source, "", "read error after line " + std::to_string(last_line));
    if (any_bad) std::cerr << "hitf place: some queries were malformed (see the error objects)\n";
    return any_bad ? 2 : 0;
  });
}

}  // namespace hitf::app
