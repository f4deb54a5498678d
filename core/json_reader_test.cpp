#include "core/json_reader.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace projmark {
namespace {

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(JsonReader, ReadsTypedFieldsWithDefaults) {
  auto doc =
      JsonDocument::parse(R"({"a": 2.5, "n": 3, "s": "x", "b": true, "v": [1,2,3]})", "t.json");
  JsonReader r = doc.root();
  EXPECT_DOUBLE_EQ(r.number("a"), 2.5);
  EXPECT_EQ(r.integer("n"), 3);
  EXPECT_EQ(r.string("s"), "x");
  EXPECT_TRUE(r.boolean("b"));
  EXPECT_EQ(r.numbers("v", 3), (std::vector<double>{1, 2, 3}));
  EXPECT_DOUBLE_EQ(r.number("missing", 7.0), 7.0);
  EXPECT_NO_THROW(r.finish());
}

TEST(JsonReader, UnknownFieldNamesFileAndPath) {
  auto doc = JsonDocument::parse(R"({"camera": {"focal": 1, "typo": 2}})", "scene.json");
  JsonReader cam = doc.root().object("camera");
  cam.number("focal");
  std::string msg = errorOf([&] { cam.finish(); });
  EXPECT_NE(msg.find("scene.json: /camera/typo: unknown field"), std::string::npos) << msg;
}

TEST(JsonReader, WrongTypeAndRangeSayWhatWasExpected) {
  auto doc = JsonDocument::parse(R"({"x": "abc", "y": -1, "k": "cube", "i": 1.5})", "s.json");
  JsonReader r = doc.root();
  EXPECT_NE(errorOf([&] { r.number("x"); }).find("s.json: /x: expected a number, got a string"),
            std::string::npos);
  EXPECT_NE(
      errorOf([&] { r.number("y", {.min = 0}); }).find("/y: expected a finite number >= 0, got -1"),
      std::string::npos);
  EXPECT_NE(errorOf([&] {
              r.choice("k", {"square", "circle"});
            }).find("/k: expected one of \"square\", \"circle\", got \"cube\""),
            std::string::npos);
  EXPECT_NE(errorOf([&] { r.integer("i"); }).find("/i: expected an integer"), std::string::npos);
  EXPECT_NE(errorOf([&] { r.number("absent"); }).find("/absent: required field is missing"),
            std::string::npos);
}

TEST(JsonReader, ArrayElementsCarryTheirIndex) {
  auto doc = JsonDocument::parse(R"({"lamps": [{"w": 1}, {"w": "no"}]})", "s.json");
  JsonReader lamps = doc.root().array("lamps");
  ASSERT_EQ(lamps.size(), 2u);
  EXPECT_DOUBLE_EQ(lamps[0].number("w"), 1.0);
  EXPECT_NE(errorOf([&] { lamps[1].number("w"); }).find("s.json: /lamps/1/w: expected a number"),
            std::string::npos);
}

TEST(JsonReader, ParseErrorGivesLineAndColumn) {
  std::string msg = errorOf([] { JsonDocument::parse("{\n  \"a\": 1,\n  oops\n}", "bad.json"); });
  EXPECT_NE(msg.find("bad.json: invalid JSON at line 3"), std::string::npos) << msg;
}

TEST(JsonReader, NumberOverflowIsAnInputError) {
  // nlohmann's parser throws out_of_range, not parse_error, for 1e6666; it
  // escaped as an internal error until the scene fuzzer found it.
  std::string msg = errorOf([] { JsonDocument::parse("{\"a\": 1e6666}", "big.json"); });
  EXPECT_NE(msg.find("big.json: invalid JSON ("), std::string::npos) << msg;
  EXPECT_NE(msg.find("number overflow"), std::string::npos) << msg;
}

TEST(JsonReader, MissingFileIsAnInputError) {
  std::string msg = errorOf([] { JsonDocument::load("/nonexistent/x.json"); });
  EXPECT_NE(msg.find("/nonexistent/x.json: cannot open file"), std::string::npos) << msg;
}

TEST(JsonReader, FilePathsAreRelativeToTheDocument) {
  auto doc =
      JsonDocument::parse(R"({"mesh": "parts/plate.gltf", "abs": "/x/y"})", "/data/scenes/a.json");
  EXPECT_EQ(doc.root().filePath("mesh"), std::filesystem::path("/data/scenes/parts/plate.gltf"));
  EXPECT_EQ(doc.root().filePath("abs"), std::filesystem::path("/x/y"));
}

}  // namespace
}  // namespace projmark
