# Precompiled headers (PROJMARK_PCH, default ON).
#
# Why: a clean build compiles ~240 translation units, and most of each one's
# time is the same third-party headers parsed again (GoogleTest, OpenCV's
# core, nlohmann/json, Eigen, the standard library). CI builds the tree three
# times from scratch (Release, the sanitizer build, the fuzz build). With one
# PCH per kind of target below, they are parsed three times per build; a
# clean build takes 29 % less compiler CPU (docs/reliability.md, "CI time").
#
# A PCH can hide a missing #include (the header arrives through the PCH).
# The fuzz stage builds every library with PROJMARK_PCH=OFF, so a library
# source that forgot an include fails there.
#
# projmark_pch(TARGET [LIB | TEST | GTEST_ONLY]):
#   LIB         the library set below (the library's own dependencies provide
#               OpenCV, nlohmann/json and Eigen: every module links
#               projmark_core)
#   TEST        the library set plus GoogleTest and OpenCV's imgproc/imgcodecs
#   GTEST_ONLY  the standard headers and GoogleTest (end-to-end tests, which
#               link neither Eigen nor the core library)
include_guard(GLOBAL)

option(PROJMARK_PCH "Precompile the common third-party headers of each target" ON)

set(PROJMARK_PCH_STD <algorithm> <array> <cmath> <cstdint> <cstdio> <filesystem> <fstream>
                     <functional> <map> <memory> <optional> <set> <sstream> <stdexcept> <string>
                     <vector>)
set(PROJMARK_PCH_LIB ${PROJMARK_PCH_STD} <opencv2/core.hpp> <nlohmann/json.hpp> <Eigen/Core>)
set(PROJMARK_PCH_TEST ${PROJMARK_PCH_LIB} <opencv2/imgproc.hpp> <opencv2/imgcodecs.hpp>
                      <gtest/gtest.h>)
set(PROJMARK_PCH_GTEST_ONLY ${PROJMARK_PCH_STD} <gtest/gtest.h>)

# One PCH per kind, built once by a donor object library and reused by every
# target of that kind (REUSE_FROM): 3 header parses instead of one per target.
# The donor is made at its first use, inside a module's directory, so it has
# the compile options every module has (-march, the sanitizer flags). GCC
# checks the reuse: a target whose flags would change the PCH's meaning
# (render.cpp's -fno-math-errno) falls back to the headers and says so
# (-Winvalid-pch); such sources are marked SKIP_PRECOMPILE_HEADERS instead.
# GCC does not hold a PCH to the optimisation flags of the unit that
# includes it, so a target whose bits depend on its own such flags
# (projmark_assets, -ffp-contract=off: with the shared PCH its generated
# parts differed from the committed ones) takes no PCH (projmark_module
# NO_PCH).
set(PROJMARK_PCH_DEPS_LIB nlohmann_json::nlohmann_json projmark_opencv Eigen3::Eigen)
set(PROJMARK_PCH_DEPS_TEST ${PROJMARK_PCH_DEPS_LIB} GTest::gtest)
set(PROJMARK_PCH_DEPS_GTEST_ONLY GTest::gtest)

function(projmark_pch target kind)
  if(NOT PROJMARK_PCH)
    return()
  endif()
  string(TOLOWER "projmark_pch_${kind}" donor)
  if(NOT TARGET ${donor})
    set(source ${PROJECT_BINARY_DIR}/${donor}.cpp)
    if(NOT EXISTS ${source})
      file(WRITE ${source} "// Donor of the ${kind} precompiled header (cmake/ProjmarkPch.cmake).\n")
    endif()
    add_library(${donor} OBJECT ${source})
    target_link_libraries(${donor} PRIVATE ${PROJMARK_PCH_DEPS_${kind}})
    target_precompile_headers(${donor} PRIVATE ${PROJMARK_PCH_${kind}})
  endif()
  target_precompile_headers(${target} REUSE_FROM ${donor})
endfunction()
