// Shown times: four decimals, rounded half away from zero on the integer nanoseconds.
#include "executive/base/time_format.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <random>

namespace kestrel {
namespace {

TEST(TimeFormat, FourDecimalsRoundedHalfAwayFromZero) {
  EXPECT_EQ(shown_seconds(0), "0.0000");
  EXPECT_EQ(shown_seconds(1'572'700'000), "1.5727");
  EXPECT_EQ(shown_seconds(1'572'749'999), "1.5727");
  EXPECT_EQ(shown_seconds(1'572'750'000), "1.5728");  // half: away from zero
  EXPECT_EQ(shown_seconds(-1'572'750'000), "-1.5728");
  EXPECT_EQ(shown_seconds(-49'999), "0.0000");  // no "-0.0000"
  EXPECT_EQ(shown_seconds(-50'000), "-0.0001");
  EXPECT_EQ(shown_seconds(999'950'000), "1.0000");  // carries into the seconds
  EXPECT_EQ(shown_seconds(1'403'715'524'907'143'168), "1403715524.9071");  // EuRoC epoch ns
}

TEST(TimeFormat, ExtremesFitTheBuffer) {
  EXPECT_EQ(shown_seconds(std::numeric_limits<Nanoseconds>::max()), "9223372036.8548");
  EXPECT_EQ(shown_seconds(std::numeric_limits<Nanoseconds>::min()), "-9223372036.8548");
  char small[5];
  EXPECT_STREQ(format_shown_seconds(1'572'700'000, small, sizeof small), "1.57");
}

TEST(TimeFormat, EventTimeShowsBothClocksTheSameWay) {
  EXPECT_EQ(event_time(1'572'700'000, 1'574'700'000), "t = 1.5727 s (file clock 1.5747 s)");
}

// An independent rounding: printf of the exact decimal value (long double holds every
// int64 / 1e9 of these magnitudes to well below the half-unit).
TEST(TimeFormat, AgreesWithDecimalRoundingAwayFromHalves) {
  std::mt19937_64 random(17);
  std::uniform_int_distribution<Nanoseconds> any(-1'000'000'000'000, 1'000'000'000'000);
  for (int i = 0; i < 20000; ++i) {
    const Nanoseconds t = any(random);
    if (std::llabs(t) % 100'000 == 50'000) continue;  // printf rounds halves to even
    char expect[64];
    std::snprintf(expect, sizeof expect, "%.4Lf", static_cast<long double>(t) / 1e9L);
    std::string want = expect;
    if (want == "-0.0000") want = "0.0000";
    ASSERT_EQ(shown_seconds(t), want) << t;
  }
}

}  // namespace
}  // namespace kestrel
