# hitf_bench: Google Benchmark micro-benchmarks (every module adds its file here).
add_executable(hitf_bench main.cc sim_bench.cc memory_bench.cc reasoning_bench.cc perception_bench.cc identity_bench.cc planning_bench.cc)
target_include_directories(hitf_bench PRIVATE ${HITF_SOURCE_ROOT} ${HITF_SOURCE_ROOT}/src)
target_link_libraries(hitf_bench PRIVATE hitf_sim hitf_memory hitf_reasoning hitf_perception hitf_identity hitf_harness hitf_planning benchmark::benchmark)
set_target_properties(hitf_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
hitf_use_precompiled(hitf_bench)
# the policies the pipe benchmark talks to: one that answers without reading (the pipe alone) and the C++ example
add_executable(hitf_bench_constant_policy constant_policy.cc)
target_compile_definitions(hitf_bench PRIVATE HITF_NN_POLICY="$<TARGET_FILE:nearest_neighbour>"
  HITF_CONSTANT_POLICY="$<TARGET_FILE:hitf_bench_constant_policy>")
add_dependencies(hitf_bench nearest_neighbour hitf_bench_constant_policy)
