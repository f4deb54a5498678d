cmake_minimum_required(VERSION 3.25)
project(projmark VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PROJMARK_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(PROJMARK_BUILD_TESTS "Build the unit and end-to-end tests" ON)
option(PROJMARK_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(PROJMARK_FUZZ "Build the libFuzzer targets in fuzz/ (clang; instruments every library)" OFF)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(ProjmarkDependencies)
include(ProjmarkPch)
include(ProjmarkModule)
# -march for every target alike (cmake/ProjmarkIsa.cmake); before any add_subdirectory().
include(ProjmarkIsa)

# -Wno-missing-field-initializers: tables such as the trainer's flag specs
# and the JSON readers' ranges are aggregates whose trailing members keep
# their defaults when a row leaves them out; -Wextra would flag every row.
add_compile_options(-Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers)
if(PROJMARK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# Fuzzing flags (cmake/ProjmarkFuzz.cmake) must precede every library.
include(ProjmarkFuzz)
if(PROJMARK_FUZZ)
  enable_testing()
endif()

if(PROJMARK_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
endif()

# Dependencies point one way: core <- scenes <- renderer <- generator <- farm;
# trainer and eval depend on core (+OpenCV) only; farm also uses eval's
# experiment planner. app/ holds the thin `projmark` main and the experiment
# command line, which combines eval and farm.
foreach(module core scenes renderer assets trainer generator farm eval tests bench app fuzz)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${module}/CMakeLists.txt)
    if(module STREQUAL "bench" AND NOT PROJMARK_BUILD_BENCH)
      continue()
    endif()
    if(module STREQUAL "tests" AND NOT PROJMARK_BUILD_TESTS)
      continue()
    endif()
    add_subdirectory(${module})
  endif()
endforeach()
