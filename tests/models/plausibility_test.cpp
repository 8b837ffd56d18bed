// Sanity before any verdict: a trajectory read with the wrong units or columns is refused.
#include <gtest/gtest.h>

#include <string>

#include "executive/base/error.hpp"
#include "models/trajectory/plausibility.hpp"
#include "models/trajectory/trajectory.hpp"

namespace km = kestrel::models;

namespace {

// Samples every `dt_ns`, moving along x at `speed_mps`.
km::Trajectory track(int samples, std::int64_t dt_ns, double speed_mps,
                     km::TrajectoryFormat format = km::TrajectoryFormat::kTum) {
  km::Trajectory t;
  t.path = "track.txt";
  t.format = format;
  for (int i = 0; i < samples; ++i) {
    km::TrajectorySample s;
    s.t_ns = 1'000'000'000 + i * dt_ns;
    s.position_m.x() = speed_mps * 1e-9 * static_cast<double>(i * dt_ns);
    t.samples.push_back(s);
  }
  return t;
}

std::string refusal(const km::Trajectory& t, const km::PlausibilityLimits& limits) {
  try {
    km::check_plausible_flight(t, limits);
  } catch (const kestrel::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Plausibility, DefaultsComeFromTheYamlFile) {
  const km::PlausibilityLimits limits = km::plausibility_limits();
  EXPECT_EQ(limits.max_speed_mps, 100.0);
  EXPECT_EQ(limits.max_sample_rate_hz, 5000.0);
  EXPECT_EQ(limits.min_sample_rate_hz, 0.01);
  EXPECT_EQ(limits.max_duration_s, 86400.0);
  EXPECT_EQ(km::plausibility_limits("max_speed_mps: 30").max_speed_mps, 30.0);
  EXPECT_THROW(km::plausibility_limits("max_sped_mps: 30"), kestrel::ConfigError);
}

TEST(Plausibility, AFlightPasses) {
  EXPECT_EQ(refusal(track(200, 10'000'000, 15.0), km::plausibility_limits()), "");
  EXPECT_EQ(refusal(track(1, 10'000'000, 15.0), km::plausibility_limits()), "");
}

TEST(Plausibility, ImpliedSpeedAboveTheBoundIsRefusedNamingTheSample) {
  km::Trajectory t = track(50, 10'000'000, 5.0);
  t.samples[20].position_m.x() += 2.0;  // 2 m in 10 ms: 200 m/s
  const std::string why = refusal(t, km::plausibility_limits());
  EXPECT_NE(why.find("track.txt: not a plausible flight"), std::string::npos) << why;
  EXPECT_NE(why.find("sample 21 (file clock 1.2000 s): implied speed 205 m/s"), std::string::npos)
      << why;
  EXPECT_NE(why.find("exceeds max_speed_mps 100"), std::string::npos) << why;
  km::PlausibilityLimits generous = km::plausibility_limits();
  generous.max_speed_mps = 300.0;
  EXPECT_EQ(refusal(t, generous), "");
}

TEST(Plausibility, MicrosecondsReadAsEurocNanosecondsAreRefusedWithTheHint) {
  // A 100 Hz PX4 log: 10 000 us between samples, read as 10 000 ns.
  const std::string why =
      refusal(track(600, 10'000, 1e-5, km::TrajectoryFormat::kEuroc), km::plausibility_limits());
  EXPECT_NE(why.find("median sample rate 100000 Hz exceeds max_sample_rate_hz 5000"),
            std::string::npos)
      << why;
  EXPECT_NE(why.find("headerless PX4 CSV"), std::string::npos) << why;
}

TEST(Plausibility, DurationAndSlowRatesThatCannotBeAFlight) {
  // Two samples 2 days apart.
  EXPECT_NE(refusal(track(2, 172'800'000'000'000, 0.0), km::plausibility_limits())
                .find("duration 172800 s exceeds max_duration_s 86400"),
            std::string::npos);
  // One sample every 1000 s.
  EXPECT_NE(refusal(track(5, 1'000'000'000'000, 0.0), km::plausibility_limits())
                .find("is below min_sample_rate_hz 0.01"),
            std::string::npos);
}
