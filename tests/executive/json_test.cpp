// executive/base/json.hpp: what we write parses back to the same values (strings with
// quotes, backslashes and control characters, numbers to the last bit, non-finite as
// null), and a malformed file is a ConfigError naming the file and line.
#include "executive/base/json.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace kestrel::json {
namespace {

// Every control character, both quotes' worth of escaping and a UTF-8 letter.
std::string nasty_string() {
  std::string s = "a \"quoted\" \\back\\slash/ ";
  for (int c = 1; c < 0x20; ++c) s += static_cast<char>(c);
  s += '\x7f';
  s += "\xc3\xa9nd";  // é
  return s;
}

TEST(Json, QuotedStringWithControlCharactersAndQuotesRoundTrips) {
  const std::string s = nasty_string();
  const std::string text = quote(s);
  // Written as JSON requires: no raw control character inside the literal.
  for (char c : text) EXPECT_GE(static_cast<unsigned char>(c), 0x20u) << text;
  EXPECT_NE(text.find("\\u0001"), std::string::npos) << text;
  EXPECT_NE(text.find("\\\"quoted\\\""), std::string::npos) << text;
  EXPECT_EQ(parse(text, "test").get<std::string>(), s);
}

TEST(Json, ObjectRoundTripsKeysStringsAndNumbersInOrder) {
  const double third = 1.0 / 3.0;
  const double tiny = std::numeric_limits<double>::denorm_min();
  Object inner;
  inner.num("x", -0.1).integer("n", -7);
  Object o;
  o.str(nasty_string(), nasty_string())
      .num("third", third)
      .num("tiny", tiny)
      .num("nan", std::nan(""))
      .num("inf", std::numeric_limits<double>::infinity())
      .integer("big", std::numeric_limits<std::int64_t>::max())
      .boolean("yes", true)
      .raw("inner", inner.text())
      .raw("list", array({number(1.5), quote("two")}));
  const Value v = parse(o.text(), "test");
  ASSERT_TRUE(v.is_object());
  ASSERT_EQ(v.size(), 9u);
  EXPECT_EQ(v.begin().key(), nasty_string());  // insertion order kept
  EXPECT_EQ(v[nasty_string()].get<std::string>(), nasty_string());
  EXPECT_EQ(v["third"].get<double>(), third);  // 17 digits: the same double
  EXPECT_EQ(v["tiny"].get<double>(), tiny);
  EXPECT_TRUE(v["nan"].is_null());
  EXPECT_TRUE(v["inf"].is_null());
  EXPECT_EQ(v["big"].get<std::int64_t>(), std::numeric_limits<std::int64_t>::max());
  EXPECT_TRUE(v["yes"].get<bool>());
  EXPECT_EQ(v["inner"]["x"].get<double>(), -0.1);
  EXPECT_EQ(v["inner"]["n"].get<int>(), -7);
  EXPECT_EQ(v["list"][1].get<std::string>(), "two");
  EXPECT_EQ(number_or(v, "third", 0.0), third);
  EXPECT_TRUE(std::isnan(number_or(v, "nan", std::nan(""))));  // null: the fallback
  EXPECT_EQ(number_or(v, "missing", 4.0), 4.0);
  EXPECT_EQ(number_or(v, "list", 5.0), 5.0);  // not a number
}

TEST(Json, NonUtf8BytesAreReplacedNotFatal) {
  const std::string text = quote(std::string("ab\xff", 3));
  EXPECT_EQ(parse(text, "test").get<std::string>(), "ab\xef\xbf\xbd");  // U+FFFD
}

TEST(Json, SyntaxErrorNamesSourceAndLine) {
  try {
    parse("{\n  \"a\": 1,\n  \"b\": tru\n}\n", "run/summary.json");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("run/summary.json:3: not valid JSON"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(load_file("/nonexistent/summary.json"), ConfigError);
}

}  // namespace
}  // namespace kestrel::json
