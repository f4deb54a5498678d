#include "core/sha256.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/atomic_file.h"
#include "core/error.h"

namespace projmark {
namespace {

// FIPS 180-4 / NIST example vectors.
TEST(Sha256, KnownVectors) {
  EXPECT_EQ(sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// Padding boundaries: 55, 56, 63, 64 bytes (one or two final blocks).
TEST(Sha256, IncrementalEqualsOneShotAcrossBlockBoundaries) {
  for (std::size_t n : {0u, 1u, 55u, 56u, 63u, 64u, 65u, 127u, 128u, 1000u}) {
    std::string s(n, '\0');
    for (std::size_t i = 0; i < n; ++i) s[i] = static_cast<char>(i * 31 + 7);
    Sha256 h;
    for (std::size_t i = 0; i < n; i += 13) h.update(s.substr(i, 13));
    EXPECT_EQ(h.hexDigest(), sha256Hex(s)) << n;
  }
}

TEST(Sha256, FileMatchesBytesAndMissingFileIsInputError) {
  auto dir = std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "sha256_test";
  std::string bytes(200000, 'x');
  writeFileAtomic(dir / "f.bin", bytes);
  EXPECT_EQ(sha256File(dir / "f.bin"), sha256Hex(bytes));
  EXPECT_THROW(sha256File(dir / "missing.bin"), InputError);
}

}  // namespace
}  // namespace projmark
