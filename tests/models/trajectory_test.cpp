// Trajectory readers: our trajectory.csv, TUM and EuRoC; detection; every rejected row
// names its line and reason; the real published flights parse, and the two V1_02 files
// (TUM text and native EuRoC CSV) hold the same trajectory.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "executive/base/error.hpp"
#include "models/trajectory/trajectory.hpp"

namespace km = kestrel::models;
using km::TrajectoryFormat;

namespace {

// The ConfigError message of parsing `text`, or "" when it parses.
std::string error_of(const std::string& text, TrajectoryFormat format = TrajectoryFormat::kAuto) {
  try {
    km::parse_trajectory(text, "t.txt", format);
  } catch (const kestrel::ConfigError& e) {
    return e.what();
  }
  return "";
}

const std::string kData = KESTREL_DATA_DIR;

bool have(const std::string& path) { return std::filesystem::exists(path); }

}  // namespace

TEST(TrajectoryKestrel, ColumnsAreFoundByNameInAnyOrder) {
  const std::string text =
      "px,t_s,py,pz,extra,qw,qx,qy,qz,vx,vy,vz\n"
      "1,0.000,2,3,9,1,0,0,0,0.5,0,0\n"
      "1.5,0.002,2,3,9,0,0,0,2,0.5,0,0\n";
  const auto t = km::parse_trajectory(text, "trajectory.csv");
  EXPECT_EQ(t.format, TrajectoryFormat::kKestrel);
  ASSERT_EQ(t.samples.size(), 2u);
  EXPECT_EQ(t.samples[1].t_ns, 2'000'000);
  EXPECT_DOUBLE_EQ(t.samples[1].position_m.x(), 1.5);
  EXPECT_TRUE(t.has_orientation);
  EXPECT_TRUE(t.has_velocity);
  EXPECT_DOUBLE_EQ(t.samples[1].orientation.z(), 1.0);  // normalised from (0, 0, 0, 2)
  EXPECT_DOUBLE_EQ(t.samples[0].velocity_mps.x(), 0.5);
  EXPECT_DOUBLE_EQ(t.path_length_m(), 0.5);
}

TEST(TrajectoryKestrel, TheLoggersFullHeaderParses) {
  const std::string text =
      "t_s,px,py,pz,qw,qx,qy,qz,vx,vy,vz,ax,ay,az\n"
      "0.002,0,0,1,1,0,0,0,0,0,0,0,0,9.81\n"
      "0.004,0.01,0,1,1,0,0,0,5,0,0,0,0,9.81\n";
  const auto t = km::parse_trajectory(text, "trajectory.csv");
  EXPECT_EQ(t.format, TrajectoryFormat::kKestrel);
  EXPECT_NEAR(t.duration_s(), 0.002, 1e-15);
}

TEST(TrajectoryKestrel, MissingPositionColumnIsAnError) {
  EXPECT_NE(error_of("t_s,px,py\n0,1,2\n").find("t.txt:1: header has no 'pz' column"),
            std::string::npos);
}

