# End-to-end tests (CTest label "e2e"): they run the real `projmark` program.
# Each engineer adds their own block; keep blocks independent.
# The tests of one binary share fixtures in test-output/ (a .vec, background
# images), so each binary holds a RESOURCE_LOCK: its tests run one at a time
# while different binaries still run in parallel.

# eval: `projmark detect` and `projmark eval` on a drawn COCO set.
add_executable(eval_e2e_tests eval_cli_test.cpp)
target_link_libraries(eval_e2e_tests PRIVATE projmark_opencv nlohmann_json::nlohmann_json
                      GTest::gtest GTest::gtest_main)
target_compile_definitions(eval_e2e_tests PRIVATE
  PROJMARK_BINARY="$<TARGET_FILE:projmark>" PROJMARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PROJMARK_TEST_OUTPUT_DIR="${PROJECT_BINARY_DIR}/test-output")
add_dependencies(eval_e2e_tests projmark)
projmark_pch(eval_e2e_tests GTEST_ONLY)
gtest_discover_tests(eval_e2e_tests PROPERTIES LABELS e2e RESOURCE_LOCK eval_e2e_tests DISCOVERY_TIMEOUT 120
  WORKING_DIRECTORY ${PROJECT_BINARY_DIR})

# farm: the Slurm integration test (label "slurm", run by .ci/slurm-test, not
# with unit/e2e): a private single-node Slurm renders a dataset as 4 shards.
add_test(NAME slurm_farm COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/slurm/run.sh $<TARGET_FILE:projmark>)
set_tests_properties(slurm_farm PROPERTIES LABELS slurm TIMEOUT 900 RUN_SERIAL TRUE)

# trainer: `projmark createsamples` and `projmark train` (resume after SIGKILL,
# out-of-negatives, flag errors) on drawn markers.
add_executable(train_e2e_tests train_cli_test.cpp)
target_link_libraries(train_e2e_tests PRIVATE projmark_trainer GTest::gtest GTest::gtest_main)
target_compile_definitions(train_e2e_tests PRIVATE
  PROJMARK_BINARY="$<TARGET_FILE:projmark>" PROJMARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PROJMARK_TEST_OUTPUT_DIR="${PROJECT_BINARY_DIR}/test-output")
add_dependencies(train_e2e_tests projmark)
projmark_pch(train_e2e_tests GTEST_ONLY)
gtest_discover_tests(train_e2e_tests PROPERTIES LABELS e2e RESOURCE_LOCK train_e2e_tests DISCOVERY_TIMEOUT 120
  WORKING_DIRECTORY ${PROJECT_BINARY_DIR})

# renderer: `projmark render` on scene files (bad input -> exit 2 naming the
# field; EXR + PNG + sidecar; same bytes on 1 and 2 threads).
add_executable(render_e2e_tests render_cli_test.cpp)
target_link_libraries(render_e2e_tests PRIVATE projmark_opencv GTest::gtest GTest::gtest_main)
target_compile_definitions(render_e2e_tests PRIVATE
  PROJMARK_BINARY="$<TARGET_FILE:projmark>" PROJMARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PROJMARK_TEST_OUTPUT_DIR="${PROJECT_BINARY_DIR}/test-output")
add_dependencies(render_e2e_tests projmark)
projmark_pch(render_e2e_tests GTEST_ONLY)
gtest_discover_tests(render_e2e_tests PROPERTIES LABELS e2e RESOURCE_LOCK render_e2e_tests DISCOVERY_TIMEOUT 120
  WORKING_DIRECTORY ${PROJECT_BINARY_DIR})

# reliability: limits refused with exit 2 and the exact message; disk full
# partway through `projmark generate` (injected), then a rerun, identical to
# an uninterrupted run (tests/reliability_e2e_test.cpp).
add_executable(reliability_e2e_tests reliability_e2e_test.cpp)
target_link_libraries(reliability_e2e_tests PRIVATE nlohmann_json::nlohmann_json GTest::gtest
                                             GTest::gtest_main)
target_compile_definitions(reliability_e2e_tests PRIVATE
  PROJMARK_BINARY="$<TARGET_FILE:projmark>" PROJMARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PROJMARK_TEST_OUTPUT_DIR="${PROJECT_BINARY_DIR}/test-output")
add_dependencies(reliability_e2e_tests projmark)
projmark_pch(reliability_e2e_tests GTEST_ONLY)
gtest_discover_tests(reliability_e2e_tests PROPERTIES LABELS e2e RESOURCE_LOCK reliability_e2e_tests DISCOVERY_TIMEOUT 120
  WORKING_DIRECTORY ${PROJECT_BINARY_DIR})

# generator: `projmark generate` (bad spec -> exit 2 and nothing written; same
# bytes on 1/2 threads and 1/3 shards; SIGKILL part way, resume, same bytes).
add_executable(generate_e2e_tests generate_cli_test.cpp)
target_link_libraries(generate_e2e_tests PRIVATE projmark_opencv GTest::gtest GTest::gtest_main)
target_compile_definitions(generate_e2e_tests PRIVATE
  PROJMARK_BINARY="$<TARGET_FILE:projmark>" PROJMARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PROJMARK_TEST_OUTPUT_DIR="${PROJECT_BINARY_DIR}/test-output")
add_dependencies(generate_e2e_tests projmark)
projmark_pch(generate_e2e_tests GTEST_ONLY)
gtest_discover_tests(generate_e2e_tests PROPERTIES LABELS e2e RESOURCE_LOCK generate_e2e_tests DISCOVERY_TIMEOUT 120
  WORKING_DIRECTORY ${PROJECT_BINARY_DIR})

# experiment: `projmark experiment scenes/experiments/tiny.json` end to end
# (tables, plots, report; a second run skips every step), bad specs -> exit 2.
add_executable(experiment_e2e_tests experiment_tiny_test.cpp)
target_link_libraries(experiment_e2e_tests PRIVATE nlohmann_json::nlohmann_json GTest::gtest
                      GTest::gtest_main)
target_compile_definitions(experiment_e2e_tests PRIVATE
  PROJMARK_BINARY="$<TARGET_FILE:projmark>" PROJMARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PROJMARK_TEST_OUTPUT_DIR="${PROJECT_BINARY_DIR}/test-output")
add_dependencies(experiment_e2e_tests projmark)
projmark_pch(experiment_e2e_tests GTEST_ONLY)
gtest_discover_tests(experiment_e2e_tests PROPERTIES LABELS e2e RESOURCE_LOCK experiment_e2e_tests DISCOVERY_TIMEOUT 120
  WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
