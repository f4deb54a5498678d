#include "core/png_chunks.h"

#include <cstdint>
#include <cstring>
#include <fstream>

namespace projmark {

namespace {

constexpr std::string_view kSignature{"\x89PNG\r\n\x1a\n", 8};

std::uint32_t bigEndian32(std::string_view b, std::size_t at) {
  return std::uint32_t(static_cast<unsigned char>(b[at])) << 24 |
         std::uint32_t(static_cast<unsigned char>(b[at + 1])) << 16 |
         std::uint32_t(static_cast<unsigned char>(b[at + 2])) << 8 |
         std::uint32_t(static_cast<unsigned char>(b[at + 3]));
}

// The chunk type as text when it is four letters (as every valid type is),
// else its bytes in hex.
std::string typeName(std::string_view type) {
  bool letters = true;
  for (char c : type) letters = letters && ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'));
  if (letters) return "'" + std::string(type) + "'";
  static const char* hex = "0123456789abcdef";
  std::string out = "0x";
  for (char c : type) {
    out += hex[static_cast<unsigned char>(c) >> 4];
    out += hex[static_cast<unsigned char>(c) & 15];
  }
  return out;
}

// The walk over a file of `size` bytes whose 8 bytes at an offset
// `readAt(offset, out)` reads (false: cannot).
template <class ReadAt>
std::string walkChunks(std::uint64_t size, const ReadAt& readAt) {
  char head[8];
  if (size < kSignature.size() || !readAt(0, head) || std::string_view(head, 8) != kSignature)
    return {};
  std::uint64_t at = kSignature.size();
  // A chunk: 4-byte length, 4-byte type, `length` bytes of data, 4-byte CRC.
  while (at + 8 <= size && readAt(at, head)) {
    const std::string_view view(head, 8);
    const std::uint64_t length = bigEndian32(view, 0);
    const std::string_view type = view.substr(4, 4);
    const std::uint64_t after = size - (at + 8);
    if (type == "IEND") return {};  // no data, nothing allocated: a missing CRC is the decoder's
    if (length > 0x7fffffffu)
      return "PNG chunk " + typeName(type) + " at byte " + std::to_string(at) + " declares " +
             std::to_string(length) + " bytes, over the format's maximum of 2147483647";
    if (length + 4 > after)
      return "PNG chunk " + typeName(type) + " at byte " + std::to_string(at) + " declares " +
             std::to_string(length) + " bytes of data, but only " + std::to_string(after) +
             " bytes (data and CRC) follow: the file is truncated or corrupt";
    at += 12 + length;
  }
  return {};
}

}  // namespace

std::string pngChunkProblem(std::string_view bytes) {
  return walkChunks(bytes.size(), [&](std::uint64_t at, char* out) {
    if (at + 8 > bytes.size()) return false;
    std::memcpy(out, bytes.data() + at, 8);
    return true;
  });
}

std::string pngFileChunkProblem(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(file, ec);
  if (!in || ec) return {};
  return walkChunks(size, [&](std::uint64_t at, char* out) {
    return static_cast<bool>(in.seekg(static_cast<std::streamoff>(at)) && in.read(out, 8));
  });
}

}  // namespace projmark
