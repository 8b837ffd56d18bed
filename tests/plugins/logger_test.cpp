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
#include "models/obstacle_map/obstacle_map.hpp"
#include "models/run_log/run_log.hpp"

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
  Feed<msg::ObstacleSnapshot> obstacles;
  Feed<msg::DepthFrame> depth;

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
    ctx.find_input<msg::ObstacleSnapshot>("obstacles")->bind(&obstacles);
    ctx.find_input<msg::DepthFrame>("depth")->bind(&depth);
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

// Distinct, exactly representable points: obstacle i at (i, -i, 0.5 i), edge j at (j, j, 100).
msg::ObstacleSnapshot map_snapshot(Pool<models::ObstacleMap>& pool, int obstacles, int edges,
                                   Nanoseconds capture_ns) {
  std::vector<Eigen::Vector3d> o, e;
  for (int i = 0; i < obstacles; ++i) o.emplace_back(i, -i, 0.5 * i);
  for (int j = 0; j < edges; ++j) e.emplace_back(j, j, 100);
  auto slot = pool.acquire();
  slot.value->build_from_points(o, e, obstacles == 0);
  return msg::ObstacleSnapshot{capture_ns, std::move(slot.handle)};
}

TEST(Logger, WritesEachMapsPointsDecimatedToTheirBounds) {
  // Every 2nd map; at most 100 obstacle points (of 2000: every 20th) and 1000 edge points
  // (all 700 kept); an empty, blind map is a record with no points.
  Rig rig("points", "{points_every_n: 2, points_max_obstacle: 100, points_max_edge: 1000}");
  Pool<models::ObstacleMap> pool(4);
  const int obstacles[] = {2000, 50, 0, 7, 0};  // sizes change: no record keeps old points
  for (int k = 0; k < 5; ++k) {
    rig.obstacles.push(map_snapshot(pool, obstacles[k], k == 0 ? 700 : 3, 1'000'000 * (k + 1)));
    rig.logger.step(testing::step_at(k * 33'333'333));
  }
  rig.logger.stop();
  const auto file = models::read_point_frames((rig.dir / "points.bin").string());
  EXPECT_TRUE(file.notes.empty());
  ASSERT_EQ(file.records.size(), 3u);  // maps 0, 2, 4
  const auto& first = file.records[0];
  EXPECT_EQ(first.header.capture_ns, 1'000'000);
  EXPECT_EQ(first.header.obstacle_total, 2000u);
  EXPECT_EQ(first.header.edge_total, 700u);
  EXPECT_FALSE(first.header.blind);
  ASSERT_EQ(first.obstacle_points.size(), 100u);
  for (int k = 0; k < 100; ++k) {
    const float i = 20.0f * k;
    EXPECT_EQ(first.obstacle_points[static_cast<std::size_t>(k)], Eigen::Vector3f(i, -i, 0.5f * i))
        << "point " << k;
  }
  ASSERT_EQ(first.edge_points.size(), 700u);
  EXPECT_EQ(first.edge_points[699], Eigen::Vector3f(699, 699, 100));
  EXPECT_EQ(file.records[1].header.capture_ns, 3'000'000);
  EXPECT_EQ(file.records[1].obstacle_points.size(), 0u);
  EXPECT_TRUE(file.records[1].header.blind);
  EXPECT_EQ(file.records[1].edge_points.size(), 3u);
  EXPECT_EQ(file.records[2].header.obstacle_total, 0u);
  Report report;
  rig.logger.report(report);
  EXPECT_EQ(report_value(report, "point_frames"), "3");
  EXPECT_EQ(report_value(report, "dropped_point_frames"), "0");
}

TEST(Logger, PointFramesBeyondTheFreeSlotsAreDroppedAndCounted) {
  // Two slots and a writer that passes rarely: of 6 maps, the ones without a slot are
  // counted, and every map is either written or counted.
  Rig rig("point_drops", "{points_ring_frames: 2, writer_period_ms: 60000}");
  Pool<models::ObstacleMap> pool(2);
  for (int k = 0; k < 6; ++k) {
    rig.obstacles.push(map_snapshot(pool, 10, 1, k));
    rig.logger.step(testing::step_at(k));
  }
  rig.logger.stop();
  Report report;
  rig.logger.report(report);
  const int written = std::stoi(report_value(report, "point_frames"));
  const int dropped = std::stoi(report_value(report, "dropped_point_frames"));
  EXPECT_GT(dropped, 0);
  EXPECT_EQ(written + dropped, 6);
  EXPECT_EQ(models::read_point_frames((rig.dir / "points.bin").string()).records.size(),
            static_cast<std::size_t>(written));
}

TEST(Logger, NoPointsFileWithoutMapsOrWhenTurnedOff) {
  Rig quiet("no_maps");
  quiet.logger.step(testing::step_at(0));
  quiet.logger.stop();
  EXPECT_FALSE(fs::exists(quiet.dir / "points.bin"));
  EXPECT_FALSE(fs::exists(quiet.dir / "depth.bin"));
  Rig off("points_off", "{points_every_n: 0}");
  Pool<models::ObstacleMap> pool(1);
  off.obstacles.push(map_snapshot(pool, 10, 1, 0));
  off.logger.step(testing::step_at(0));
  off.logger.stop();
  EXPECT_FALSE(fs::exists(off.dir / "points.bin"));
}

