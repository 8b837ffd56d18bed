// points.bin and depth.bin (models/run_log/run_log.hpp): the documented byte layout, and
// what a reader does with a killed run's cut last record or a damaged one.
#include "models/run_log/run_log.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "executive/base/error.hpp"

namespace kestrel::models {
namespace {

namespace fs = std::filesystem;

std::string point_record(std::int64_t t_ns, const std::vector<Eigen::Vector3f>& obstacles,
                         const std::vector<Eigen::Vector3f>& edges) {
  PointFrameHeader h;
  h.obstacle_count = static_cast<std::uint32_t>(obstacles.size());
  h.edge_count = static_cast<std::uint32_t>(edges.size());
  h.capture_ns = t_ns;
  h.frame_index = t_ns / 1000;
  h.obstacle_total = 3000;
  h.edge_total = 250;
  h.map_obstacle_total = 90000;
  h.keyframes = 42;
  std::array<unsigned char, kPointFrameHeaderBytes> bytes{};
  encode_point_frame_header(h, bytes);
  std::string out(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  for (const auto* list : {&obstacles, &edges})
    for (const auto& p : *list) out.append(reinterpret_cast<const char*>(p.data()), 12);
  return out;
}

fs::path write(const std::string& name, const std::string& bytes) {
  const fs::path path = fs::path(::testing::TempDir()) / name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

TEST(RunLog, PointRecordsFollowTheDocumentedLayout) {
  const std::string r = point_record(33'000'000, {{1, 2, 3}}, {{4, 5, 6}, {7, 8, 9}});
  ASSERT_EQ(r.size(), 48u + 3 * 12);
  EXPECT_EQ(r.substr(0, 4), "KPT1");
  std::uint32_t u = 0;
  std::int64_t t = 0;
  std::memcpy(&u, r.data() + 4, 4);
  EXPECT_EQ(u, 1u);  // obstacle points
  std::memcpy(&u, r.data() + 8, 4);
  EXPECT_EQ(u, 2u);  // edge points
  std::memcpy(&t, r.data() + 16, 8);
  EXPECT_EQ(t, 33'000'000);
  std::memcpy(&u, r.data() + 44, 4);
  EXPECT_EQ(u, 42u);  // keyframes
  float z = 0;
  std::memcpy(&z, r.data() + 48 + 12 + 8, 4);  // the first edge point's z
  EXPECT_EQ(z, 6.0f);
}

TEST(RunLog, ReadsEveryWholePointRecord) {
  const auto path = write("points_whole.bin",
                          point_record(1, {{1, 2, 3}}, {}) + point_record(2, {}, {{4, 5, 6}}));
  const auto file = read_point_frames(path.string());
  EXPECT_TRUE(file.notes.empty());
  ASSERT_EQ(file.records.size(), 2u);
  EXPECT_EQ(file.records[0].obstacle_points[0], Eigen::Vector3f(1, 2, 3));
  EXPECT_EQ(file.records[1].edge_points[0], Eigen::Vector3f(4, 5, 6));
  EXPECT_EQ(file.records[1].header.capture_ns, 2);
  EXPECT_EQ(file.records[1].header.map_obstacle_total, 90000u);
}

TEST(RunLog, ACutLastRecordIsLeftOutWithANoteSayingWhere) {
  const std::string two = point_record(1, {{1, 2, 3}}, {}) + point_record(2, {{4, 5, 6}}, {});
  for (const std::size_t cut : {two.size() - 1, std::size_t{60} + 10, std::size_t{60} + 47}) {
    const auto path = write("points_cut.bin", two.substr(0, cut));
    const auto file = read_point_frames(path.string());
    ASSERT_EQ(file.records.size(), 1u) << "cut at " << cut;
    ASSERT_EQ(file.notes.size(), 1u);
    const std::string need = cut - 60 < 48 ? "48" : "60";
    EXPECT_EQ(file.notes[0], path.string() + ": record 2 at byte 60 is cut (" +
                                 std::to_string(cut - 60) + " of " + need +
                                 " bytes; a killed run): the 1 records before it are used");
  }
}

TEST(RunLog, ADamagedRecordBeforeTheEndIsAnError) {
  std::string bytes = point_record(1, {{1, 2, 3}}, {}) + point_record(2, {}, {});
  bytes[60] = 'X';  // the second record's magic
  const auto path = write("points_bad.bin", bytes);
  try {
    read_point_frames(path.string());
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              path.string() + ": record 2 at byte 60: not a record (no 'KPT1' magic)");
  }
}

TEST(RunLog, DepthRecordsRoundTripAndACutOneIsNoted) {
  DepthFrameHeader h;
  h.width_px = 2;
  h.height_px = 1;
  h.stride_px = 2;
  h.capture_ns = 99;
  h.fx_px = 160;
  h.cy_px = 120.5;
  h.camera_position_m = {1, 2, 3};
  h.world_from_camera = Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5);
  std::array<unsigned char, kDepthFrameHeaderBytes> head{};
  encode_depth_frame_header(h, head);
  std::string r(reinterpret_cast<const char*>(head.data()), head.size());
  const std::uint16_t px[2] = {1234, 0};
  r.append(reinterpret_cast<const char*>(px), 4);
  const auto path = write("depth.bin", r + r.substr(0, 100));
  const auto file = read_depth_frames(path.string());
  ASSERT_EQ(file.records.size(), 1u);
  const auto& got = file.records[0];
  EXPECT_EQ(got.header.width_px, 2u);
  EXPECT_EQ(got.header.stride_px, 2u);
  EXPECT_EQ(got.header.capture_ns, 99);
  EXPECT_EQ(got.header.fx_px, 160);
  EXPECT_EQ(got.header.cy_px, 120.5);
  EXPECT_EQ(got.header.camera_position_m, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(got.header.world_from_camera.coeffs(), h.world_from_camera.coeffs());
  EXPECT_EQ(got.depth_mm, (std::vector<std::uint16_t>{1234, 0}));
  ASSERT_EQ(file.notes.size(), 1u);
  EXPECT_NE(file.notes[0].find("record 2 at byte 116 is cut (100 of 112 bytes"), std::string::npos)
      << file.notes[0];
}

}  // namespace
}  // namespace kestrel::models
