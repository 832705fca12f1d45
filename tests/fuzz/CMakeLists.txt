# libFuzzer targets, one per parser of user input (built with -DHITF_FUZZ=ON and clang; run them
# with tools/fuzz, which gives each a seed corpus from tests/data and the shipped scenes).
function(hitf_fuzz_target name source)
  add_executable(${name} ${source})
  target_include_directories(${name} PRIVATE ${HITF_SOURCE_ROOT} ${HITF_SOURCE_ROOT}/src)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

hitf_fuzz_target(fuzz_query query_fuzz.cc hitf_reasoning)
hitf_fuzz_target(fuzz_jsonl jsonl_fuzz.cc hitf_reasoning)
hitf_fuzz_target(fuzz_user_profile user_profile_fuzz.cc hitf_harness)
hitf_fuzz_target(fuzz_episode_script episode_script_fuzz.cc hitf_harness)
hitf_fuzz_target(fuzz_reasoner_config reasoner_config_fuzz.cc hitf_reasoning)
hitf_fuzz_target(fuzz_replay_file replay_file_fuzz.cc hitf_reasoning)
hitf_fuzz_target(fuzz_llm_answer llm_answer_fuzz.cc hitf_reasoning)
hitf_fuzz_target(fuzz_scene_manifest scene_manifest_fuzz.cc hitf_sim)
hitf_fuzz_target(fuzz_policy_answer policy_answer_fuzz.cc hitf_reasoning)
