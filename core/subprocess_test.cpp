#include "core/subprocess.h"

#include <gtest/gtest.h>

#include <csignal>

namespace projmark {
namespace {

std::filesystem::path scratch(const std::string& name) {
  auto d = std::filesystem::path(PROJMARK_TEST_OUTPUT_DIR) / "core" / "subprocess";
  std::filesystem::create_directories(d);
  std::filesystem::remove(d / name);
  return d / name;
}

TEST(Subprocess, ReturnsTheExitCodeAndAppendsBothStreamsToTheLog) {
  const auto log = scratch("log.txt");
  EXPECT_EQ(runSubprocess("/bin/sh", "sh", {"-c", "echo out; echo err >&2; exit 3"}, log), 3);
  EXPECT_EQ(runSubprocess("/bin/sh", "sh", {"-c", "echo again"}, log), 0);
  EXPECT_EQ(tailOfFile(log, 2), "  err\n  again\n");
  EXPECT_EQ(tailOfFile(log, 10), "  out\n  err\n  again\n");
}

TEST(Subprocess, ASignalAndAMissingProgramHaveTheirCodes) {
  const auto log = scratch("signal.txt");
  EXPECT_EQ(runSubprocess("/bin/sh", "sh", {"-c", "kill -9 $$"}, log), 128 + SIGKILL);
  EXPECT_EQ(runSubprocess("/nonexistent/program", "x", {}, log), 127);
  EXPECT_EQ(tailOfFile(scratch("absent.txt"), 3), "");
}

}  // namespace
}  // namespace projmark
