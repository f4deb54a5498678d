projmark_module(core
  SOURCES error.cpp json_reader.cpp atomic_file.cpp progress.cpp cli.cpp vec_file.cpp limits.cpp sha256.cpp png_chunks.cpp opencv_xml.cpp
          coco.cpp subprocess.cpp more_negatives.cpp
  DEPS nlohmann_json::nlohmann_json CLI11::CLI11 Threads::Threads projmark_opencv Eigen3::Eigen
  TESTS json_reader_test.cpp limits_test.cpp png_chunks_test.cpp opencv_xml_test.cpp atomic_file_test.cpp rng_test.cpp vec_file_test.cpp sha256_test.cpp
        math_test.cpp enum_names_test.cpp coco_test.cpp subprocess_test.cpp more_negatives_test.cpp)
