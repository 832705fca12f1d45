cmake_minimum_required(VERSION 3.25)
project(hitf_sim VERSION 0.1.0 LANGUAGES C CXX)

# HITF-Sim: a headless MuJoCo harness for identity-conditioned desk tidying.
# One library target per module; modules depend downward only:
#   hitf_geometry, hitf_common <- hitf_sim, hitf_memory <- hitf_reasoning, hitf_perception, hitf_identity,
#   hitf_planning <- hitf_pipeline <- hitf_harness <- hitf_app (CLI)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(HITF_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HITF_BUILD_BENCH "Build the Google Benchmark binary" ON)
option(HITF_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HITF_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang)" OFF)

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

add_subdirectory(src/common)
add_subdirectory(src/geometry)
add_subdirectory(sim)
add_subdirectory(src/dnn)
add_subdirectory(src/memory)
add_subdirectory(src/reasoning)
add_subdirectory(src/perception)
add_subdirectory(src/identity)
add_subdirectory(src/planning)
add_subdirectory(src/pipeline)
add_subdirectory(src/harness)
add_subdirectory(src/app)
add_subdirectory(tools/policies)  # the example policies (README: "Write your own policy")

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
