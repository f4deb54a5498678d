#include "core/atomic_file.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace projmark {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  fs::path p = fs::path(PROJMARK_TEST_OUTPUT_DIR) / "core" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

TEST(AtomicFile, WritesAndReplacesWholeFiles) {
  fs::path dir = scratch("atomic");
  writeFileAtomic(dir / "a.txt", "first");
  writeFileAtomic(dir / "a.txt", "second");
  EXPECT_EQ(readFile(dir / "a.txt"), "second");
  for (auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename(), "a.txt");
}

TEST(AtomicFile, UncommittedWriteLeavesNoTraceAndKeepsOldFile) {
  fs::path dir = scratch("uncommitted");
  writeFileAtomic(dir / "a.txt", "old");
  {
    AtomicFile f(dir / "a.txt");
    f.write("new but never committed");
  }
  EXPECT_EQ(readFile(dir / "a.txt"), "old");
  int n = 0;
  for ([[maybe_unused]] auto& e : fs::directory_iterator(dir)) ++n;
  EXPECT_EQ(n, 1);
}

TEST(AtomicFile, InjectedDiskFullFailsCleanly) {
  fs::path dir = scratch("diskfull");
  writeFileAtomic(dir / "keep.txt", "intact");
  setWriteFailureAfterBytes(10);
  try {
    writeFileAtomic(dir / "big.txt", std::string(100, 'x'));
    FAIL() << "expected a write failure";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("No space left on device"), std::string::npos) << e.what();
  }
  setWriteFailureAfterBytes(-1);
  EXPECT_EQ(readFile(dir / "keep.txt"), "intact");
  EXPECT_FALSE(fs::exists(dir / "big.txt"));
  EXPECT_FALSE(fs::exists(temporaryPathFor(dir / "big.txt")));
}

}  // namespace
}  // namespace projmark
