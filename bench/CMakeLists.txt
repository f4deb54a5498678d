# Benchmarks: `bench_*` executables, not tests. Run them on a quiet machine.

# trainer: the paper's training configuration (ALL, 17 stages, 1000/1000, 24x24).
add_executable(bench_train train_bench.cpp)
target_link_libraries(bench_train PRIVATE projmark_trainer)
