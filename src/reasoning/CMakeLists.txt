# hitf_reasoning: the placement prompt and the answer parser (backends follow). No MuJoCo here.
add_library(hitf_reasoning prompt.cc answer_parser.cc)
target_include_directories(hitf_reasoning PUBLIC ${HITF_SOURCE_ROOT}/src)
target_link_libraries(hitf_reasoning PUBLIC hitf_common)
