// The attitude-target output mode against our own quadrotor plant (models/quadrotor):
// (1) for the same command our geometric controller asks for the attitude and thrust the
// plant's own command path computes (an independent implementation of the same geometry);
// (2) a closed loop THROUGH THE WIRE (SET_ATTITUDE_TARGET encoded, parsed, decoded, NED/FRD
// back to ENU/FLU) flies the plant's ODE to a point and a yaw.
#include <gtest/gtest.h>

#include <cmath>

#include "models/quadrotor/quadrotor.hpp"
#include "plugins/mavlink/attitude_target.hpp"
#include "plugins/mavlink/codec.hpp"
#include "plugins/mavlink/frames.hpp"
#include "plugins/mavlink/link_core.hpp"

namespace kestrel::mavlink {
namespace {

AttitudeTargetSettings settings_of(const models::QuadrotorParams& p) {
  AttitudeTargetSettings s;
  s.thrust_to_weight = p.thrust_to_weight;
  s.hover_thrust = 1.0 / p.thrust_to_weight;
  s.tilt_max_rad = p.tilt_max_rad;
  s.gravity_mps2 = p.gravity_mps2;
  return s;
}

TEST(AttitudeTarget, SameTargetAsThePlantsOwnCommandPath) {
  const models::QuadrotorParams plant = models::load_quadrotor_params();
  const AttitudeTargetSettings s = settings_of(plant);
  int checked = 0;
  for (double ax = -12; ax <= 12; ax += 3)
    for (double ay = -12; ay <= 12; ay += 4)
      for (double az : {3.0, 9.81, 14.0})
        for (double yaw : {-2.5, 0.0, 0.7, 3.0}) {
          models::QuadrotorCommand c;
          c.accel_mps2 = Eigen::Vector3d(ax, ay, az);
          c.yaw_rad = yaw;
          const models::PlantTarget expected = models::plant_target(c, plant);
          const AttitudeThrust ours = attitude_thrust_from_accel(c.accel_mps2, yaw, s);
          EXPECT_NEAR(ours.attitude_enu_flu.angularDistance(expected.attitude), 0.0, 1e-9)
              << c.accel_mps2.transpose() << " yaw " << yaw;
          EXPECT_NEAR(ours.thrust_mps2, expected.thrust_mps2, 1e-9);
          EXPECT_NEAR(thrust_mps2_from_normalized(ours.thrust_normalized, s), expected.thrust_mps2,
                      1e-9);
          ++checked;
        }
  EXPECT_GT(checked, 500);
  // Hover: level, hover thrust.
  const AttitudeThrust hover = attitude_thrust_from_accel({0, 0, 9.81}, 0.0, s);
  EXPECT_NEAR(hover.thrust_normalized, s.hover_thrust, 1e-12);
  EXPECT_NEAR(hover.attitude_enu_flu.angularDistance(Eigen::Quaterniond::Identity()), 0, 1e-12);
}

// One SET_ATTITUDE_TARGET over the wire, back to the plant's target.
models::PlantTarget through_the_wire(const Eigen::Vector3d& accel, double yaw,
                                     const AttitudeTargetSettings& s, Encoder& enc,
                                     Parser& parser) {
  const SetAttitudeTarget m = attitude_setpoint(accel, yaw, s);
  std::uint8_t buf[kMaxFrameBytes];
  const std::size_t n = enc.encode(m, buf);
  SetAttitudeTarget got;
  bool decoded = false;
  parser.feed(buf, n, [&](const Frame& f) { decoded = decode(f, got); });
  EXPECT_TRUE(decoded);
  models::PlantTarget t;
  t.attitude = enu_flu_from_ned_frd(Eigen::Quaterniond(got.q[0], got.q[1], got.q[2], got.q[3]));
  t.thrust_mps2 = thrust_mps2_from_normalized(got.thrust, s);
  return t;
}

TEST(AttitudeTarget, ClosedLoopThroughTheWireFliesThePlant) {
  const models::QuadrotorParams plant = models::load_quadrotor_params();
  const AttitudeTargetSettings s = settings_of(plant);
  Encoder enc(1, 191);
  Parser parser;
  models::QuadrotorState st;
  st.position_m = Eigen::Vector3d(0, 0, 1);
  st.thrust_mps2 = plant.gravity_mps2;
  models::PlantVector x = models::to_vector(st);
  const Eigen::Vector3d goal(3, 2, 2);
  const double goal_yaw = 0.7;
  const double h = 0.002;
  models::PlantTarget target;
  for (int k = 0; k < 4000; ++k) {  // 8 s
    if (k % 10 == 0) {              // the controller at 50 Hz
      const Eigen::Vector3d p = x.segment<3>(0), v = x.segment<3>(3);
      Eigen::Vector3d a = 2.0 * (goal - p) - 2.5 * v + Eigen::Vector3d(0, 0, plant.gravity_mps2);
      target = through_the_wire(a, goal_yaw, s, enc, parser);
    }
    const auto f = [&](const models::PlantVector& y) {
      return models::plant_derivative(y, target, Eigen::Vector3d::Zero(), plant);
    };
    const models::PlantVector k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2),
                              k4 = f(x + h * k3);
    x += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    x.segment<4>(6).normalize();
  }
  const models::QuadrotorState end = models::from_vector(x, target, plant);
  EXPECT_LT((end.position_m - goal).norm(), 0.15) << end.position_m.transpose();
  EXPECT_LT(end.velocity_mps.norm(), 0.1);
  EXPECT_NEAR(wrap_angle(end.yaw_rad() - goal_yaw), 0.0, 0.02);
  EXPECT_EQ(parser.counters().frames, 400u);
}

TEST(AttitudeTarget, BrakeAccelerationOpposesTheVelocityWithinBounds) {
  const Eigen::Vector3d a = brake_accel({8, 0, -1}, 2.5, 9.81);
  EXPECT_NEAR(a.x(), -10.0, 1e-12);  // |a_xy| capped at 10
  EXPECT_NEAR(a.y(), 0.0, 1e-12);
  EXPECT_NEAR(a.z(), 9.81 + 2.5, 1e-12);
  EXPECT_NEAR(brake_accel({0, 0, 5}, 2.5, 9.81).z(), 5.0, 1e-12);  // a_z >= 5
}

}  // namespace
}  // namespace kestrel::mavlink
