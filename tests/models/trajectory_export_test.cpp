// Export round trip: what format_trajectory writes, our reader reads back to the same
// samples (times exactly, values exactly, quaternions to rounding), and TUM output follows
// the TUM rules (comment header, 8 space-separated values, increasing seconds, w last).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iterator>
#include <sstream>
#include <vector>

#include "executive/base/error.hpp"
#include "models/trajectory/trajectory.hpp"
#include "models/trajectory/trajectory_export.hpp"

namespace km = kestrel::models;

namespace {

km::Trajectory awkward_track() {
  km::Trajectory t;
  t.path = "awkward";
  t.has_orientation = true;
  t.has_velocity = true;
  for (int i = 0; i < 50; ++i) {
    km::TrajectorySample s;
    s.t_ns = 1403715524123456789 + 3333333ll * i;  // epoch ns, not a round number of us
    s.position_m = {0.1 * i + 1e-13, -std::sqrt(2.0) * i, 1.0 / 3.0 + i};
    s.orientation =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.07 * i, Eigen::Vector3d(1, 2, 3).normalized()));
    s.velocity_mps = {std::exp(0.01 * i), -0.5, 1e-7 * i};
    t.samples.push_back(s);
  }
  return t;
}

void expect_same(const km::Trajectory& a, const km::Trajectory& b, bool velocity) {
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    const auto& x = a.samples[i];
    const auto& y = b.samples[i];
    EXPECT_EQ(x.t_ns, y.t_ns) << i;
    EXPECT_EQ(x.position_m, y.position_m) << i;
    EXPECT_LT((x.orientation.coeffs() - y.orientation.coeffs()).norm(), 1e-15) << i;
    if (velocity) {
      EXPECT_EQ(x.velocity_mps, y.velocity_mps) << i;
    }
  }
}

}  // namespace

TEST(TrajectoryExport, EveryFormatReadsBackToTheSameSamples) {
  const km::Trajectory t = awkward_track();
  for (auto format :
       {km::TrajectoryFormat::kTum, km::TrajectoryFormat::kEuroc, km::TrajectoryFormat::kKestrel}) {
    const std::string text = km::format_trajectory(t, format);
    const km::Trajectory back = km::parse_trajectory(text, "back", km::TrajectoryFormat::kAuto);
    EXPECT_EQ(back.format, format) << km::trajectory_format_name(format);
    expect_same(t, back, format != km::TrajectoryFormat::kTum);
    EXPECT_TRUE(back.notes.empty()) << back.notes.front();
  }
}

TEST(TrajectoryExport, TumFollowsTheTumRules) {
  const std::string text = km::format_trajectory(awkward_track(), km::TrajectoryFormat::kTum);
  std::istringstream lines(text);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "# timestamp tx ty tz qx qy qz qw");
  long double previous = -1;
  int rows = 0;
  while (std::getline(lines, line)) {
    std::istringstream fields(line);
    std::vector<std::string> f{std::istream_iterator<std::string>(fields), {}};
    ASSERT_EQ(f.size(), 8u) << line;
    EXPECT_EQ(line.find('\t'), std::string::npos);
    EXPECT_EQ(line.find(','), std::string::npos);
    const long double t = std::stold(f[0]);
    EXPECT_GT(t, previous);
    previous = t;
    const double qx = std::stod(f[4]), qy = std::stod(f[5]), qz = std::stod(f[6]),
                 qw = std::stod(f[7]);
    EXPECT_NEAR(qx * qx + qy * qy + qz * qz + qw * qw, 1.0, 1e-12);
    ++rows;
  }
  EXPECT_EQ(rows, 50);
  // The first row: seconds with all nine nanosecond digits, identity quaternion w last.
  const auto row =
      text.substr(text.find('\n') + 1, text.find('\n', text.find('\n') + 1) - text.find('\n') - 1);
  EXPECT_EQ(row.substr(0, 21), "1403715524.123456789 ");
  EXPECT_EQ(row.substr(row.size() - 8), " 0 0 0 1");
}

TEST(TrajectoryExport, RealUlogRoundTripsThroughTum) {
  const std::string log = std::string(KESTREL_DATA_DIR) + "/px4_ulog/sample_px4_events.ulg";
  if (!std::filesystem::exists(log)) GTEST_SKIP() << log << " not found";
  const km::Trajectory t = km::load_trajectory(log);
  const km::Trajectory back =
      km::parse_trajectory(km::format_trajectory(t, km::TrajectoryFormat::kTum), "back");
  expect_same(t, back, false);
}

TEST(TrajectoryExport, UnknownOutputFormatIsAnError) {
  EXPECT_THROW(km::format_trajectory(awkward_track(), km::TrajectoryFormat::kUlog),
               kestrel::ConfigError);
}
