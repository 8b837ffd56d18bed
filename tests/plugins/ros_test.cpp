// The `ros` plugin's pure parts (setpoint decision, encodings, intrinsics) and the generated
// mavros_msgs/PositionTarget: its md5sum is MAVROS's and its layout MAVROS's wire format.
// (The plugin against a real master: tests/plugins/ros/loopback_test.sh.)
#include <gtest/gtest.h>
#include <mavros_msgs/PositionTarget.h>
#include <ros/serialization.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include "executive/base/error.hpp"
#include "plugins/ros/ros_link.hpp"
#include "plugins/ros/ros_types.hpp"

namespace kr = kestrel::ros;
namespace msg = kestrel::msg;

namespace {

// MAVROS's published md5sum of mavros_msgs/PositionTarget, as in the messages MAVROS's build
// generates for every client library (e.g. roslisp's PositionTarget.lisp md5sum and roseus's
// :md5sum- "dedb0081aaf8cb20209737746bb49117"). ROS computes it from the definition's
// constants ("type NAME=VALUE", in order), then its fields ("type name"), a field of a message
// type written as that type's md5sum, joined by newlines; comments and spacing do not count.
constexpr const char* kMavrosPositionTargetMd5 = "dedb0081aaf8cb20209737746bb49117";

msg::PredictedHorizon horizon_at(kestrel::Nanoseconds t) {
  msg::PredictedHorizon h;
  h.t_ns = t;
  h.steps = 3;
  for (int i = 0; i <= 3; ++i) {
    h.position_m[i] = Eigen::Vector3d(1.0 + i, 2.0, 1.5);
    h.velocity_mps[i] = Eigen::Vector3d(0.5 * i, 0.0, 0.0);
  }
  return h;
}

msg::AccelerationCommand command_at(kestrel::Nanoseconds t) {
  msg::AccelerationCommand c;
  c.t_ns = t;
  c.accel_mps2 = Eigen::Vector3d(1.0, -0.5, 10.31);
  c.yaw_rad = 0.25;
  c.source = msg::CommandSource::kMpc;
  return c;
}

kr::SetpointInputs fresh_inputs(const msg::AccelerationCommand& c, const msg::PredictedHorizon& h) {
  kr::SetpointInputs in;
  in.odometry_age_ns = 10'000'000;
  in.depth_age_ns = 30'000'000;
  in.command_age_ns = 26'000'000;
  in.command = &c;
  in.horizon = &h;
  in.hold_yaw_rad = -1.0;
  return in;
}

}  // namespace

TEST(RosPositionTarget, GeneratedMd5IsMavros) {
  EXPECT_STREQ(ros::message_traits::MD5Sum<mavros_msgs::PositionTarget>::value(),
               kMavrosPositionTargetMd5);
  EXPECT_STREQ(ros::message_traits::DataType<mavros_msgs::PositionTarget>::value(),
               "mavros_msgs/PositionTarget");
  EXPECT_EQ(mavros_msgs::PositionTarget::IGNORE_YAW_RATE, 2048);
  EXPECT_EQ(mavros_msgs::PositionTarget::FRAME_LOCAL_NED, 1);
}

TEST(RosPositionTarget, MasksAreMavrosBits) {
  using PT = mavros_msgs::PositionTarget;
  EXPECT_EQ(kr::kTrackTypeMask, PT::IGNORE_YAW_RATE);
  EXPECT_EQ(kr::kBrakeTypeMask, PT::IGNORE_PX | PT::IGNORE_PY | PT::IGNORE_PZ | PT::IGNORE_AFX |
                                    PT::IGNORE_AFY | PT::IGNORE_AFZ | PT::IGNORE_YAW_RATE);
  EXPECT_EQ(kr::kBrakeTypeMask, 2503);
  EXPECT_EQ(kr::kFrameLocalNed, PT::FRAME_LOCAL_NED);
}

