// The chunk structure of PNG bytes, checked before a decoder sees them.
//
// Why: libpng allocates a chunk's declared length before it reads the chunk
// (png_read_info), and Debian's libpng sets no limit on it. A 341-byte file
// whose text chunk declares 1.4 GB made the decoder ask for 1.4 GB (found by
// fuzz_createsamples; fuzz/regressions/createsamples/). No valid PNG declares
// more bytes than the file holds, so such a file is refused here, with the
// chunk named, before any allocation.
#pragma once

#include <string>
#include <string_view>

namespace projmark {

// Walks the chunks of `bytes` from the signature to IEND and says what is
// wrong, or returns "" when nothing is: a chunk that declares a length over
// 2^31 - 1 (the PNG specification's maximum) or more data than the bytes
// after its header hold. Bytes without the PNG signature, and what follows
// IEND, are not checked: they are left to the decoder.
std::string pngChunkProblem(std::string_view bytes);

}  // namespace projmark
