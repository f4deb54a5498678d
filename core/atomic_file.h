// Outputs are written to a temporary name beside the target and renamed into
// place, so a reader (or a resumed run) sees either the old file or the whole
// new one, never a half-written file.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

namespace projmark {

// Writes `bytes` to `path` atomically (temp file + fsync + rename). Creates the
// parent directory. Throws std::runtime_error naming the file on failure; the
// temporary file is removed.
void writeFileAtomic(const std::filesystem::path& path, std::string_view bytes);

// Reads a whole file; throws InputError naming it if it cannot be read.
std::string readFile(const std::filesystem::path& path);

// The temporary name writeFileAtomic and AtomicFile use for `path`.
std::filesystem::path temporaryPathFor(const std::filesystem::path& path);

// Whether `path` has the form of such a temporary name (".NAME.tmp.PID"): a
// file a writer left behind when it was killed before its rename.
bool isTemporaryPath(const std::filesystem::path& path);

// Streaming variant: write() any number of times, then commit(). Destroyed
// without commit() (an exception, a failed write) removes the temporary file.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(const void* data, std::size_t size);
  void write(std::string_view s) { write(s.data(), s.size()); }
  void commit();
  const std::filesystem::path& temporaryPath() const { return tmp_; }

 private:
  std::filesystem::path path_;
  std::filesystem::path tmp_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
};

// Test hook for the disk-full case: after this many more bytes written by
// AtomicFile/writeFileAtomic, writes fail as if the disk were full (ENOSPC).
// A negative value (the default) disables it. Also read once from the
// environment variable PROJMARK_FAIL_WRITES_AFTER_BYTES.
void setWriteFailureAfterBytes(long long bytes);

}  // namespace projmark
