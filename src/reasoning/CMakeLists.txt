# hitf_reasoning: the placement prompt, the answer parser, the OpenAI-compatible client (the only
# place that links curl), WordNet (the only place that links libwordnet) and the Reasoner
# backends. No MuJoCo here.
find_library(WORDNET_LIBRARY wordnet REQUIRED)  # Debian's wordnet-dev ships no CMake or pkg-config file
find_path(WORDNET_INCLUDE_DIR wn.h REQUIRED)
add_library(hitf_reasoning prompt.cc answer_parser.cc openai_client.cc lexicon.cc wordnet_files.cc embedded_features.cc embedded_reasoner.cc
  text_reasoner.cc json_policy.cc policy_process.cc reasoner.cc reasoner_factory.cc vocabulary.cc baselines.cc)
target_include_directories(hitf_reasoning PUBLIC ${HITF_SOURCE_ROOT}/src PRIVATE ${WORDNET_INCLUDE_DIR})
target_link_libraries(hitf_reasoning PUBLIC hitf_common hitf_memory PRIVATE CURL::libcurl ${WORDNET_LIBRARY})
