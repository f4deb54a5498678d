// The chunk structure of PNG bytes, checked before a decoder sees them.
//
// Why: libpng allocates a chunk's declared length before it reads the chunk
// (png_read_info), and Debian's libpng 1.6 sets no limit on it. A 351-byte
// texture whose text chunk declared 1.68 GB (fuzz_texture) and a 341-byte
// createsamples template declaring 1.4 GB (fuzz_createsamples) made the
// decoder ask for that much. No valid PNG declares more bytes than the file
// holds, so such a file is refused by its callers (renderer/material_gltf.cpp
// for textures, trainer/createsamples.cpp for -img), the chunk named, before
// any decoder runs.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace projmark {

// Walks the chunks of `bytes` from the signature to IEND and says what is
// wrong, or returns "" when nothing is: a chunk that declares a length over
// 2^31 - 1 (the PNG specification's maximum) or more data than the bytes
// after its header hold. Bytes without the PNG signature, and what follows
// IEND, are not checked: they are left to the decoder.
std::string pngChunkProblem(std::string_view bytes);
// The same for a file, read chunk header by chunk header (not whole). A file
// that cannot be opened has no problem here: the decoder reports it.
std::string pngFileChunkProblem(const std::filesystem::path& file);

}  // namespace projmark
