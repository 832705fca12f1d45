# hitf_harness: the benchmark around the pipeline. Simulated users, episode scripts, the rater, the
# protocols, one episode run, the ablation experiment with its results folder, and the studies.
add_library(hitf_harness
  users.cc scripts.cc rater.cc protocols.cc faces.cc
  episode.cc decision_row.cc internal/sensing.cc internal/recorder.cc internal/simulated_user.cc internal/decision_loop.cc
  internal/feasibility.cc
  summary.cc report.cc experiment.cc experiment_spec.cc shard.cc merge.cc compare.cc
  studies/text_benchmark.cc studies/perception_study.cc studies/identity_study.cc studies/arm_study.cc)
target_include_directories(hitf_harness PUBLIC ${HITF_SOURCE_ROOT}/src ${HITF_SOURCE_ROOT})
target_link_libraries(hitf_harness PUBLIC hitf_common hitf_sim hitf_reasoning hitf_pipeline hitf_perception hitf_identity hitf_planning hitf_stats PRIVATE
  hitf_memory opencv_imgcodecs opencv_imgproc)
