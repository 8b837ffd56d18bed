#include "plugins/mavlink/loopback.hpp"

#include <algorithm>
#include <cmath>

namespace kestrel::mavlink {
namespace {

// The stand-in autopilot's gains (tests/plugins/mavlink/standin_autopilot.mjs).
constexpr double kKp_per_s = 1.0, kKvXy_per_s = 2.0, kKvZ_per_s = 4.0;
constexpr double kTauAccel_s = 0.05, kTauYaw_s = 0.1;
constexpr double kMaxAccelXy_mps2 = 12.0, kMaxAccelZ_mps2 = 8.0;
constexpr Nanoseconds kOffboardLossNs = 500'000'000;  // PX4 COM_OF_LOSS_T

}  // namespace

LoopbackAutopilot::LoopbackAutopilot(const LoopbackSettings& s) : settings_(s) {
  p_ = Eigen::Vector3d(s.start_enu_m.y(), s.start_enu_m.x(), -s.start_enu_m.z());
  yaw_ = M_PI / 2 - s.start_yaw_enu_rad;
  stream_period_ns_ = period_from_rate_hz(s.stream_rate_hz);
}

std::size_t LoopbackAutopilot::heartbeat_frame() {
  Heartbeat hb;
  hb.type = kMavTypeQuadrotor;
  hb.autopilot = kMavAutopilotPx4;
  hb.base_mode = kMavModeFlagSafetyArmed | kMavModeFlagCustomModeEnabled;
  hb.custom_mode = 6u << 16;  // OFFBOARD: what the pilot switched to
  hb.system_status = kMavStateActive;
  return encoder_.encode(hb, frame_);
}

std::size_t LoopbackAutopilot::odometry_frame() {
  Odometry o;
  o.time_usec = static_cast<std::uint64_t>(sim_ns_ / 1000);
  o.frame_id = kMavFrameLocalNed;
  o.child_frame_id = kMavFrameBodyFrd;  // the velocity in the body frame, as PX4 sends it
  o.x = static_cast<float>(p_.x());
  o.y = static_cast<float>(p_.y());
  o.z = static_cast<float>(p_.z());
  o.q = {static_cast<float>(std::cos(yaw_ / 2)), 0.0f, 0.0f,
         static_cast<float>(std::sin(yaw_ / 2))};  // level, yawed
  const double c = std::cos(yaw_), s = std::sin(yaw_);
  o.vx = static_cast<float>(c * v_.x() + s * v_.y());
  o.vy = static_cast<float>(-s * v_.x() + c * v_.y());
  o.vz = static_cast<float>(v_.z());
  o.pose_covariance[0] = std::nanf("");  // "unknown", as PX4 sends it
  o.velocity_covariance[0] = std::nanf("");
  o.quality = 100;
  return encoder_.encode(o, frame_);
}

void LoopbackAutopilot::receive(const std::uint8_t* bytes, std::size_t n, Nanoseconds t_ns) {
  parser_.feed(bytes, n, [&](const Frame& f) {
    if (decode(f, position_sp_)) {
      position_sp_ns_ = t_ns;
      attitude_sp_ns_ = -1;
      ++setpoints_;
    } else if (decode(f, attitude_sp_)) {
      attitude_sp_ns_ = t_ns;
      position_sp_ns_ = -1;
      ++setpoints_;
    }
  });
}

void LoopbackAutopilot::step(Nanoseconds dt_ns) {
  const double dt = to_seconds(dt_ns);
  const double g = settings_.gravity_mps2;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double yaw_sp = yaw_;
  const bool attitude = attitude_sp_ns_ >= 0 && sim_ns_ - attitude_sp_ns_ < kOffboardLossNs;
  const bool position = position_sp_ns_ >= 0 && sim_ns_ - position_sp_ns_ < kOffboardLossNs;
  if (attitude) {
    const SetAttitudeTarget& a = attitude_sp_;
    const double w = a.q[0], x = a.q[1], y = a.q[2], z = a.q[3];
    const Eigen::Vector3d body_z(2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y));
    const double thrust = a.thrust / settings_.hover_thrust * g;
    target = -thrust * body_z + Eigen::Vector3d(0, 0, g);
    yaw_sp = std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  } else if (position) {
    const SetPositionTargetLocalNed& sp = position_sp_;
    const std::uint16_t m = sp.type_mask;
    const bool use_p = (m & kIgnorePosition) == 0, use_v = (m & kIgnoreVelocity) == 0,
               use_a = (m & kIgnoreAcceleration) == 0;
    const Eigen::Vector3d p_sp(sp.x, sp.y, sp.z), v_sp(sp.vx, sp.vy, sp.vz),
        a_sp(sp.afx, sp.afy, sp.afz);
    for (int i = 0; i < 3; ++i) {
      const double kv = i < 2 ? kKvXy_per_s : kKvZ_per_s;
      double vt = use_v ? v_sp[i] : 0.0;
      if (use_p) vt += kKp_per_s * (p_sp[i] - p_[i]);
      target[i] = (use_a ? a_sp[i] : 0.0) + (use_p || use_v ? kv * (vt - v_[i]) : 0.0);
    }
    if ((m & kIgnoreYaw) == 0) yaw_sp = sp.yaw;
  } else {
    target = -Eigen::Vector3d(kKvXy_per_s * v_.x(), kKvXy_per_s * v_.y(), kKvZ_per_s * v_.z());
  }
  const double a_xy = std::hypot(target.x(), target.y());
  if (a_xy > kMaxAccelXy_mps2) target.head<2>() *= kMaxAccelXy_mps2 / a_xy;
  target.z() = std::clamp(target.z(), -kMaxAccelZ_mps2, kMaxAccelZ_mps2);
  a_ += (target - a_) * dt / kTauAccel_s;
  v_ += a_ * dt;
  p_ += v_ * dt;
  const double dy = std::remainder(yaw_sp - yaw_, 2 * M_PI);
  yaw_ += dy * dt / kTauYaw_s;
}

}  // namespace kestrel::mavlink
