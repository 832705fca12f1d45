# hitf_planning: executors, IK, FCL collision checking, OMPL planning, calibration. The only module
# that includes OMPL and FCL.
add_library(hitf_planning
  planning.cc
  executor_kinematic.cc
  executor_arm.cc
  ik.cc
  collision.cc
  motion_planner.cc
  calibration.cc)
target_include_directories(hitf_planning PUBLIC ${HITF_SOURCE_ROOT}/src ${HITF_SOURCE_ROOT})
target_link_libraries(hitf_planning PUBLIC hitf_common hitf_sim PRIVATE hitf_ompl fcl nlohmann_json::nlohmann_json opencv_imgproc)