TEST(Logger, WritesEveryNthDepthImageDecimatedInMillimetres) {
  // A 5 x 3 float image, stride 2 -> 3 x 2 (columns 0, 2, 4 of rows 0, 2), every 2nd frame.
  Rig rig("depth", "{depth_every_n: 2, depth_stride_px: 2, depth_max_pixels: 6}");
  Pool<msg::DepthImage> pool(2, [](msg::DepthImage& im) { im.bytes.resize(5 * 3 * 4); });
  const float inf = std::numeric_limits<float>::infinity();
  const float values[3][5] = {{1.2344f, 9, 0.0016f, 9, 70.0f},  //
                              {9, 9, 9, 9, 9},
                              {NAN, 9, 0.0f, 9, inf}};
  msg::DepthFrame frame;
  frame.capture_ns = 5'000'000;
  frame.intrinsics = {5, 3, 100.0, 90.0, 2.0, 1.0};
  frame.position_m = {1, 2, 3};
  frame.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  frame.mount.rotation_body_from_camera << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  frame.mount.translation_body_from_camera_m = {0.5, 0, 0};
  for (int k = 0; k < 3; ++k) {
    auto slot = pool.acquire();
    ASSERT_TRUE(slot);
    slot.value->width = 5;
    slot.value->height = 3;
    slot.value->encoding = msg::DepthEncoding::kF32;
    for (int v = 0; v < 3; ++v)
      for (int u = 0; u < 5; ++u) slot.value->f32()[v * 5 + u] = values[v][u] + (k == 2 ? 1 : 0);
    frame.image = std::move(slot.handle);
    frame.capture_ns = 5'000'000 + k;
    rig.depth.push(frame);
    frame.image.reset();
    rig.logger.step(testing::step_at(k));
  }
  rig.logger.stop();
  const auto file = models::read_depth_frames((rig.dir / "depth.bin").string());
  ASSERT_EQ(file.records.size(), 2u);  // frames 0 and 2
  const auto& h = file.records[0].header;
  EXPECT_EQ(h.width_px, 3u);
  EXPECT_EQ(h.height_px, 2u);
  EXPECT_EQ(h.stride_px, 2u);
  EXPECT_EQ(h.capture_ns, 5'000'000);
  EXPECT_DOUBLE_EQ(h.fx_px, 50.0);
  EXPECT_DOUBLE_EQ(h.fy_px, 45.0);
  EXPECT_DOUBLE_EQ(h.cx_px, 1.0);
  EXPECT_DOUBLE_EQ(h.cy_px, 0.5);
  // The camera 0.5 m ahead of the body, which faces +y: at (1, 2.5, 3); its optical axis
  // (camera z) along body x, i.e. world +y.
  EXPECT_NEAR((h.camera_position_m - Eigen::Vector3d(1, 2.5, 3)).norm(), 0, 1e-12);
  EXPECT_NEAR((h.world_from_camera * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitY()).norm(), 0,
              1e-12);
  // 1.2344 m -> 1234 mm; 1.6 mm -> 2 (rounded); 70 m does not fit 16 bits, NaN, 0 and inf
  // are no return: 0.
  const std::vector<std::uint16_t> want0 = {1234, 2, 0, 0, 0, 0};
  EXPECT_EQ(file.records[0].depth_mm, want0);
  const std::vector<std::uint16_t> want2 = {2234, 1002, 0, 0, 1000, 0};
  EXPECT_EQ(file.records[1].depth_mm, want2);
  EXPECT_EQ(file.records[1].header.capture_ns, 5'000'002);
}

TEST(Logger, DepthImagesLargerThanTheirSlotAreSkippedAndCounted) {
  Rig rig("depth_large", "{depth_every_n: 1, depth_stride_px: 1, depth_max_pixels: 4}");
  Pool<msg::DepthImage> pool(1, [](msg::DepthImage& im) { im.bytes.resize(3 * 2 * 2); });
  auto slot = pool.acquire();
  slot.value->width = 3;
  slot.value->height = 2;
  slot.value->encoding = msg::DepthEncoding::kU16;
  slot.value->scale_m = 1.0 / 5000;  // TUM's
  for (int i = 0; i < 6; ++i) slot.value->u16()[i] = 5000;
  msg::DepthFrame frame;
  frame.image = std::move(slot.handle);
  rig.depth.push(frame);
  rig.logger.step(testing::step_at(0));
  rig.logger.stop();
  Report report;
  rig.logger.report(report);
  EXPECT_EQ(report_value(report, "depth_frames_too_large"), "1");
  EXPECT_EQ(report_value(report, "depth_frames"), "0");
  EXPECT_FALSE(fs::exists(rig.dir / "depth.bin"));
}

TEST(Logger, SixteenBitDepthIsScaledToMillimetres) {
  Rig rig("depth_u16", "{depth_every_n: 1, depth_stride_px: 1}");
  Pool<msg::DepthImage> pool(1, [](msg::DepthImage& im) { im.bytes.resize(4 * 2); });
  auto slot = pool.acquire();
  slot.value->width = 4;
  slot.value->height = 1;
  slot.value->encoding = msg::DepthEncoding::kU16;
  slot.value->scale_m = 1.0 / 5000;  // TUM's: 5000 = 1 m
  const std::uint16_t raw[4] = {5000, 7, 0, 65535};
  for (int i = 0; i < 4; ++i) slot.value->u16()[i] = raw[i];
  msg::DepthFrame frame;
  frame.image = std::move(slot.handle);
  rig.depth.push(frame);
  rig.logger.step(testing::step_at(0));
  rig.logger.stop();
  const auto file = models::read_depth_frames((rig.dir / "depth.bin").string());
  ASSERT_EQ(file.records.size(), 1u);
  // 7 / 5000 m = 1.4 mm -> 1; 0 and 65535 are invalid by the image's convention.
  EXPECT_EQ(file.records[0].depth_mm, (std::vector<std::uint16_t>{1000, 1, 0, 0}));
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
