projmark_module(renderer
  SOURCES distortion.cpp panel_footprint.cpp sensor.cpp sensor_noise.cpp sensor_blooming.cpp
          mesh.cpp material_gltf.cpp scene_geometry.cpp trace_scene.cpp projection.cpp projector.cpp render.cpp sampler.cpp image_output.cpp
          placement.cpp
  DEPS projmark_core projmark_scenes projmark_opencv Eigen3::Eigen TBB::tbb embree
       OpenImageIO::OpenImageIO projmark_tinygltf
       projmark_assets  # the one tinygltf implementation (assets/tools/tinygltf_impl.cpp)
  TESTS area_lamp_test.cpp mesh_test.cpp panel_footprint_test.cpp bsdf_test.cpp material_gltf_test.cpp light_test.cpp distortion_test.cpp projector_test.cpp render_test.cpp sampler_test.cpp sensor_test.cpp placement_test.cpp
  TEST_DEPS opencv_calib3d)
# The instruction set is chosen for the whole project (PROJMARK_ISA,
# cmake/ProjmarkIsa.cmake), never per library: see there why.
# The integrator's square roots as bare instructions: with errno semantics
# (GCC's default) every std::sqrt carries a compare and a libm fallback
# call for negative input, which nothing here reads. Same results.
set_source_files_properties(render.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
# The flag defines __NO_MATH_ERRNO__, which the shared PCH was built without.
set_source_files_properties(render.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
