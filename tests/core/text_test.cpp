// Messages are one printable line whatever they quote, and scenario text values are text that a
// TOML file holds (found by fuzzing the readers, tests/fuzz).
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/text.hpp"
#include "scenario/scenario.hpp"

using namespace rainflood;

TEST(Text, OneLineEscapesBreaksControlsAndBytesThatAreNotUtf8) {
  EXPECT_EQ(core::one_line("line 4: '600,5\r\n7'"), "line 4: '600,5\\r\\n7'");
  EXPECT_EQ(core::one_line(std::string("tag \x01G\x9d") + "!"), "tag \\x01G\\x9d!");
  EXPECT_EQ(core::one_line("Zürich\tBrückenstraße 2 m"), "Zürich\tBrückenstraße 2 m") << "UTF-8 and tabs stay as they are";
  EXPECT_EQ(core::one_line("\xe2\x82"), "\\xe2\\x82") << "a cut-off UTF-8 sequence is two bytes, not a character";
  EXPECT_EQ(core::one_line("\xf0\x88\x88\x88"), "\\xf0\\x88\\x88\\x88") << "an overlong form is not a character";
  EXPECT_EQ(core::one_line("\xed\xa0\x80"), "\\xed\\xa0\\x80") << "nor is a surrogate";
  EXPECT_EQ(core::one_line("\xf0\x9f\x8c\xa7 rain"), "\xf0\x9f\x8c\xa7 rain") << "U+1F327 is";
}

TEST(Text, OneLineCutsTheMiddleOfALongMessageOnACharacterBoundary) {
  std::string long_text = "rain.hyetograph: 'a.csv' line 2: '";
  for (int k = 0; k < 3000; ++k) long_text += "é";
  long_text += "': expected a number";
  const std::string m = core::one_line(long_text, 2000);
  EXPECT_LE(m.size(), 2010u);
  EXPECT_EQ(m.rfind("rain.hyetograph: 'a.csv' line 2:", 0), 0u) << "the start names the key and the file";
  EXPECT_NE(m.find(" ... "), std::string::npos);
  EXPECT_EQ(m.substr(m.size() - 20), "': expected a number") << "the end says what was expected";
  EXPECT_TRUE(core::is_plain_text(m)) << "no character is cut in two";
}

TEST(Text, EveryErrorMessageIsOneLine) {
  const ConfigError e("scenario.toml line 12: expected 'true', saw 't\n'");
  EXPECT_STREQ(e.what(), "scenario.toml line 12: expected 'true', saw 't\\n'");
}

TEST(Text, ScenarioTextWithAControlCharacterIsRefusedAndTabsRoundTrip) {
  scenario::Scenario s;
  try {
    scenario::set_from_text(s, "dem.path", "dem\n.tif", "--set");
    ADD_FAILURE() << "a path with a line break was taken";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("dem.path"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("control characters"), std::string::npos) << e.what();
  }
  EXPECT_THROW(scenario::set_from_text(s, "dem.path", "dem\xff.tif", "--set"), ConfigError) << "bytes that are not UTF-8";
  scenario::set_from_text(s, "dem.path", "my\tdem.tif", "--set");
  EXPECT_NE(scenario::to_toml(s).find("path = \"my\tdem.tif\""), std::string::npos);
}
