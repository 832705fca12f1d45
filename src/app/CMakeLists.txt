# hitf_app: the command line (library, so tests can call RunCli) and the `hitf` binary.
add_library(hitf_app cli.cc args.cc world_commands.cc db_command.cc place_command.cc ablation_command.cc ablation_jobs.cc
  textbench_command.cc reasoner_args.cc perception_args.cc perception_commands.cc
  study_args.cc identity_args.cc identity_commands.cc arm_commands.cc compare_command.cc plots.cc)
target_include_directories(hitf_app PUBLIC ${HITF_SOURCE_ROOT}/src)
target_link_libraries(hitf_app PUBLIC hitf_common PRIVATE hitf_sim hitf_memory hitf_reasoning hitf_perception hitf_identity hitf_planning hitf_harness opencv_videoio opencv_imgproc)

# the interpreter of tools/plot/* (set in the top CMakeLists; $HITF_PLOT_PYTHON overrides at run time)
target_compile_definitions(hitf_app PRIVATE HITF_PLOT_PYTHON="${HITF_PLOT_PYTHON}")

add_executable(hitf main.cc)
target_link_libraries(hitf PRIVATE hitf_app hitf_sim)
set_target_properties(hitf PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
