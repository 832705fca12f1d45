# hitf_harness: simulated users, episode scripts, the rater, the episode runner and the ablation.
add_library(hitf_harness scripts.cc runner.cc ablation.cc text_benchmark.cc perception_study.cc face_study.cc arm_study.cc)
target_include_directories(hitf_harness PUBLIC ${HITF_SOURCE_ROOT}/src ${HITF_SOURCE_ROOT})
target_link_libraries(hitf_harness PUBLIC hitf_common hitf_sim hitf_reasoning hitf_pipeline hitf_perception hitf_identity hitf_planning PRIVATE
  hitf_memory opencv_imgcodecs opencv_imgproc)
