# hitf_planning: executing placements (kinematic backend for now; OMPL/FCL arrive with the arm).
add_library(hitf_planning executor_kinematic.cc)
target_include_directories(hitf_planning PUBLIC ${HITF_SOURCE_ROOT}/src ${HITF_SOURCE_ROOT})
target_link_libraries(hitf_planning PUBLIC hitf_common hitf_sim)
