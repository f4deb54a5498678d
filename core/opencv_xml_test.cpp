// The checks that keep OpenCV's XML parser off the texts it crashes on; the
// inputs that crashed it are replayed by fuzz_replay_cascade_xml.
#include "core/opencv_xml.h"

#include <string>

#include <gtest/gtest.h>

namespace projmark {
namespace {

TEST(OpenCvXml, RefusesWhatCrashesTheParserAndKeepsCompleteText) {
  const std::string good = "<?xml version=\"1.0\"?>\n<opencv_storage>\n</opencv_storage>\n";
  EXPECT_EQ(openCvXmlProblem(good), "");
  std::string crlf =
      "<?xml version=\"1.0\"?>\r\n<opencv_storage a=\r\n\"1\">\r\n</opencv_storage>\r\n";
  EXPECT_EQ(openCvXmlProblem(crlf), "");
  // The fuzz finding's shape: carriage returns after an attribute's '='.
  const std::string cr = "<?xml ve=\r\r\r\"1.0\"e>\n";
  EXPECT_NE(openCvXmlProblem(cr).find("carriage return without a line feed at offset 9"),
            std::string::npos)
      << openCvXmlProblem(cr);
  EXPECT_NE(openCvXmlProblem("<a b=\"1\">\r").find("offset 9"), std::string::npos);
  EXPECT_NE(openCvXmlProblem(std::string("<a b=\0\"1\">", 10)).find("NUL byte at offset 5"),
            std::string::npos);
  EXPECT_NE(openCvXmlProblem("<a b=").find("truncated"), std::string::npos);
  EXPECT_NE(openCvXmlProblem("  \n").find("truncated"), std::string::npos);
  EXPECT_NE(openCvXmlProblem("").find("truncated"), std::string::npos);
}

}  // namespace
}  // namespace projmark
