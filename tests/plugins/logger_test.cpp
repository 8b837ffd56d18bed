// The logger writes the run folder from its ports while the run goes, off the real-time
// path, and reports the flown distance and forward-speed statistics.
#include "plugins/logger/logger.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "executive/testing.hpp"

namespace kestrel::logger {
namespace {

namespace fs = std::filesystem;
using testing::Feed;

std::vector<std::string> read_lines(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<double> split_numbers(const std::string& line) {
  std::vector<double> out;
  std::stringstream s(line);
  for (std::string cell; std::getline(s, cell, ',');)
    out.push_back(cell.empty() ? NAN : std::atof(cell.c_str()));
  return out;
}

std::string field(const std::string& line, int index) {
  std::stringstream s(line);
  std::string cell;
  for (int i = 0; i <= index; ++i) std::getline(s, cell, ',');
  return cell;
}

std::string report_value(const Report& r, const std::string& key) {
  for (const auto& [k, v] : r.fields())
    if (k == key) return v;
  return "<missing>";
}

struct Rig {
  fs::path dir;
  PluginContext ctx;
  Logger logger;
  Feed<msg::VehicleState> state;
  Feed<msg::AccelerationCommand> command;
  Feed<msg::MpcStatus> status;
  Feed<msg::PredictedHorizon> horizon;

  explicit Rig(const std::string& name, const std::string& params_yaml = "{}",
               bool write_files = true)
      : dir(fs::path(::testing::TempDir()) / ("kestrel_logger_" + name)),
        ctx("logger", Params::from_text(params_yaml, "test.yaml", "logger"), 20'000'000,
            write_files ? dir.string() : std::string()) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    logger.configure(ctx);
    ctx.find_input<msg::VehicleState>("true_state")->bind(&state);
    ctx.find_input<msg::AccelerationCommand>("command")->bind(&command);
    ctx.find_input<msg::MpcStatus>("status")->bind(&status);
    ctx.find_input<msg::PredictedHorizon>("horizon")->bind(&horizon);
  }
};

// A straight flight along +x at constant speed, sampled at 500 Hz.
msg::VehicleState straight_sample(int i, double speed_mps) {
  msg::VehicleState s;
  s.t_ns = static_cast<Nanoseconds>(i) * 2'000'000;
  s.position_m = Eigen::Vector3d(speed_mps * to_seconds(s.t_ns), 1.0, 2.0);
  s.velocity_mps = Eigen::Vector3d(speed_mps, 0, 0);
  return s;
}

TEST(Logger, WritesEveryTrueStateWithTheDocumentedHeader) {
  Rig rig("trajectory");
  const int n = 1000;  // 2 s at 500 Hz, fed 10 per 50 Hz job like the flight schedule
  for (int i = 0; i < n; ++i) {
    rig.state.push(straight_sample(i, 4.0));
    if (i % 10 == 9) rig.logger.step(testing::step_at(i * 2'000'000, 20'000'000));
  }
  rig.logger.stop();
  const auto lines = read_lines(rig.dir / "trajectory.csv");
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(n) + 1);
  EXPECT_EQ(lines[0], "t_s,px,py,pz,qw,qx,qy,qz,vx,vy,vz,ax,ay,az");
  const auto last = split_numbers(lines.back());
  ASSERT_EQ(last.size(), 14u);
  EXPECT_NEAR(last[0], (n - 1) * 0.002, 1e-9);
  EXPECT_NEAR(last[1], 4.0 * (n - 1) * 0.002, 1e-6);
  EXPECT_DOUBLE_EQ(last[2], 1.0);
  EXPECT_DOUBLE_EQ(last[4], 1.0);    // identity quaternion, w first
  EXPECT_DOUBLE_EQ(last[13], 9.81);  // hover specific thrust
}

TEST(Logger, ReportsDistanceAndForwardSpeedStatistics) {
  // forward = +x; the vehicle alternates between 3 and 5 m/s forward with a constant
  // 1 m/s sideways drift: forward mean 4, sample std 1 (independent closed forms).
  Rig rig("stats", "{forward_direction: [2.0, 0.0, 0.0]}", false);
  Eigen::Vector3d p(0, 0, 1);
  double expected_distance = 0.0;
  double max_speed = 0.0;
  const int n = 200;
  for (int i = 0; i < n; ++i) {
    msg::VehicleState s;
    s.t_ns = i * 2'000'000;
    s.velocity_mps = Eigen::Vector3d(i % 2 == 0 ? 3.0 : 5.0, 1.0, 0.0);
    if (i > 0) {
      const Eigen::Vector3d step = s.velocity_mps * 0.002;
      expected_distance += step.norm();
      p += step;
    }
    s.position_m = p;
    max_speed = std::max(max_speed, s.velocity_mps.norm());
    rig.state.push(s);
  }
  rig.logger.step(testing::step_at(0));
  rig.logger.stop();
  const auto& st = rig.logger.stats();
  EXPECT_EQ(st.samples, n);
  EXPECT_NEAR(st.distance_m, expected_distance, 1e-9);
  EXPECT_NEAR(st.forward_mean_mps, 4.0, 1e-12);
  EXPECT_NEAR(st.forward_std_mps(), std::sqrt(n / (n - 1.0)), 1e-9);
  EXPECT_NEAR(st.max_speed_mps, std::sqrt(26.0), 1e-12);
  Report report;
  rig.logger.report(report);
  EXPECT_EQ(report_value(report, "samples"), "200");
  EXPECT_NE(report_value(report, "distance_m"), "<missing>");
  EXPECT_EQ(report_value(report, "dropped_trajectory"), "0");
}

TEST(Logger, FilesAreReadableWhileTheRunGoes) {
  // What a killed run leaves behind: rows reach the file (whole lines) before stop().
  Rig rig("live", "{writer_period_ms: 2}");
  for (int i = 0; i < 50; ++i) rig.state.push(straight_sample(i, 2.0));
  rig.logger.step(testing::step_at(0));
  std::vector<std::string> lines;
  for (int attempt = 0; attempt < 2000 && lines.size() < 51; ++attempt) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    lines = read_lines(rig.dir / "trajectory.csv");
  }
  ASSERT_EQ(lines.size(), 51u) << "rows must be flushed by the writer, not only at stop()";
  std::ifstream raw(rig.dir / "trajectory.csv", std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(raw)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text.back(), '\n') << "only whole lines are flushed";
  rig.logger.stop();
}

