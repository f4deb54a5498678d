#include "core/enum_names.h"

#include <gtest/gtest.h>

#include "core/exposure_class.h"

namespace projmark {
namespace {

enum class Fruit { Apple, Pear, Plum };
constexpr EnumNames<Fruit, 3> kFruitNames{
    "fruit", {{{Fruit::Apple, "apple"}, {Fruit::Pear, "pear"}, {Fruit::Plum, "plum"}}}};

TEST(EnumNames, NamesAndParsesEachWay) {
  static_assert(kFruitNames.name(Fruit::Pear)[0] == 'p');
  static_assert(*kFruitNames.find("plum") == Fruit::Plum);
  for (Fruit f : kFruitNames.values()) EXPECT_EQ(kFruitNames.parse(kFruitNames.name(f)), f);
  EXPECT_FALSE(kFruitNames.find("Apple"));  // names are case-sensitive
  EXPECT_EQ(kFruitNames.list(), "apple, pear, plum");
  EXPECT_EQ(kFruitNames.names(), (std::vector<std::string>{"apple", "pear", "plum"}));
}

TEST(EnumNames, UnknownNameIsAnInputErrorListingTheAllowedNames) {
  try {
    kFruitNames.parse("kiwi", "basket.json", "/items/2/kind");
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "basket.json: /items/2/kind: unknown fruit \"kiwi\"; expected one of apple, "
                 "pear, plum");
  }
  try {
    kFruitNames.parse("");
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "unknown fruit \"\"; expected one of apple, pear, plum");
  }
}

TEST(ExposureClass, NamesAreTheCocoAttributeValues) {
  EXPECT_STREQ(exposureClassName(ExposureClass::Underexposed), "underexposed");
  EXPECT_STREQ(exposureClassName(ExposureClass::Normal), "normal");
  EXPECT_STREQ(exposureClassName(ExposureClass::Overexposed), "overexposed");
  EXPECT_STREQ(exposureClassName(ExposureClass::Excluded), "excluded");
  for (ExposureClass c : kExposureClassNames.values())
    EXPECT_EQ(parseExposureClass(exposureClassName(c)), c);
  EXPECT_THROW(parseExposureClass("bright", "a.json", "/annotations/0/attributes/exposure"),
               InputError);
  EXPECT_EQ(std::size(kScoredExposureClasses), 3u);
  for (ExposureClass c : kScoredExposureClasses) EXPECT_NE(c, ExposureClass::Excluded);
}

}  // namespace
}  // namespace projmark