TEST(RosPositionTarget, WireLayoutIsHeaderThenFields) {
  mavros_msgs::PositionTarget t;
  t.header.frame_id = "map";
  t.type_mask = 2048;
  t.position.x = 1.5;
  t.yaw = 0.25f;
  // header (seq, stamp, frame_id) + uint8 + uint16 + 9 float64 + 2 float32.
  EXPECT_EQ(ros::serialization::serializationLength(t), 4u + 8u + 4u + 3u + 1u + 2u + 72u + 8u);
  std::vector<std::uint8_t> buf(ros::serialization::serializationLength(t));
  ros::serialization::OStream out(buf.data(), static_cast<std::uint32_t>(buf.size()));
  ros::serialization::serialize(out, t);
  std::uint16_t mask = 0;
  std::memcpy(&mask, buf.data() + 20, 2);  // after the header (19 bytes) and coordinate_frame
  EXPECT_EQ(mask, 2048);
  double px = 0;
  std::memcpy(&px, buf.data() + 22, 8);
  EXPECT_EQ(px, 1.5);
}

TEST(RosSetpoint, FreshInputsTrackThePlanOneStepAhead) {
  const auto c = command_at(1'000'000'000);
  const auto h = horizon_at(1'000'000'000);
  kr::BrakeReason reason = kr::BrakeReason::kCount;
  const kr::Setpoint s = kr::decide_setpoint(fresh_inputs(c, h), kr::SafetyLimits{}, &reason);
  EXPECT_EQ(reason, kr::BrakeReason::kNone);
  EXPECT_EQ(s.kind, kr::SetpointKind::kTrack);
  EXPECT_EQ(s.type_mask, 2048);
  EXPECT_EQ(s.position_m, Eigen::Vector3d(2.0, 2.0, 1.5));
  EXPECT_EQ(s.velocity_mps, Eigen::Vector3d(0.5, 0.0, 0.0));
  // Gravity removed: PX4's acceleration setpoint is kinematic.
  EXPECT_NEAR(s.acceleration_mps2.z(), 10.31 - msg::kGravity_mps2, 1e-12);
  EXPECT_EQ(s.acceleration_mps2.x(), 1.0);
  EXPECT_EQ(s.yaw_rad, 0.25);
}

TEST(RosSetpoint, EachStaleInputBrakesWithItsReason) {
  const auto c = command_at(0);
  const auto h = horizon_at(0);
  const kr::SafetyLimits limits;
  struct Case {
    const char* what;
    void (*spoil)(kr::SetpointInputs&);
    kr::BrakeReason want;
  };
  const Case cases[] = {
      {"no odometry", [](kr::SetpointInputs& in) { in.odometry_age_ns = -1; },
       kr::BrakeReason::kNoOdometry},
      {"stale odometry", [](kr::SetpointInputs& in) { in.odometry_age_ns = 100'000'001; },
       kr::BrakeReason::kStaleOdometry},
      {"no depth", [](kr::SetpointInputs& in) { in.depth_age_ns = -1; }, kr::BrakeReason::kNoDepth},
      {"silent camera", [](kr::SetpointInputs& in) { in.depth_age_ns = 200'000'001; },
       kr::BrakeReason::kStaleDepth},
      {"silent planner", [](kr::SetpointInputs& in) { in.command_age_ns = 100'000'001; },
       kr::BrakeReason::kSilentPlanner},
      {"no command", [](kr::SetpointInputs& in) { in.command = nullptr; },
       kr::BrakeReason::kSilentPlanner},
      {"horizon of another command", [](kr::SetpointInputs& in) { in.horizon = nullptr; },
       kr::BrakeReason::kSilentPlanner},
  };
  for (const Case& k : cases) {
    kr::SetpointInputs in = fresh_inputs(c, h);
    k.spoil(in);
    kr::BrakeReason reason = kr::BrakeReason::kNone;
    const kr::Setpoint s = kr::decide_setpoint(in, limits, &reason);
    EXPECT_EQ(reason, k.want) << k.what;
    EXPECT_EQ(s.type_mask, kr::kBrakeTypeMask) << k.what;
    EXPECT_EQ(s.velocity_mps, Eigen::Vector3d::Zero()) << k.what;
    EXPECT_EQ(s.yaw_rad, -1.0) << k.what << ": the vehicle's yaw is held";
  }
  // At exactly the timeout the input still counts as fresh.
  kr::SetpointInputs in = fresh_inputs(c, h);
  in.odometry_age_ns = limits.odometry_timeout_ns;
  kr::BrakeReason reason = kr::BrakeReason::kCount;
  kr::decide_setpoint(in, limits, &reason);
  EXPECT_EQ(reason, kr::BrakeReason::kNone);
}

TEST(RosSetpoint, PlannerBrakeAndNonFiniteCommandBrake) {
  auto c = command_at(0);
  const auto h = horizon_at(0);
  c.source = msg::CommandSource::kBrake;
  kr::BrakeReason reason = kr::BrakeReason::kNone;
  kr::decide_setpoint(fresh_inputs(c, h), kr::SafetyLimits{}, &reason);
  EXPECT_EQ(reason, kr::BrakeReason::kPlannerBrake);

  c.source = msg::CommandSource::kMpc;
  c.accel_mps2.y() = std::numeric_limits<double>::quiet_NaN();
  const kr::Setpoint s = kr::decide_setpoint(fresh_inputs(c, h), kr::SafetyLimits{}, &reason);
  EXPECT_EQ(reason, kr::BrakeReason::kBadCommand);
  EXPECT_TRUE(s.acceleration_mps2.allFinite());

  auto bad_h = horizon_at(0);
  bad_h.position_m[1].x() = std::numeric_limits<double>::infinity();
  c = command_at(0);
  kr::decide_setpoint(fresh_inputs(c, bad_h), kr::SafetyLimits{}, &reason);
  EXPECT_EQ(reason, kr::BrakeReason::kBadCommand);

  // A brake with a NaN yaw to hold still sends a finite yaw.
  EXPECT_EQ(kr::brake_setpoint(std::nan("")).yaw_rad, 0.0);
}

TEST(RosConversions, DepthEncodings) {
  msg::DepthEncoding e;
  double scale = 0;
  ASSERT_TRUE(kr::depth_encoding_of("16UC1", &e, &scale));
  EXPECT_EQ(e, msg::DepthEncoding::kU16);
  EXPECT_EQ(scale, 0.001);
  ASSERT_TRUE(kr::depth_encoding_of("32FC1", &e, &scale));
  EXPECT_EQ(e, msg::DepthEncoding::kF32);
  EXPECT_EQ(scale, 1.0);
  EXPECT_FALSE(kr::depth_encoding_of("bgr8", &e, &scale));
  EXPECT_FALSE(kr::depth_encoding_of("16SC1", &e, &scale));
}

TEST(RosConversions, IntrinsicsMatchAndYaw) {
  kr::CameraIntrinsics a{640, 480, 517.3, 516.5, 318.6, 255.3};
  kr::CameraIntrinsics b = a;
  EXPECT_TRUE(a.matches(b, 0.5));
  b.fx_px += 0.6;
  EXPECT_FALSE(a.matches(b, 0.5));
  b = a;
  b.width_px = 320;
  EXPECT_FALSE(a.matches(b, 100.0));
  b = a;
  b.cy_px = std::nan("");
  EXPECT_FALSE(b.finite());
  EXPECT_FALSE(a.matches(b, 0.5));

  const Eigen::Quaterniond north(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(kr::yaw_of(north), M_PI / 2, 1e-12);  // ENU: facing north = +90 deg
  kr::OdometrySample s;
  EXPECT_TRUE(s.finite());
  s.velocity_mps.z() = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(s.finite());
}

TEST(RosLink, NoMasterIsAClearConfigError) {
  // Port 1 on loopback: nothing listens there, so the master check fails at once.
  ::setenv("ROS_MASTER_URI", "http://127.0.0.1:1", 1);
  ::setenv("ROS_IP", "127.0.0.1", 1);
  kr::RosLinkConfig config;
  config.depth_topic = "/d";
  config.camera_info_topic = "/i";
  config.odometry_topic = "/o";
  config.setpoint_topic = "/s";
  config.path_topic = "/p";
  config.markers_topic = "/m";
  try {
    kr::RosLink link(config);
    FAIL() << "a RosLink without a master";
  } catch (const kestrel::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("no ROS master at http://127.0.0.1:1"), std::string::npos)
        << e.what();
  }
}
