cmake_minimum_required(VERSION 3.25)
project(hitf_sim VERSION 0.1.0 LANGUAGES C CXX)

# HITF-Sim: a headless MuJoCo harness for identity-conditioned desk tidying.
# One library target per module; modules depend downward only:
#   hitf_geometry, hitf_common, hitf_stats <- hitf_sim, hitf_memory <- hitf_reasoning, hitf_perception, hitf_identity,
#   hitf_planning <- hitf_pipeline <- hitf_harness <- hitf_app (CLI)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# ccache, with paths in the compile commands taken relative to the checkout (CCACHE_BASEDIR) and the
# checkout's path mapped out of the objects (-ffile-prefix-map below), so that a clone at another
# path with its build folder at the same place inside it hits the same cache entries
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(HITF_CCACHE ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${CMAKE_SOURCE_DIR} CCACHE_SLOPPINESS=pch_defines,time_macros
      ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${HITF_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${HITF_CCACHE})
endif()

# Debug information of RelWithDebInfo: line tables by default (backtraces, perf and sanitizer
# reports name the file and line; the cold build takes about a third less time), or full with
# -DHITF_DEBUG_INFO=full (a debugger's view of locals and types).
set(HITF_DEBUG_INFO lines CACHE STRING "RelWithDebInfo's debug information: lines or full")
set_property(CACHE HITF_DEBUG_INFO PROPERTY STRINGS lines full)
if(NOT HITF_DEBUG_INFO MATCHES "^(lines|full)$")
  message(FATAL_ERROR "HITF_DEBUG_INFO is '${HITF_DEBUG_INFO}' (valid: lines, full)")
endif()
if(HITF_DEBUG_INFO STREQUAL "lines")
  foreach(lang C CXX)
    if(CMAKE_${lang}_COMPILER_ID STREQUAL "Clang")
      set(lines_flag -gline-tables-only)
    else()
      set(lines_flag -g1)
    endif()
    string(REGEX REPLACE "(^| )-g( |$)" "\\1${lines_flag}\\2" CMAKE_${lang}_FLAGS_RELWITHDEBINFO "${CMAKE_${lang}_FLAGS_RELWITHDEBINFO}")
  endforeach()
endif()

# Unity build: each target's sources compiled in batches of a few files, so that the headers and the
# template code they share (nlohmann::json, Eigen, OpenCV) are compiled once per batch, not once per
# file: the cold build takes about half the time. -DHITF_UNITY_BUILD=OFF compiles file by file (a
# change then rebuilds one file instead of its batch).
option(HITF_UNITY_BUILD "Compile each target's sources in batches (faster cold builds)" ON)
set(CMAKE_UNITY_BUILD ${HITF_UNITY_BUILD})
set(CMAKE_UNITY_BUILD_BATCH_SIZE 6)

option(HITF_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HITF_BUILD_BENCH "Build the Google Benchmark binary" ON)
option(HITF_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HITF_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang)" OFF)
option(HITF_PYTHON "Build the Python module (build/python/hitf) where pybind11 is found" ON)
# the module links the static module libraries into a shared object
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_package(mujoco 2.2 REQUIRED CONFIG)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs dnn videoio)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(Threads REQUIRED)
find_package(SQLite3 3.40 REQUIRED)
find_package(CURL 7.88 REQUIRED)
# planning: FCL's CMake config is clean; OMPL's hard-codes its dependencies' libraries (ode among
# them), so only its own library is taken and Boost is found here
find_package(fcl 0.7 REQUIRED CONFIG)
find_package(ompl 1.5 REQUIRED CONFIG)
find_package(Boost 1.74 REQUIRED COMPONENTS serialization filesystem system)
list(GET OMPL_LIBRARIES 0 HITF_OMPL_LIBRARY)
add_library(hitf_ompl INTERFACE)
target_include_directories(hitf_ompl SYSTEM INTERFACE ${OMPL_INCLUDE_DIR})
target_link_libraries(hitf_ompl INTERFACE ${HITF_OMPL_LIBRARY} Boost::serialization Boost::filesystem Boost::system)

