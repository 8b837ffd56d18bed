// Frame, transform and time window applied to a trajectory before verification.
#include <gtest/gtest.h>

#include <cmath>

#include "executive/base/error.hpp"
#include "models/trajectory/trajectory_align.hpp"

namespace km = kestrel::models;

namespace {

km::Trajectory line() {
  km::Trajectory t;
  t.path = "line.txt";
  t.format = km::TrajectoryFormat::kTum;
  for (int i = 0; i <= 10; ++i) {
    km::TrajectorySample s;
    s.t_ns = 5'000'000'000 + 100'000'000ll * i;  // 0.1 s apart from 5 s on
    s.position_m = {1.0 * i, 2.0, 3.0};
    s.velocity_mps = {10.0, 0.0, 0.0};
    t.samples.push_back(s);
  }
  return t;
}

}  // namespace

TEST(TrajectoryAlign, NedBecomesEnu) {
  km::Trajectory t = line();
  km::TrajectoryAlignment a;
  a.frame = km::trajectory_frame_from_name("ned");
  km::align_trajectory(t, a);
  EXPECT_EQ(t.samples[4].position_m, Eigen::Vector3d(2.0, 4.0, -3.0));
  EXPECT_EQ(t.samples[4].velocity_mps, Eigen::Vector3d(0.0, 10.0, 0.0));
  // Identity FRD -> NED: level, nose north = ENU +y, body up = ENU +z.
  EXPECT_NEAR(
      (t.samples[0].orientation * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0.0,
      1e-12);
  EXPECT_NEAR(
      (t.samples[0].orientation * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(), 0.0,
      1e-12);
  EXPECT_EQ(t.notes.size(), 1u);
}

TEST(TrajectoryAlign, TransformRotatesThenTranslates) {
  km::Trajectory t = line();
  km::TrajectoryAlignment a;
  km::parse_transform("10,0,-1,90", a);
  km::align_trajectory(t, a);
  // (3, 2, 3) turned 90 deg about z -> (-2, 3, 3), then + (10, 0, -1).
  EXPECT_NEAR((t.samples[3].position_m - Eigen::Vector3d(8.0, 3.0, 2.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((t.samples[3].velocity_mps - Eigen::Vector3d(0.0, 10.0, 0.0)).norm(), 0.0, 1e-12);
  km::TrajectoryAlignment q;
  km::parse_transform("0,0,0,2,0,0,0", q);  // normalised to the identity
  EXPECT_NEAR(q.rotation.w(), 1.0, 1e-15);
  EXPECT_THROW(km::parse_transform("1,2,3", q), kestrel::ConfigError);
  EXPECT_THROW(km::parse_transform("1,2,x,4", q), kestrel::ConfigError);
  EXPECT_THROW(km::parse_transform("0,0,0,0,0,0,0", q), kestrel::ConfigError);
}

TEST(TrajectoryAlign, WindowCountsFromTheFirstSample) {
  km::Trajectory t = line();
  km::TrajectoryAlignment a;
  a.t_start_s = 0.25;
  a.t_end_s = 0.6;
  km::align_trajectory(t, a);
  ASSERT_EQ(t.samples.size(), 4u);  // 0.3, 0.4, 0.5, 0.6: both ends inclusive
  EXPECT_EQ(t.samples.front().t_ns, 5'300'000'000);
  km::Trajectory empty = line();
  a.t_start_s = 5.0;
  a.t_end_s = 6.0;
  EXPECT_THROW(km::align_trajectory(empty, a), kestrel::ConfigError);
  a.t_start_s = 2.0;
  a.t_end_s = 1.0;
  EXPECT_THROW(km::align_trajectory(empty, a), kestrel::ConfigError);
}

TEST(TrajectoryAlign, NedOnAUlogIsRefused) {
  km::Trajectory t = line();
  t.format = km::TrajectoryFormat::kUlog;
  km::TrajectoryAlignment a;
  a.frame = km::TrajectoryFrame::kNed;
  EXPECT_THROW(km::align_trajectory(t, a), kestrel::ConfigError);
}
