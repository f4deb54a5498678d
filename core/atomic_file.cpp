#include "core/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "core/error.h"
#include "core/limits.h"

namespace projmark {

namespace {

std::atomic<long long>& failureBudget() {
  static std::atomic<long long> budget = [] {
    const char* env = std::getenv("PROJMARK_FAIL_WRITES_AFTER_BYTES");
    return env ? std::atoll(env) : -1LL;
  }();
  return budget;
}

// Returns false when the injected failure budget is exhausted.
bool consumeBudget(std::size_t n) {
  auto& b = failureBudget();
  long long cur = b.load();
  if (cur < 0) return true;
  while (true) {
    if (cur < static_cast<long long>(n)) {
      b.store(0);
      return false;
    }
    if (b.compare_exchange_weak(cur, cur - static_cast<long long>(n))) return true;
  }
}

[[noreturn]] void failWrite(const std::filesystem::path& path, int err) {
  throw std::runtime_error("cannot write " + path.string() + ": " + std::strerror(err));
}

}  // namespace

void setWriteFailureAfterBytes(long long bytes) {
  failureBudget().store(bytes);
}

std::filesystem::path temporaryPathFor(const std::filesystem::path& path) {
  // The pid keeps two processes writing the same target (a shard run twice)
  // from sharing a temporary file.
  return path.parent_path() /
         ("." + path.filename().string() + ".tmp." + std::to_string(::getpid()));
}

bool isTemporaryPath(const std::filesystem::path& path) {
  const std::string name = path.filename().string();
  const std::size_t tag = name.rfind(".tmp.");
  if (name.size() < 2 || name[0] != '.' || tag == std::string::npos || tag < 2) return false;
  const std::size_t pid = tag + 5;
  return pid < name.size() && name.find_first_not_of("0123456789", pid) == std::string::npos;
}

AtomicFile::AtomicFile(std::filesystem::path path) : path_(std::move(path)) {
  if (path_.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(path_.parent_path(), ec);
    if (ec)
      throw std::runtime_error("cannot create directory " + path_.parent_path().string() + ": " +
                               ec.message());
  }
  tmp_ = temporaryPathFor(path_);
  file_ = std::fopen(tmp_.c_str(), "wb");
  if (!file_) failWrite(tmp_, errno);
}

AtomicFile::~AtomicFile() {
  if (file_) std::fclose(file_);
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
  }
}

void AtomicFile::write(const void* data, std::size_t size) {
  if (!consumeBudget(size)) failWrite(path_, ENOSPC);
  if (size && std::fwrite(data, 1, size, file_) != size) failWrite(path_, errno);
}

void AtomicFile::commit() {
  if (std::fflush(file_) != 0) failWrite(path_, errno);
  if (::fsync(::fileno(file_)) != 0) failWrite(path_, errno);
  std::fclose(file_);
  file_ = nullptr;
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec)
    throw std::runtime_error("cannot rename " + tmp_.string() + " to " + path_.string() + ": " +
                             ec.message());
  committed_ = true;
}

void writeFileAtomic(const std::filesystem::path& path, std::string_view bytes) {
  AtomicFile f(path);
  f.write(bytes);
  f.commit();
}

std::string readFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throwInputError(path.string(), "", "cannot open file");
  // Refuse before reading: a multi-gigabyte "spec" would otherwise exhaust memory.
  std::error_code sizeError;
  if (std::filesystem::is_regular_file(path, sizeError)) {
    const auto bytes = std::filesystem::file_size(path, sizeError);
    if (!sizeError) checkLimit(Limit::FileBytes, static_cast<double>(bytes), path.string(), "");
  }
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throwInputError(path.string(), "", "read error");
  return s.str();
}

}  // namespace projmark
