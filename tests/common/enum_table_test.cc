// EnumTable: names, parsing, and the list of valid names an error gives.
#include "common/enum_table.h"

#include <gtest/gtest.h>

namespace hitf {
namespace {

enum class Fruit { kApple, kPear, kPlum, kUnnamed };
constexpr auto kFruitNames = MakeEnumTable<Fruit>({{Fruit::kApple, "apple"}, {Fruit::kPear, "pear"}, {Fruit::kPlum, "plum"}});

TEST(EnumTable, NamesParsesAndListsItsValues) {
  EXPECT_EQ(kFruitNames.Name(Fruit::kPear), "pear");
  EXPECT_EQ(kFruitNames.Find("plum"), Fruit::kPlum);
  EXPECT_FALSE(kFruitNames.Find("Plum").has_value());  // names are exact
  EXPECT_EQ(kFruitNames.Parse("apple", "f.json", "fruit", "fruit"), Fruit::kApple);
  EXPECT_EQ(kFruitNames.ValidNames(), "apple, pear, plum");
  EXPECT_EQ(kFruitNames.Values(), (std::vector<Fruit>{Fruit::kApple, Fruit::kPear, Fruit::kPlum}));
  EXPECT_THROW(kFruitNames.Name(Fruit::kUnnamed), std::logic_error);
}

TEST(EnumTable, AnUnknownNameIsAnInputErrorNamingTheFileFieldAndChoices) {
  try {
    kFruitNames.Parse("kiwi", "basket.json", "items[2].fruit", "fruit");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "basket.json");
    EXPECT_EQ(e.field(), "items[2].fruit");
    EXPECT_EQ(e.reason(), "unknown fruit 'kiwi' (valid: apple, pear, plum)");
  }
}

}  // namespace
}  // namespace hitf