TEST(TrajectoryTum, CommentsTabsAndExtraColumns) {
  const std::string text =
      "# timestamp tx ty tz qx qy qz qw\n"
      "\n"
      "1.0\t0 0 1  0 0 0 1\n"
      "# a comment in the middle\n"
      "1.5 1 0 1 0 0 0 1 0.1 0.2\n"
      "2.0 2 0 1 0 0 0.7071067811865476 0.7071067811865476 7\n";
  const auto t = km::parse_trajectory(text, "t.txt");
  EXPECT_EQ(t.format, TrajectoryFormat::kTum);
  ASSERT_EQ(t.samples.size(), 3u);
  EXPECT_EQ(t.samples[0].t_ns, 1'000'000'000);
  EXPECT_NEAR(t.samples[2].orientation.w(), std::sqrt(0.5), 1e-15);  // qw is LAST in TUM
  EXPECT_NEAR(t.samples[2].orientation.z(), std::sqrt(0.5), 1e-15);
  EXPECT_FALSE(t.has_velocity);
  ASSERT_EQ(t.notes.size(), 1u);
  EXPECT_NE(t.notes[0].find("2 rows have up to 2 columns after qw (first at line 5); ignored"),
            std::string::npos)
      << t.notes[0];
}

TEST(TrajectoryEuroc, NanosecondsAndQuaternionWFirst) {
  const std::string text =
      "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
      "q_RS_z []\n"
      "1403715524907143168,0.5,2.0,0.9,0.0,1.0,0.0,0.0\n"
      "1403715524912143104,0.6,2.0,0.9,1.0,0.0,0.0,0.0\n";
  const auto t = km::parse_trajectory(text, "gt.csv");
  EXPECT_EQ(t.format, TrajectoryFormat::kEuroc);
  ASSERT_EQ(t.samples.size(), 2u);
  EXPECT_EQ(t.samples[0].t_ns, 1403715524907143168);  // exact, no floating point
  EXPECT_DOUBLE_EQ(t.samples[0].orientation.x(), 1.0);
  EXPECT_DOUBLE_EQ(t.samples[1].orientation.w(), 1.0);
}

// ---- errors: line and reason -------------------------------------------------------------

TEST(TrajectoryErrors, MalformedRowNamesItsLine) {
  const std::string text = "# tum\n0 0 0 0 0 0 0 1\n1 0 0 abc 0 0 0 1\n";
  EXPECT_EQ(error_of(text), "t.txt:3: column 4 (tz): not a number (got 'abc')");
  EXPECT_EQ(error_of("0 0 0 0 0 0 0 1\n1 0 0 0 0 0 1\n"),
            "t.txt:2: expected 8 values 'timestamp tx ty tz qx qy qz qw', got 7");
  EXPECT_EQ(error_of("t_s,px,py,pz\n0,0,0,0\n0.1,0,0\n"),
            "t.txt:3: expected 4 comma-separated values as in the header (line 1), got 3");
  EXPECT_EQ(error_of("1000,0,0,0,1,0,0,0\n2000,0,0,0,1,0,0\n"),
            "t.txt:2: expected at least 8 comma-separated values 'timestamp_ns, px, py, pz, qw, "
            "qx, qy, qz', got 7");
}

TEST(TrajectoryErrors, NanAndInfinityAreRejected) {
  EXPECT_EQ(error_of("0 0 0 0 0 0 0 1\n1 nan 0 0 0 0 0 1\n"),
            "t.txt:2: column 2 (tx): must be a finite number (got 'nan')");
  EXPECT_EQ(error_of("t_s,px,py,pz\n0,0,0,inf\n"),
            "t.txt:2: column pz: must be a finite number (got 'inf')");
  EXPECT_EQ(error_of("t_s,px,py,pz\nnan,0,0,0\n"),
            "t.txt:2: column t_s: time must be finite and below 9e9 s (got 'nan')");
}

TEST(TrajectoryErrors, TimeMustIncrease) {
  EXPECT_EQ(error_of("0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n"),
            "t.txt:3: time 1 s does not increase (line 2 has 1 s)");
  EXPECT_NE(error_of("t_s,px,py,pz\n0.5,0,0,0\n# c\n0.4,0,0,0\n")
                .find("t.txt:4: time 0.4 s does not increase (line 2"),
            std::string::npos);
  EXPECT_NE(error_of("2000,0,0,0,1,0,0,0\n1000,0,0,0,1,0,0,0\n").find("t.txt:2: time"),
            std::string::npos);
}

TEST(TrajectoryErrors, ZeroQuaternionAndEmptyAndUnknownFormat) {
  EXPECT_NE(error_of("0 0 0 0 0 0 0 0\n").find("t.txt:1: quaternion has zero norm"),
            std::string::npos);
  EXPECT_EQ(error_of("# only a comment\n"), "t.txt: no trajectory rows (empty or only comments)");
  EXPECT_NE(error_of("hello world\n").find("t.txt:1: cannot tell the trajectory format"),
            std::string::npos);
  EXPECT_THROW(km::trajectory_format_from_name("csv"), kestrel::ConfigError);
  EXPECT_EQ(km::trajectory_format_from_name("euroc"), TrajectoryFormat::kEuroc);
}

TEST(TrajectoryErrors, MissingFileNamesThePath) {
  try {
    km::load_trajectory("/nonexistent/trajectory.csv");
    FAIL();
  } catch (const kestrel::ConfigError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/trajectory.csv: cannot open trajectory file");
  }
}

TEST(TrajectoryDetect, ForcedFormatOverridesDetection) {
  // Comma-free numeric rows forced as kestrel: the header check fires.
  EXPECT_NE(
      error_of("0 0 0 0 0 0 0 1\n", TrajectoryFormat::kKestrel).find("header has no 't_s' column"),
      std::string::npos);
}

// ---- the real published flights -----------------------------------------------------------

TEST(TrajectoryRealData, UzhFpvFlightsParseAsTum) {
  const std::string dir = kData + "/traj_uzh_fpv/";
  if (!have(dir)) GTEST_SKIP() << "no data at " << dir;
  struct Expect {
    const char* file;
    std::size_t poses;
    double duration_s;
  };
  for (const Expect& e : {Expect{"indoor_forward_3_snapdragon_with_gt.txt", 24750, 49.5},
                          Expect{"indoor_forward_5_snapdragon_with_gt.txt", 9650, 19.3},
                          Expect{"outdoor_forward_5_snapdragon_with_gt.txt", 8800, 17.6}}) {
    SCOPED_TRACE(e.file);
    const auto t = km::load_trajectory(dir + e.file);
    EXPECT_EQ(t.format, TrajectoryFormat::kTum);
    EXPECT_EQ(t.samples.size(), e.poses);
    EXPECT_NEAR(t.duration_s(), e.duration_s, 0.1);
    EXPECT_TRUE(t.notes.empty());  // the header names 20 columns, but rows hold 8
  }
}

TEST(TrajectoryRealData, EurocV102TumAndCsvAreTheSameTrajectory) {
  const std::string tum_path = kData + "/traj_euroc/V1_02_stamped_groundtruth.txt";
  const std::string csv_path = kData + "/traj_euroc/V102_groundtruth.csv";
  if (!have(tum_path) || !have(csv_path)) GTEST_SKIP() << "no data at " << kData << "/traj_euroc";
  const auto tum = km::load_trajectory(tum_path);
  const auto csv = km::load_trajectory(csv_path);
  EXPECT_EQ(tum.format, TrajectoryFormat::kTum);
  EXPECT_EQ(csv.format, TrajectoryFormat::kEuroc);
  EXPECT_TRUE(csv.has_velocity);
  ASSERT_EQ(tum.samples.size(), 16702u);
  ASSERT_EQ(csv.samples.size(), tum.samples.size());
  for (std::size_t i = 0; i < tum.samples.size(); ++i) {
    const auto& a = tum.samples[i];
    const auto& b = csv.samples[i];
    // The TUM file's seconds were printed from a double of the ns stamp (spacing 2.4e-7 s
    // near 1.4e9 s), so time agrees to that, not to 1e-9 s; poses agree to 1e-9.
    ASSERT_LE(std::llabs(a.t_ns - b.t_ns), 250) << "row " << i;
    ASSERT_LE((a.position_m - b.position_m).norm(), 1e-9) << "row " << i;
    ASSERT_LE((a.orientation.coeffs() - b.orientation.coeffs()).norm(), 1e-9) << "row " << i;
  }
}

TEST(TrajectoryRealData, EurocMh04ParsesAsTum) {
  const std::string path = kData + "/traj_euroc/MH_04_stamped_groundtruth.txt";
  if (!have(path)) GTEST_SKIP() << "no data at " << path;
  const auto t = km::load_trajectory(path);
  EXPECT_EQ(t.samples.size(), 19753u);
  EXPECT_NEAR(t.duration_s(), 98.8, 0.1);
  EXPECT_NEAR(t.path_length_m(), 91.7, 1.0);
}
