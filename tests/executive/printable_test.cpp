// Messages never carry raw bytes: control bytes, DEL, C1 controls and broken UTF-8 escaped.
#include "executive/base/printable.hpp"

#include <gtest/gtest.h>

#include <string>

namespace kestrel {
namespace {

TEST(Printable, KeepsTextNewlinesTabsAndUtf8) {
  EXPECT_EQ(printable("plain text 1.5 m"), "plain text 1.5 m");
  EXPECT_EQ(printable("two\nlines\tand a tab"), "two\nlines\tand a tab");
  EXPECT_EQ(printable("Zürich 20 °C ✓ 🚁"), "Zürich 20 °C ✓ 🚁");
}

TEST(Printable, EscapesControlBytesAndBrokenUtf8) {
  EXPECT_EQ(printable("\x1b[31mred"), "\\x1b[31mred");
  EXPECT_EQ(printable(std::string("a\0b", 3)), "a\\x00b");
  EXPECT_EQ(printable("\x7f\r"), "\\x7f\\x0d");
  EXPECT_EQ(printable("\xc2\x9b"), "\\xc2\\x9b");           // C1 CSI
  EXPECT_EQ(printable("\xc3"), "\\xc3");                    // cut short
  EXPECT_EQ(printable("\xc0\xaf"), "\\xc0\\xaf");           // overlong '/'
  EXPECT_EQ(printable("\xed\xa0\x80"), "\\xed\\xa0\\x80");  // a surrogate
  EXPECT_EQ(printable("\x89PNG"), "\\x89PNG");
}

TEST(Printable, OutputIsAlwaysPrintable) {
  std::string every;
  for (int c = 0; c < 256; ++c) every += static_cast<char>(c);
  for (const char c : printable(every)) {
    const auto u = static_cast<unsigned char>(c);
    EXPECT_TRUE((u >= 0x20 && u < 0x7f) || u == '\n' || u == '\t') << int(u);
  }
}

}  // namespace
}  // namespace kestrel