# Paths the binaries use to find shipped data when run from the build tree.
set(HITF_SOURCE_ROOT ${CMAKE_CURRENT_SOURCE_DIR})

add_compile_options(-Wall -Wextra -Wno-missing-field-initializers)
# the checkout's path out of debug information and __FILE__ (a debugger finds the sources from
# the checkout's root, or with gdb's `directory` command)
add_compile_options(-ffile-prefix-map=${CMAKE_SOURCE_DIR}/=)

if(HITF_SANITIZE)
  # any finding fails: UB does not recover, and ASan aborts on the first error
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(HITF_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HITF_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage for libFuzzer in every library
endif()

# Precompiled headers: the heavy third-party and standard headers that most files include,
# compiled once (in hitf_precompiled) and reused by every module, the CLI, the tests and the
# benchmarks; about a fifth off each compile. -DHITF_PRECOMPILED_HEADERS=OFF compiles without.
option(HITF_PRECOMPILED_HEADERS "Reuse one precompiled header of the heavy headers in every target" ON)
add_library(hitf_precompiled OBJECT src/common/internal/precompiled.cc)
target_link_libraries(hitf_precompiled PUBLIC nlohmann_json::nlohmann_json Eigen3::Eigen opencv_core)
if(HITF_PRECOMPILED_HEADERS)
  target_precompile_headers(hitf_precompiled PRIVATE
    <algorithm> <chrono> <cmath> <filesystem> <fstream> <functional> <map> <memory> <optional> <random>
    <set> <sstream> <string> <string_view> <vector>
    <nlohmann/json.hpp> <Eigen/Core> <Eigen/Geometry> <opencv2/core.hpp>)
endif()
# hitf_use_precompiled(TARGET...): the targets compile with hitf_precompiled's header (and its
# include folders, so that they also compile where the header cannot be used)
function(hitf_use_precompiled)
  foreach(target ${ARGN})
    target_include_directories(${target} SYSTEM PRIVATE $<TARGET_PROPERTY:hitf_precompiled,INTERFACE_INCLUDE_DIRECTORIES>)
    if(HITF_PRECOMPILED_HEADERS)
      target_precompile_headers(${target} REUSE_FROM hitf_precompiled)
      # an executable's -fPIE would not match the header's -fPIC: its code is compiled as a library's
      get_target_property(type ${target} TYPE)
      if(type STREQUAL "EXECUTABLE")
        target_compile_options(${target} PRIVATE -fPIC)
      endif()
    endif()
  endforeach()
endfunction()

add_subdirectory(src/common)
add_subdirectory(src/geometry)
add_subdirectory(src/stats)
add_subdirectory(sim)
add_subdirectory(src/dnn)
add_subdirectory(src/memory)
add_subdirectory(src/reasoning)
add_subdirectory(src/perception)
add_subdirectory(src/identity)
add_subdirectory(src/planning)
add_subdirectory(src/pipeline)
add_subdirectory(src/harness)
# the interpreter of tools/plot/ablation: Debian's, where python3-matplotlib is (another python3
# first on PATH may lack it)
if(EXISTS /usr/bin/python3)
  set(HITF_PLOT_PYTHON /usr/bin/python3)
else()
  set(HITF_PLOT_PYTHON python3)
endif()
add_subdirectory(src/app)
hitf_use_precompiled(hitf_common hitf_geometry hitf_stats hitf_sim hitf_dnn hitf_memory hitf_reasoning hitf_perception
  hitf_identity hitf_planning hitf_pipeline hitf_harness hitf_app hitf)
if(HITF_PYTHON)
  # Debian's python3-dev is for /usr/bin/python3 (another python3 first on PATH may lack it)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG QUIET)
  if(pybind11_FOUND)
    add_subdirectory(src/python)
  else()
    message(STATUS "pybind11 not found (Debian: pybind11-dev): the Python module is not built")
  endif()
endif()
add_subdirectory(tools/policies)  # the example policies (docs/policies.md)

if(HITF_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(HITF_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(HITF_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
