// The one translation unit of projmark_assets that compiles tinygltf's
// implementation (the writer and the asset tests need it; the renderer's
// loader has its own in projmark_renderer, which the assets module does not
// link). The parts carry no images, so stb is compiled out (see
// CMakeLists.txt: TINYGLTF_NO_STB_IMAGE*, set for every user of this library).
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
