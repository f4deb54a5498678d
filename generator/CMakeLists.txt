# The effects (one file each, effects/), a frame's three steps (recipe,
# render, record), the dataset plan, writer and merge, and the `generate` and
# `render` commands (render applies a scene's "effects" block, so it lives
# where the effects do).
projmark_module(generator
  SOURCES effects/effects.cpp effects/intensity.cpp effects/blur.cpp effects/noise.cpp
          effects/perspective.cpp effects/overexposure.cpp effects/uneven_illumination.cpp
          effects/pixelation.cpp effects/edge_distortion.cpp
          effects/camera_defects.cpp
          dataset_spec.cpp labels.cpp work_plan.cpp dataset_writer.cpp
          distractors.cpp cell.cpp clutter.cpp frame_recipe.cpp frame_render.cpp item_record.cpp user_negatives.cpp centred_crops.cpp
          sensor_radiance_noise.cpp
          generate.cpp cli_generate.cpp cli_render.cpp
  DEPS projmark_renderer projmark_scenes projmark_core projmark_opencv
  TESTS effects/effects_test.cpp dataset_spec_test.cpp labels_test.cpp work_plan_test.cpp
        dataset_writer_test.cpp distractors_test.cpp cell_test.cpp clutter_test.cpp frame_recipe_test.cpp frame_render_test.cpp
        sensor_radiance_noise_test.cpp user_negatives_test.cpp centred_crops_test.cpp)
target_compile_definitions(projmark_generator PRIVATE
  PROJMARK_VERSION="${PROJECT_VERSION}"
  PROJMARK_SOURCE_ASSET_DIR="${PROJECT_SOURCE_DIR}/assets")
projmark_command(generate generateCommand "render a labeled dataset from a dataset spec")
projmark_command(render renderCommand "render a scene to EXR (radiance + AOVs) and PNG")
