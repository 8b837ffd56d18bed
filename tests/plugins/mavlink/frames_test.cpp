// PX4 NED/FRD <-> Kestrel ENU/FLU with known poses, both directions. Each expectation is
// worked out from the geometry (where the nose, the right wing and the belly point), not
// from the conversion code.
#include "plugins/mavlink/frames.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace kestrel::mavlink {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTol = 1e-12;

void expect_near(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol = kTol) {
  EXPECT_NEAR((a - b).norm(), 0.0, tol)
      << "got " << a.transpose() << ", expected " << b.transpose();
}

// A pose told by where three body axes point, in both conventions.
struct Pose {
  Eigen::Quaterniond enu_flu;                     // Kestrel
  Eigen::Vector3d nose_enu, left_enu, up_enu;     // FLU x, y, z in ENU
  Eigen::Vector3d nose_ned, right_ned, down_ned;  // FRD x, y, z in NED
};

void check_pose(const Pose& p) {
  // The Kestrel quaternion describes the pose.
  expect_near(p.enu_flu * Eigen::Vector3d::UnitX(), p.nose_enu);
  expect_near(p.enu_flu * Eigen::Vector3d::UnitY(), p.left_enu);
  expect_near(p.enu_flu * Eigen::Vector3d::UnitZ(), p.up_enu);
  // ENU -> NED: the PX4 quaternion puts FRD's axes where the same physical directions are.
  const Eigen::Quaterniond ned_frd = ned_frd_from_enu_flu(p.enu_flu);
  expect_near(ned_frd * Eigen::Vector3d::UnitX(), p.nose_ned);
  expect_near(ned_frd * Eigen::Vector3d::UnitY(), p.right_ned);
  expect_near(ned_frd * Eigen::Vector3d::UnitZ(), p.down_ned);
  // NED -> ENU, from a quaternion built from the NED axes alone.
  Eigen::Matrix3d r_ned;
  r_ned << p.nose_ned, p.right_ned, p.down_ned;
  const Eigen::Quaterniond back = enu_flu_from_ned_frd(Eigen::Quaterniond(r_ned));
  EXPECT_NEAR(back.angularDistance(p.enu_flu), 0.0, 1e-9);
  // Yaw both ways.
  EXPECT_NEAR(
      wrap_angle(yaw_ned_from_enu(yaw_of(p.enu_flu)) - std::atan2(p.nose_ned.y(), p.nose_ned.x())),
      0.0, 1e-9);
}

Eigen::Quaterniond about(const Eigen::Vector3d& axis, double angle) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis));
}

TEST(Frames, VectorsSwapXYAndFlipZ) {
  // 1 m east, 2 m north, 3 m up = 2 m north, 1 m east, -3 m down.
  expect_near(ned_from_enu({1, 2, 3}), {2, 1, -3});
  expect_near(enu_from_ned({2, 1, -3}), {1, 2, 3});
  // Body: forward stays, left is minus right, up is minus down.
  expect_near(frd_from_flu({1, 2, 3}), {1, -2, -3});
  expect_near(flu_from_frd({1, -2, -3}), {1, 2, 3});
}

TEST(Frames, FacingNorth) {
  Pose p;
  p.enu_flu = about(Eigen::Vector3d::UnitZ(), kPi / 2);  // nose from east to north
  p.nose_enu = {0, 1, 0};
  p.left_enu = {-1, 0, 0};  // west
  p.up_enu = {0, 0, 1};
  p.nose_ned = {1, 0, 0};   // north
  p.right_ned = {0, 1, 0};  // east
  p.down_ned = {0, 0, 1};
  check_pose(p);
  // PX4 reports a level vehicle facing north as the identity quaternion, yaw 0.
  EXPECT_NEAR(ned_frd_from_enu_flu(p.enu_flu).angularDistance(Eigen::Quaterniond::Identity()), 0.0,
              1e-12);
  EXPECT_NEAR(yaw_ned_from_enu(kPi / 2), 0.0, kTol);
  EXPECT_NEAR(yaw_enu_from_ned(0.0), kPi / 2, kTol);
}

