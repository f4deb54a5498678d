# One fuzz target per input format; see cmake/ProjmarkFuzz.cmake for the two
# ways each is built (libFuzzer with PROJMARK_FUZZ, corpus replay otherwise).
include(ProjmarkFuzz)
projmark_fuzz_target(scene fuzz_scene.cpp DEPS projmark_generator projmark_scenes)
projmark_fuzz_target(gltf fuzz_gltf.cpp DEPS projmark_renderer)
projmark_fuzz_target(texture fuzz_texture.cpp DEPS projmark_renderer)
projmark_fuzz_target(vec fuzz_vec.cpp DEPS projmark_core)
projmark_fuzz_target(info_dat fuzz_info_dat.cpp DEPS projmark_core)
projmark_fuzz_target(bg_txt fuzz_bg_txt.cpp DEPS projmark_core)
projmark_fuzz_target(coco fuzz_coco.cpp DEPS projmark_core)
projmark_fuzz_target(cascade_xml fuzz_cascade_xml.cpp DEPS projmark_trainer)
# OpenCV reads its decoder limit once, when libopencv_imgcodecs loads: 65,536
# px (kFuzzImagePixels) keeps a header claiming 2^30 px from allocating a
# gigabyte before decodeTemplate's own image_pixels check.
projmark_fuzz_target(createsamples fuzz_createsamples.cpp DEPS projmark_trainer
                     ENV OPENCV_IO_MAX_IMAGE_PIXELS=65536)
if(TARGET projmark_generator)
  projmark_fuzz_target(dataset_spec fuzz_dataset_spec.cpp DEPS projmark_generator)
endif()
