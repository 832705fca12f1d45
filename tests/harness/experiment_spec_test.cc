// The experiment spec: one table of parameters, and the JSON, command line and checks made from it.
#include "harness/experiment_spec.h"

#include <set>

#include <gtest/gtest.h>

namespace hitf::harness {
namespace {

std::string ErrorOf(const nlohmann::json& spec) {
  try {
    ExperimentSpecFromJson(spec, "spec.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ExperimentSpec, EveryParameterHasOneKeyOneOptionAndHelp) {
  std::set<std::string> keys, flags;
  const AblationOptions defaults;
  for (const auto& p : ExperimentParams()) {
    EXPECT_TRUE(keys.insert(p.key).second) << p.key;
    if (!p.flag.empty()) {
      EXPECT_TRUE(flags.insert(p.Option(defaults)).second) << p.flag;
    }
    EXPECT_FALSE(p.help.empty()) << p.key;
    // the default is a valid value of its own parameter
    EXPECT_NO_THROW(CheckParamValue(p, p.get(defaults), "defaults", p.key)) << p.key;
  }
  EXPECT_TRUE(flags.count("trials") && flags.count("no-identity-reference") && flags.count("no-depth-noise") && flags.count("vote-window"));
  EXPECT_EQ(FindExperimentParam("identity_reference")->key, "identity_reference");  // a Python keyword
  EXPECT_EQ(FindExperimentParam("commit-policy")->key, "commit_policy");
  EXPECT_EQ(FindExperimentParam("no_such_thing"), nullptr);
}

TEST(ExperimentSpec, ASpecReadsBackToTheSameOptions) {
  AblationOptions o;
  o.protocol = Protocol::kTidy;
  o.configs = {reasoning::AblationConfig::kS3};
  o.episodes = "my/episodes";
  o.seeds = 4;
  o.lighting = {"dim"};
  o.paper.handover_share = 0.25;
  o.identity = "sface";
  o.identity_setup.sface.detector = "yunet.onnx";
  o.identity_setup.match = identity::MatchOptions{identity::Metric::kEuclidean, 10.734};
  o.identity_setup.best_of = 3;
  o.depth_noise = false;
  o.reasoner.backend = "exec";
  o.reasoner.policy.command = "python3 p.py";
  const nlohmann::json spec = ExperimentSpecJson(o);
  EXPECT_EQ(spec["identity_match"]["metric"], "euclidean");
  EXPECT_EQ(spec["reasoner"]["policy"]["command"], "python3 p.py");
  EXPECT_EQ(ExperimentSpecJson(ExperimentSpecFromJson(spec, "spec.json")), spec);
  // a run.json is read through its "config"
  EXPECT_EQ(ExperimentSpecJson(ExperimentSpecFromJson({{"tool", "hitf"}, {"config", spec}}, "run.json")), spec);
  // the defaults leave the backends' own choices unset
  const nlohmann::json defaults = ExperimentSpecJson(AblationOptions{});
  EXPECT_TRUE(defaults["identity_match"]["metric"].is_null());
  EXPECT_TRUE(defaults["identity_best_of"].is_null());
  EXPECT_EQ(defaults["configs"], nlohmann::json({"S1", "S2", "S3"}));
}

TEST(ExperimentSpec, BadSpecsAreRefusedNamingTheKey) {
  EXPECT_EQ(ErrorOf({{"seeds", 0}}), "spec.json: seeds: must lie in [1, 1000]");
  EXPECT_EQ(ErrorOf({{"protocol", "table3"}}), "spec.json: protocol: 'table3' is not one of paper, tidy, sessions, office");
  EXPECT_EQ(ErrorOf({{"configs", {"S1", "S4"}}}), "spec.json: configs: unknown ablation config 'S4' (valid: S1, S2, S3)");
  EXPECT_EQ(ErrorOf({{"configs", {"S1", "S1"}}}), "spec.json: configs: names 'S1' twice");
  EXPECT_EQ(ErrorOf({{"lighting", {"dim", "dim"}}}), "spec.json: lighting: names 'dim' twice");
  EXPECT_EQ(ExperimentSpecJson(ExperimentSpecFromJson({{"configs", {"s1", "s3"}}}, "spec.json"))["configs"], nlohmann::json({"S1", "S3"}));
  EXPECT_NE(ErrorOf({{"paper", {{"trails_per_user", 2}}}}).find("spec.json: paper.trails_per_user: unknown key (valid: "), std::string::npos);
  EXPECT_NE(ErrorOf({{"reasoner", {{"backend", "nope"}}}}).find("spec.json: reasoner.backend: unknown reasoner backend 'nope'"), std::string::npos);
  EXPECT_EQ(ErrorOf({{"configs", nlohmann::json::array()}}), "spec.json: configs: names no config");
  EXPECT_EQ(ErrorOf({{"episodes", "x"}}), "spec.json: episodes: --episodes is for --protocol tidy (the paper, sessions and office protocols build their episodes from the users)");
  EXPECT_EQ(ErrorOf({{"identity_match", {{"metric", "cosine"}}}}), "spec.json: identity_match: --identity-metric and --identity-threshold go together");
  EXPECT_EQ(ErrorOf({{"identity_vote", {{"window", 5}, {"threshold", 7}}}}), "spec.json: identity_vote.threshold: --vote-threshold must be at most --vote-window");
  EXPECT_EQ(ErrorOf({{"yolo", "x.onnx"}}).substr(0, 20), "spec.json: yolo: unk");  // a key is the spec's, not the option's
  EXPECT_EQ(ErrorOf({{"onnx_files", {{"detector", "x.onnx"}}}}), "spec.json: onnx_files.detector: --yolo is for --perception onnx");
}

}  // namespace
}  // namespace hitf::harness
