// SHA-256 (FIPS 180-4) for the checksums in dataset manifests: a resumed run
// trusts a finished item only if its files still hash to what its record says,
// and a farm merge checks every shard's files the same way.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace projmark {

// Incremental hasher: update() any number of times, then hexDigest() once.
class Sha256 {
 public:
  Sha256();
  void update(const void* data, std::size_t size);
  void update(std::string_view s) { update(s.data(), s.size()); }
  std::array<std::uint8_t, 32> digest();  // finalises; the hasher is spent afterwards
  std::string hexDigest();                // 64 lowercase hex digits

 private:
  void block(const std::uint8_t* p);
  std::array<std::uint32_t, 8> h_;
  std::array<std::uint8_t, 64> buf_{};
  std::size_t bufLen_ = 0;
  std::uint64_t totalBytes_ = 0;
  bool finished_ = false;
};

// Lowercase hex SHA-256 of a byte string.
std::string sha256Hex(std::string_view bytes);

// Lowercase hex SHA-256 of a file's contents; throws InputError naming the
// file if it cannot be read.
std::string sha256File(const std::filesystem::path& path);

}  // namespace projmark
