# GoogleTest suites mirroring the tree; every test runs in its own process through CTest.
include(GoogleTest)

add_library(hitf_test_main STATIC test_main.cc)
target_link_libraries(hitf_test_main PUBLIC GTest::gtest mujoco::mujoco)
hitf_use_precompiled(hitf_test_main)
# testing_files::SourceRoot() (only this file holds the checkout's path: the rest hit ccache from any path)
target_include_directories(hitf_test_main PRIVATE ${HITF_SOURCE_ROOT})
target_compile_definitions(hitf_test_main PRIVATE HITF_SOURCE_ROOT="${HITF_SOURCE_ROOT}")

function(hitf_test name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${HITF_SOURCE_ROOT} ${HITF_SOURCE_ROOT}/src)
  target_link_libraries(${name} PRIVATE hitf_test_main)
  hitf_use_precompiled(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

hitf_test(hitf_common_tests common/common_test.cc common/output_folder_test.cc common/enum_table_test.cc common/params_test.cc
  common/stage_clock_test.cc)
target_link_libraries(hitf_common_tests PRIVATE hitf_common)

hitf_test(hitf_stats_tests stats/stats_test.cc stats/clustered_test.cc)
target_link_libraries(hitf_stats_tests PRIVATE hitf_stats)

hitf_test(hitf_sim_tests
  sim/object_library_test.cc
  sim/scene_manifest_test.cc
  sim/world_test.cc
  sim/renderer_test.cc
  sim/frame_io_test.cc
  sim/footprint_test.cc
  sim/depth_noise_test.cc)
target_link_libraries(hitf_sim_tests PRIVATE hitf_sim mujoco::mujoco opencv_imgcodecs)

# OSMesa gets its own binary: a process can use only one GL library (see sim/internal/gl_context.h)
hitf_test(hitf_sim_osmesa_tests sim/renderer_osmesa_test.cc)
target_link_libraries(hitf_sim_osmesa_tests PRIVATE hitf_sim mujoco::mujoco)

hitf_test(hitf_memory_tests memory/exchange_cache_test.cc memory/store_test.cc memory/crash_test.cc
  memory/response_cache_test.cc)
target_link_libraries(hitf_memory_tests PRIVATE hitf_memory SQLite::SQLite3 Threads::Threads)

hitf_test(hitf_reasoning_tests reasoning/answer_parser_test.cc reasoning/prompt_test.cc reasoning/openai_client_test.cc
  reasoning/reasoner_test.cc reasoning/visibility_test.cc
  reasoning/embedded_steps_test.cc reasoning/exec_policy_test.cc)
find_library(CPP_HTTPLIB_LIBRARY cpp-httplib REQUIRED)  # Debian builds cpp-httplib as a library
target_link_libraries(hitf_reasoning_tests PRIVATE hitf_reasoning ${CPP_HTTPLIB_LIBRARY} Threads::Threads)

hitf_test(hitf_app_tests app/cli_test.cc app/hardening_test.cc)
target_link_libraries(hitf_app_tests PRIVATE hitf_common hitf_memory SQLite::SQLite3)
target_compile_definitions(hitf_app_tests PRIVATE HITF_BINARY="$<TARGET_FILE:hitf>")
add_dependencies(hitf_app_tests hitf)

hitf_test(hitf_geometry_tests geometry/geometry_test.cc)
target_link_libraries(hitf_geometry_tests PRIVATE hitf_geometry)

hitf_test(hitf_perception_tests perception/onnx_perception_test.cc perception/desk_vision_test.cc perception/perception_contract_test.cc)
target_link_libraries(hitf_perception_tests PRIVATE hitf_perception hitf_sim hitf_harness opencv_dnn opencv_imgproc)

hitf_test(hitf_identity_tests identity/vote_test.cc identity/sface_test.cc)
target_link_libraries(hitf_identity_tests PRIVATE hitf_identity opencv_objdetect opencv_dnn opencv_imgproc)

hitf_test(hitf_pipeline_tests pipeline/pipeline_test.cc)
target_link_libraries(hitf_pipeline_tests PRIVATE hitf_pipeline hitf_memory hitf_sim)

hitf_test(hitf_harness_tests harness/harness_test.cc harness/paper_protocol_test.cc harness/office_protocol_test.cc harness/text_benchmark_test.cc
  harness/perception_study_test.cc harness/arm_study_test.cc harness/identity_study_test.cc harness/policy_exec_test.cc harness/shard_test.cc
  harness/experiment_spec_test.cc harness/compare_test.cc)
target_link_libraries(hitf_harness_tests PRIVATE hitf_harness hitf_sim hitf_perception hitf_memory opencv_imgcodecs opencv_videoio)
target_compile_definitions(hitf_harness_tests PRIVATE HITF_BINARY="$<TARGET_FILE:hitf>" HITF_NN_POLICY="$<TARGET_FILE:nearest_neighbour>")
add_dependencies(hitf_harness_tests hitf nearest_neighbour)

hitf_test(hitf_planning_tests planning/executor_test.cc planning/arm_test.cc)
target_link_libraries(hitf_planning_tests PRIVATE hitf_planning hitf_sim hitf_common mujoco::mujoco)

# the Python module's pytest suite (tests/python), where the module is built. Each pytest run has
# its own --basetemp: two runs at once under the shared /tmp/pytest-of-USER would prune each
# other's folders (pytest keeps the newest three).
if(TARGET hitf_python)
  add_test(NAME python_module COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
           --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest_python_module ${HITF_SOURCE_ROOT}/tests/python)
  set_tests_properties(python_module PROPERTIES ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python" TIMEOUT 600)
endif()

# the tools (tools/plot/ablation, tools/compare_ablation, ...) on copies of committed results folders
add_test(NAME plot_tool COMMAND ${HITF_PLOT_PYTHON} -m pytest -q -p no:cacheprovider
         --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest_plot_tool ${HITF_SOURCE_ROOT}/tests/tools)
set_tests_properties(plot_tool PROPERTIES TIMEOUT 300 ENVIRONMENT "HITF_BINARY=$<TARGET_FILE:hitf>")

# the Slurm recipe end to end (tests/slurm): a single-node Slurm in a temporary folder runs a
# 3-task array of tools/slurm/hitf_ablation.sbatch, merges it and compares it with the unsharded
# run; skipped (77) unless root with slurm-wlm and munge installed. ctest -L slurm runs it alone.
# Not in the sanitizer build: its slower binary would only retest the shard and merge code there.
if(NOT HITF_SANITIZE)
  add_test(NAME slurm_array COMMAND bash ${HITF_SOURCE_ROOT}/tests/slurm/run_slurm_test.sh $<TARGET_FILE:hitf>)
  set_tests_properties(slurm_array PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE LABELS slurm)
endif()
