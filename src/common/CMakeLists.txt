# hitf_common: errors, strict JSON, seeds, data location, versions. No MuJoCo here.
set(git_revision_cc ${CMAKE_CURRENT_BINARY_DIR}/git_revision.cc)
add_custom_target(hitf_git_revision
  COMMAND ${CMAKE_COMMAND} -DSRC=${HITF_SOURCE_ROOT} -DOUT=${git_revision_cc}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/internal/git_revision.cmake
  BYPRODUCTS ${git_revision_cc}
  COMMENT "Recording the git revision")

add_library(hitf_common common.cc output_folder.cc params.cc stage_clock.cc ${git_revision_cc})
add_dependencies(hitf_common hitf_git_revision)
target_include_directories(hitf_common PUBLIC ${HITF_SOURCE_ROOT}/src)
target_link_libraries(hitf_common PUBLIC nlohmann_json::nlohmann_json)
target_compile_definitions(hitf_common PRIVATE
  HITF_SOURCE_ROOT="${HITF_SOURCE_ROOT}"
  HITF_VERSION="${PROJECT_VERSION}")
