# Fuzz targets, one per input format (fuzz/fuzz_*.cpp, each defining
# LLVMFuzzerTestOneInput).
#
# With PROJMARK_FUZZ=ON (clang only; see CMakePresets.json "fuzz" and
# .ci/fuzz) every library is compiled with -fsanitize=fuzzer-no-link,address,
# undefined and each target links libFuzzer's main. CTest test fuzz_NAME
# (label "fuzz") runs it for $FUZZ_SECONDS (default 60) on a scratch copy of
# fuzz/corpus/NAME and fails on any finding (crash, leak, UB, timeout, OOM).
#
# In an ordinary build (gcc or clang, with or without PROJMARK_SANITIZE) each
# target is linked with fuzz/replay_main.cpp instead and CTest test
# fuzz_replay_NAME (label "unit") feeds it every file of fuzz/corpus/NAME and
# fuzz/regressions/NAME: the seeds keep parsing, and every input a fuzz run
# ever crashed on stays fixed.
include_guard(GLOBAL)

set(PROJMARK_FUZZ_SECONDS 60 CACHE STRING "Default seconds per fuzz target (env FUZZ_SECONDS overrides)")

if(PROJMARK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PROJMARK_FUZZ needs clang (libFuzzer): configure with "
                        "-DCMAKE_CXX_COMPILER=clang++-14 or the \"fuzz\" preset")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -gline-tables-only)
  add_link_options(-fsanitize=address,undefined)
endif()

# projmark_fuzz_target(NAME SOURCE DEPS ... [ENV VAR=VALUE ...])
# ENV: environment of the fuzz run only (fuzz_NAME), for limits a library
# reads at load time, before LLVMFuzzerInitialize could set them.
function(projmark_fuzz_target name source)
  cmake_parse_arguments(F "" "" "DEPS;ENV" ${ARGN})
  set(corpus ${PROJECT_SOURCE_DIR}/fuzz/corpus/${name})
  set(regressions ${PROJECT_SOURCE_DIR}/fuzz/regressions/${name})
  if(PROJMARK_FUZZ)
    add_executable(fuzz_${name} ${source} ${PROJECT_SOURCE_DIR}/fuzz/fuzz_support.cpp)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(fuzz_${name} PRIVATE ${F_DEPS})
    target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR})
    add_test(NAME fuzz_${name}
             COMMAND sh ${PROJECT_SOURCE_DIR}/fuzz/run_fuzzer.sh $<TARGET_FILE:fuzz_${name}>
                     ${corpus} ${PROJECT_BINARY_DIR}/fuzz-work/${name} ${PROJMARK_FUZZ_SECONDS})
    set_tests_properties(fuzz_${name} PROPERTIES LABELS fuzz TIMEOUT 3600)
    if(F_ENV)
      set_tests_properties(fuzz_${name} PROPERTIES ENVIRONMENT "${F_ENV}")
    endif()
  elseif(PROJMARK_BUILD_TESTS)
    add_executable(fuzz_replay_${name} ${source} ${PROJECT_SOURCE_DIR}/fuzz/fuzz_support.cpp
                                       ${PROJECT_SOURCE_DIR}/fuzz/replay_main.cpp)
    target_link_libraries(fuzz_replay_${name} PRIVATE ${F_DEPS})
    target_include_directories(fuzz_replay_${name} PRIVATE ${PROJECT_SOURCE_DIR})
    add_test(NAME fuzz_replay_${name} COMMAND fuzz_replay_${name} ${corpus} ${regressions})
    set_tests_properties(fuzz_replay_${name} PROPERTIES LABELS unit TIMEOUT 300)
  endif()
endfunction()
