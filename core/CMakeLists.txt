projmark_module(core
  SOURCES error.cpp json_reader.cpp atomic_file.cpp progress.cpp cli.cpp
  DEPS nlohmann_json::nlohmann_json CLI11::CLI11 Threads::Threads
  TESTS json_reader_test.cpp atomic_file_test.cpp rng_test.cpp)
