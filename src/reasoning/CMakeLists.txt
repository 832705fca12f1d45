# hitf_reasoning: the placement prompt, the answer parser and the OpenAI-compatible client (the
# only place that links curl). No MuJoCo here.
add_library(hitf_reasoning prompt.cc answer_parser.cc openai_client.cc)
target_include_directories(hitf_reasoning PUBLIC ${HITF_SOURCE_ROOT}/src)
target_link_libraries(hitf_reasoning PUBLIC hitf_common PRIVATE CURL::libcurl)
