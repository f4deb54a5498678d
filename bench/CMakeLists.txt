# Benchmarks: `bench_*` executables, not tests. Run them on a quiet machine.

# trainer: the paper's training configuration (ALL, 17 stages, 1000/1000, 24x24);
# eval scores the cascade on a dataset's test frames.
add_executable(bench_train train_bench.cpp)
target_link_libraries(bench_train PRIVATE projmark_trainer projmark_eval)

# renderer: integrator rays/s vs raw Embree rtcIntersect1/rtcOccluded1 of the
# same rays on scenes/plate.json at 1632x1088, 16 spp.
add_executable(bench_render render_bench.cpp)
target_link_libraries(bench_render PRIVATE projmark_renderer projmark_generator embree TBB::tbb)
target_compile_definitions(bench_render PRIVATE PROJMARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# generator: the "Full" training set (1000 pos + 1000 neg) + 20 validation frames.
add_executable(bench_generate generate_bench.cpp)
target_link_libraries(bench_generate PRIVATE projmark_generator)
target_compile_definitions(bench_generate PRIVATE PROJMARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# reliability: generate + train repeatedly for SOAK_SECONDS; RSS flat, bytes identical.
add_executable(bench_soak soak.cpp)
target_link_libraries(bench_soak PRIVATE projmark_generator projmark_trainer)

# transfer: per shape's Full set, generate + train the paper's configuration,
# false positives per megapixel on marker-free photographs (--photos DIR) and
# recall/precision per exposure class on the dataset's own test set.
add_executable(bench_transfer transfer_bench.cpp)
target_link_libraries(bench_transfer PRIVATE projmark_generator projmark_trainer projmark_eval TBB::tbb)
target_compile_definitions(bench_transfer PRIVATE PROJMARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
