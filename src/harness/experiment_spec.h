// hitf_harness: the experiment spec. Every parameter of an ablation (AblationOptions) is declared
// once here, with its key, command-line option, type, range, default and help; `hitf ablation`'s
// options, the Python module's keyword arguments, run.json's "config" and `--spec` all come from
// this table. The reasoner's options are one nested parameter, read by ReasonerOptions::FromJson.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/params.h"
#include "harness/experiment.h"

namespace hitf::harness {

/// Every parameter of an ablation, in the order --help lists them.
const std::vector<Param<AblationOptions>>& ExperimentParams();

/// The parameter whose command-line option (or Python keyword, '_' for '-') is `name`, or null.
const Param<AblationOptions>* FindExperimentParam(const std::string& name);

/// The spec of `options` as JSON (what run.json's "config" holds; `--spec` reads it back).
nlohmann::json ExperimentSpecJson(const AblationOptions& options);

/// Reads a spec: a run.json (its "config" is taken) or a bare spec object, strictly over the
/// defaults; InputError naming `file` and the key for unknown keys, wrong types, values out of
/// range and the checks of CheckExperimentSpec.
AblationOptions ExperimentSpecFromJson(const nlohmann::json& json, const std::string& file);

/// The parameters of one group, for the subcommands that take the group alone: "perception" (the
/// backend, its model folder and files, the depth errors) or "identity" (the backend, its model
/// folder and files, the vote and the matcher). std::invalid_argument for another name.
std::vector<Param<AblationOptions>> ExperimentParamGroup(std::string_view group);

/// The checks across parameters (an option for one backend given with another, a vote threshold
/// above its window, episodes for a generated protocol, ...); InputError naming `file` and the key.
void CheckExperimentSpec(const AblationOptions& options, const std::string& file);

}  // namespace hitf::harness
