# The part and cell generators (sheet meshes, cell pieces, glTF writers) as a library, the
# make_assets program that regenerates the committed assets, and the tests
# that check the committed files.
# NO_PCH: the parts must come out bit for bit (-ffp-contract=off below). GCC
# does not hold a PCH to the optimisation flags of the unit that includes it,
# and with the shared PCH (built without -ffp-contract=off) the generated
# plate, door, B-pillar and cell pieces differed from the committed files.
projmark_module(assets NO_PCH
  SOURCES tools/sheet_mesh.cpp tools/parts.cpp tools/gltf_writer.cpp tools/sheet_textures.cpp
          tools/cell_pieces.cpp tools/tinygltf_impl.cpp
  DEPS projmark_core projmark_tinygltf Eigen3::Eigen projmark_opencv
  TESTS assets_test.cpp cell_pieces_test.cpp
  TEST_DEPS projmark_scenes projmark_opencv)

add_executable(make_assets tools/make_assets.cpp)
target_link_libraries(make_assets PRIVATE projmark_assets projmark_scenes projmark_opencv CLI11::CLI11)
target_compile_definitions(make_assets PRIVATE PROJMARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# No images in the parts: compile tinygltf without stb (same in every TU).
target_compile_definitions(projmark_assets PUBLIC TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE
  TINYGLTF_NO_EXTERNAL_IMAGE)

# Renders the example scenes into docs/scenes/ with placement error figures.
# Links the renderer (which has its own tinygltf), not projmark_assets.
if(TARGET projmark_renderer)
  add_executable(scene_docs tools/scene_docs.cpp)
  target_link_libraries(scene_docs PRIVATE projmark_renderer CLI11::CLI11)
  target_compile_definitions(scene_docs PRIVATE PROJMARK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
# The committed parts must come out bit for bit the same from a baseline and
# an x86-64-v3 build (PROJMARK_ISA): no a*b+c contracted into FMA here.
target_compile_options(projmark_assets PRIVATE -ffp-contract=off)
