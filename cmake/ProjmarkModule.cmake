# projmark_module(NAME [NO_PCH]
#   NO_PCH                       no shared precompiled header (cmake/ProjmarkPch.cmake)
#   SOURCES a.cpp b.cpp          library sources
#   DEPS    projmark_core ...    public link dependencies
#   TESTS   a_test.cpp ...       GoogleTest files beside the code (label "unit")
#   TEST_DEPS ...)               extra link dependencies of the tests
# builds the static library projmark_NAME and, with tests enabled, NAME_tests,
# each with its precompiled headers (cmake/ProjmarkPch.cmake).
function(projmark_module name)
  cmake_parse_arguments(M "NO_PCH" "" "SOURCES;DEPS;TESTS;TEST_DEPS" ${ARGN})
  add_library(projmark_${name} STATIC ${M_SOURCES})
  target_include_directories(projmark_${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(projmark_${name} PUBLIC ${M_DEPS})
  if(NOT M_NO_PCH)
    projmark_pch(projmark_${name} LIB)
  endif()
  if(PROJMARK_BUILD_TESTS AND M_TESTS)
    add_executable(${name}_tests ${M_TESTS})
    target_link_libraries(${name}_tests PRIVATE projmark_${name} ${M_TEST_DEPS} GTest::gtest GTest::gtest_main)
    if(NOT M_NO_PCH)
      projmark_pch(${name}_tests TEST)
    endif()
    target_compile_definitions(${name}_tests PRIVATE
      PROJMARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PROJMARK_TEST_OUTPUT_DIR="${PROJECT_BINARY_DIR}/test-output")
    gtest_discover_tests(${name}_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 120
      WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  endif()
endfunction()

# projmark_command(NAME FUNCTION "summary") registers a `projmark NAME`
# subcommand implemented by `int projmark::FUNCTION(int argc, char** argv)`
# in the calling module's library. app/ generates the dispatch table.
function(projmark_command name function summary)
  set_property(GLOBAL APPEND PROPERTY PROJMARK_COMMANDS "${name}|${function}|${summary}")
endfunction()
