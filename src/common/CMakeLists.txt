# hitf_common: errors, strict JSON, seeds, data location. No MuJoCo here.
execute_process(COMMAND git -C ${HITF_SOURCE_ROOT} rev-parse --short=12 HEAD
                OUTPUT_VARIABLE HITF_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET RESULT_VARIABLE git_rc)
if(NOT git_rc EQUAL 0 OR HITF_GIT_REVISION STREQUAL "")
  set(HITF_GIT_REVISION "unknown")
endif()

add_library(hitf_common common.cc)
target_include_directories(hitf_common PUBLIC ${HITF_SOURCE_ROOT}/src)
target_link_libraries(hitf_common PUBLIC nlohmann_json::nlohmann_json)
target_compile_definitions(hitf_common PRIVATE
  HITF_SOURCE_ROOT="${HITF_SOURCE_ROOT}"
  HITF_VERSION="${PROJECT_VERSION}"
  HITF_GIT_REVISION="${HITF_GIT_REVISION}")