TEST(Frames, FacingEast) {
  Pose p;
  p.enu_flu = Eigen::Quaterniond::Identity();
  p.nose_enu = {1, 0, 0};
  p.left_enu = {0, 1, 0};  // north
  p.up_enu = {0, 0, 1};
  p.nose_ned = {0, 1, 0};    // east
  p.right_ned = {-1, 0, 0};  // south
  p.down_ned = {0, 0, 1};
  check_pose(p);
  EXPECT_NEAR(yaw_ned_from_enu(0.0), kPi / 2, kTol);
  EXPECT_NEAR(yaw_enu_from_ned(kPi / 2), 0.0, kTol);
  // Facing west: yaw pi in ENU, -pi/2 (270 deg) in NED.
  EXPECT_NEAR(yaw_ned_from_enu(kPi), -kPi / 2, kTol);
  EXPECT_NEAR(std::abs(yaw_enu_from_ned(-kPi / 2)), kPi, kTol);
}

TEST(Frames, PitchedNoseUpFacingNorth) {
  const double a = 0.3;  // rad, nose up
  Pose p;
  // Nose up in FLU is a negative rotation about the body y (left) axis.
  p.enu_flu = about(Eigen::Vector3d::UnitZ(), kPi / 2) * about(Eigen::Vector3d::UnitY(), -a);
  p.nose_enu = {0, std::cos(a), std::sin(a)};
  p.left_enu = {-1, 0, 0};
  p.up_enu = {0, -std::sin(a), std::cos(a)};
  p.nose_ned = {std::cos(a), 0, -std::sin(a)};  // north and up (z down)
  p.right_ned = {0, 1, 0};
  p.down_ned = {std::sin(a), 0, std::cos(a)};  // belly tilts toward north
  check_pose(p);
  // In PX4's Euler convention (ZYX, FRD) nose up is a positive pitch.
  const Eigen::Quaterniond q = ned_frd_from_enu_flu(p.enu_flu);
  const Eigen::Quaterniond expected = about(Eigen::Vector3d::UnitY(), a);
  EXPECT_NEAR(q.angularDistance(expected), 0.0, 1e-12);
}

TEST(Frames, RolledRightWingDownFacingEast) {
  const double a = 0.4;  // rad, right wing down
  Pose p;
  // Right wing down = left wing up: a positive rotation about the forward axis (shared by
  // FLU and FRD).
  p.enu_flu = about(Eigen::Vector3d::UnitX(), a);
  p.nose_enu = {1, 0, 0};
  p.left_enu = {0, std::cos(a), std::sin(a)};  // north and up
  p.up_enu = {0, -std::sin(a), std::cos(a)};   // leans south (to the right)
  p.nose_ned = {0, 1, 0};
  p.right_ned = {-std::cos(a), 0, std::sin(a)};  // south and down
  p.down_ned = {std::sin(a), 0, std::cos(a)};
  check_pose(p);
  // PX4: facing east (yaw pi/2) then a positive roll.
  const Eigen::Quaterniond expected =
      about(Eigen::Vector3d::UnitZ(), kPi / 2) * about(Eigen::Vector3d::UnitX(), a);
  EXPECT_NEAR(ned_frd_from_enu_flu(p.enu_flu).angularDistance(expected), 0.0, 1e-12);
}

TEST(Frames, RoundTripOfArbitraryOrientations) {
  for (int i = 0; i < 50; ++i) {
    const Eigen::Quaterniond q =
        about(Eigen::Vector3d(0.3 * i, 1.0, -0.2 * i + 0.5).normalized(), 0.17 * i - 3.0);
    EXPECT_NEAR(enu_flu_from_ned_frd(ned_frd_from_enu_flu(q)).angularDistance(q), 0.0, 1e-12);
    const double yaw = 0.13 * i - 3.1;
    EXPECT_NEAR(wrap_angle(yaw_enu_from_ned(yaw_ned_from_enu(yaw)) - yaw), 0.0, 1e-12);
  }
}

TEST(Frames, AccelerationSetpointsDropGravity) {
  // Hover in Kestrel (0, 0, g) is a zero acceleration setpoint in PX4.
  expect_near(px4_accel_from_thrust_accel({0, 0, 9.81}, 9.81), {0, 0, 0});
  // 2 m/s^2 toward north and 1 m/s^2 climbing: north = x, climbing = -z in NED.
  expect_near(px4_accel_from_thrust_accel({0, 2, 10.81}, 9.81), {2, 0, -1});
  expect_near(thrust_accel_from_px4_accel({2, 0, -1}, 9.81), {0, 2, 10.81});
}

}  // namespace
}  // namespace kestrel::mavlink
