projmark_module(generator
  SOURCES dataset_spec.cpp labels.cpp work_plan.cpp dataset_writer.cpp frame_builder.cpp
          sensor_radiance_noise.cpp
          generate.cpp cli_generate.cpp
  DEPS projmark_renderer projmark_scenes projmark_core projmark_opencv
  TESTS dataset_spec_test.cpp labels_test.cpp work_plan_test.cpp dataset_writer_test.cpp
        frame_builder_test.cpp sensor_radiance_noise_test.cpp)
target_compile_definitions(projmark_generator PRIVATE
  PROJMARK_VERSION="${PROJECT_VERSION}"
  PROJMARK_SOURCE_ASSET_DIR="${PROJECT_SOURCE_DIR}/assets")
projmark_command(generate generateCommand "render a labeled dataset from a dataset spec")