TEST(Logger, JoinsCommandsWithTheStatusOfTheSameTime) {
  Rig rig("commands");
  for (int k = 0; k < 5; ++k) {
    msg::AccelerationCommand c;
    c.t_ns = k * 33'333'333;
    c.accel_mps2 = Eigen::Vector3d(1.0 * k, -0.5, 9.81);
    c.yaw_rad = 0.25;
    c.source = k == 3 ? msg::CommandSource::kBrake : msg::CommandSource::kMpc;
    msg::MpcStatus s;
    s.t_ns = c.t_ns;
    s.iterations = 7 + k;
    s.rounds = 2;
    s.solve_ns = 12'500'000;
    s.predicted_clearance_m = 0.75;
    s.fallback = k == 3 ? msg::MpcFallback::kStillColliding : msg::MpcFallback::kNone;
    if (k == 4) {
      rig.command.push(c);  // the status of this command arrives one job later
      rig.logger.step(testing::step_at(c.t_ns));
      rig.status.push(s);
    } else {
      rig.status.push(s);
      rig.command.push(c);
    }
    rig.logger.step(testing::step_at(c.t_ns));
  }
  rig.logger.stop();
  const auto lines = read_lines(rig.dir / "commands.csv");
  ASSERT_EQ(lines.size(), 6u);
  EXPECT_EQ(lines[0], kCommandsHeader);
  EXPECT_EQ(field(lines[4], 5), "brake");
  EXPECT_EQ(field(lines[4], 10), "still_colliding");
  EXPECT_EQ(field(lines[5], 6), "11") << lines[5];
  EXPECT_EQ(field(lines[2], 8), "12.500000");
  EXPECT_EQ(field(lines[2], 10), "none");
  Report report;
  rig.logger.report(report);
  EXPECT_EQ(report_value(report, "fallbacks"), "{\"still_colliding\": 1}");
  EXPECT_EQ(report_value(report, "fallback_count"), "1");
  EXPECT_EQ(report_value(report, "solve_ms_median"), "12.5");
}

TEST(Logger, WritesEveryNthHorizonOneRowPerStep) {
  Rig rig("horizons", "{horizon_every_n: 3}");
  for (int k = 0; k < 7; ++k) {
    msg::PredictedHorizon h;
    h.t_ns = k * 33'333'333;
    h.steps = 4;
    h.position_m.fill(Eigen::Vector3d::Zero());
    h.velocity_mps.fill(Eigen::Vector3d::Zero());
    for (int i = 0; i <= h.steps; ++i)
      h.position_m[static_cast<std::size_t>(i)] = Eigen::Vector3d(k, i, 1);
    rig.horizon.push(h);
    rig.logger.step(testing::step_at(h.t_ns));
  }
  rig.logger.stop();
  const auto lines = read_lines(rig.dir / "horizons.csv");
  ASSERT_EQ(lines.size(), 1u + 3u * 5u);  // horizons 0, 3, 6; steps 0..4 each
  EXPECT_EQ(lines[0], kHorizonsHeader);
  EXPECT_EQ(split_numbers(lines[6])[2], 3.0);  // second kept horizon is k = 3
  EXPECT_EQ(split_numbers(lines[7])[1], 1.0);
}

TEST(Logger, CountsRecordsItHadToDrop) {
  // A 2-record ring and a writer that passes rarely: most of a burst is dropped, and
  // every record is either written or counted.
  Rig rig("drops", "{trajectory_ring_capacity: 2, writer_period_ms: 60000}");
  for (int i = 0; i < 100; ++i) rig.state.push(straight_sample(i, 1.0));
  rig.logger.step(testing::step_at(0));
  rig.logger.stop();
  Report report;
  rig.logger.report(report);
  const int rows = std::stoi(report_value(report, "rows_trajectory"));
  const int dropped = std::stoi(report_value(report, "dropped_trajectory"));
  EXPECT_GT(dropped, 0);
  EXPECT_EQ(rows + dropped, 100);
  EXPECT_EQ(read_lines(rig.dir / "trajectory.csv").size(), static_cast<std::size_t>(rows) + 1);
}

TEST(Logger, RejectsBadParametersNamingTheKey) {
  PluginContext ctx("logger", Params::from_text("{horizon_every_n: 0}", "flight.yaml", "logger"),
                    20'000'000);
  Logger logger;
  try {
    logger.configure(ctx);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("horizon_every_n"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace kestrel::logger
