# hitf_pipeline: the decision rule (events, α, β, history map, reasoner, targets).
add_library(hitf_pipeline pipeline.cc target_resolver.cc)
target_include_directories(hitf_pipeline PUBLIC ${HITF_SOURCE_ROOT}/src ${HITF_SOURCE_ROOT})
target_link_libraries(hitf_pipeline PUBLIC hitf_common hitf_geometry hitf_memory hitf_reasoning hitf_perception)
