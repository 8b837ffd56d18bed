#include "plugins/mavlink/link_core.hpp"

#include <algorithm>
#include <cmath>

#include "plugins/mavlink/frames.hpp"

namespace kestrel::mavlink {
namespace {

bool finite(float v) { return std::isfinite(v); }
template <std::size_t N>
bool finite(const std::array<float, N>& a) {
  return std::all_of(a.begin(), a.end(), [](float v) { return std::isfinite(v); });
}

}  // namespace

const char* to_string(BrakeReason r) {
  switch (r) {
    case BrakeReason::kNone: return "none";
    case BrakeReason::kNoLink: return "no_link";
    case BrakeReason::kLinkLost: return "link_lost";
    case BrakeReason::kReboot: return "autopilot_reboot";
    case BrakeReason::kNonFinite: return "nonfinite_input";
    case BrakeReason::kNoState: return "no_state";
    case BrakeReason::kStaleState: return "stale_state";
    case BrakeReason::kNoDepth: return "no_depth";
    case BrakeReason::kNoCommand: return "no_command";
    case BrakeReason::kStaleCommand: return "stale_command";
    case BrakeReason::kPlannerBrake: return "planner_brake";
  }
  return "unknown";
}

bool Inbound::from_autopilot(const Frame& f) const {
  if (!snapshot_.have_heartbeat)
    return settings_.target_system == 0 || f.sysid == settings_.target_system;
  // Other components of the system (camera, gimbal) count their own sequence numbers.
  return f.sysid == snapshot_.autopilot_sysid && f.compid == snapshot_.autopilot_compid;
}

void Inbound::nonfinite(Nanoseconds now_ns) {
  ++snapshot_.nonfinite_dropped;
  snapshot_.nonfinite_rx_ns = now_ns;
  snapshot_.nonfinite_pending = true;
}

void Inbound::boot_time(std::uint64_t boot_us, bool epoch_source, Nanoseconds now_ns) {
  const int i = epoch_source ? 1 : 0;
  if (have_boot_[i] &&
      boot_us + static_cast<std::uint64_t>(settings_.boot_time_backstep_ns / 1000) <
          last_boot_us_[i]) {
    ++snapshot_.reboots;
    snapshot_.reboot_rx_ns = now_ns;
    snapshot_.have_state = false;  // the old local frame is gone
    have_attitude_ = false;
    have_boot_[1 - i] = false;
  }
  last_boot_us_[i] = boot_us;
  have_boot_[i] = true;
}

void Inbound::check_reboot(const Frame& f, Nanoseconds now_ns) {
  // A sender restarts its sequence at 0: after a silence longer than the link timeout, a
  // stream that starts again below where it stopped, at a small number, is a new boot.
  if (have_seq_) {
    const bool silent = now_ns - last_rx_ns_ > settings_.link_timeout_ns;
    if (silent && f.seq < 8 && f.seq < last_seq_) {
      ++snapshot_.reboots;
      snapshot_.reboot_rx_ns = now_ns;
      snapshot_.have_state = false;
      have_attitude_ = false;
      have_boot_[0] = have_boot_[1] = false;
    } else if (!silent) {
      snapshot_.sequence_gaps += static_cast<std::uint8_t>(f.seq - last_seq_ - 1);
    }
  }
  have_seq_ = true;
  last_seq_ = f.seq;
  last_rx_ns_ = now_ns;
}

void Inbound::publish_state(const Eigen::Vector3d& p_ned, const Eigen::Vector3d& v_ned,
                            const Eigen::Quaterniond& q_ned_frd, const Eigen::Vector3d& omega_frd,
                            std::uint64_t time_us, Nanoseconds now_ns) {
  msg::VehicleState& s = snapshot_.state;
  s.position_m = enu_from_ned(p_ned);
  s.velocity_mps = enu_from_ned(v_ned);
  s.orientation = enu_flu_from_ned_frd(q_ned_frd);
  s.angular_velocity_radps = flu_from_frd(omega_frd);
  s.yaw_rad = yaw_of(s.orientation);
  s.thrust_accel_mps2 = Eigen::Vector3d(0, 0, settings_.gravity_mps2);  // set by the link
  snapshot_.have_state = true;
  snapshot_.nonfinite_pending = false;
  snapshot_.state_rx_ns = now_ns;
  snapshot_.state_time_us = time_us;
  ++snapshot_.state_count;
}

bool Inbound::on_frame(const Frame& f, Nanoseconds now_ns) {
  if (!from_autopilot(f)) return false;
  if (f.msgid == kHeartbeat) {
    Heartbeat hb;
    decode(f, hb);
    // A peer (another onboard computer) or a component that is not a flight controller.
    if (hb.type == kMavTypeOnboardController || hb.autopilot == kMavAutopilotInvalid) return false;
  }
  check_reboot(f, now_ns);
  switch (f.msgid) {
    case kHeartbeat: {
      Heartbeat hb;
      decode(f, hb);
      snapshot_.heartbeat = hb;
      snapshot_.have_heartbeat = true;
      snapshot_.heartbeat_rx_ns = now_ns;
      snapshot_.autopilot_sysid = f.sysid;
      snapshot_.autopilot_compid = f.compid;
      return true;
    }
    case kOdometry: {
      Odometry o;
      decode(f, o);
      // Covariances are not checked: NaN in their first element is the specification's
      // "unknown" (PX4 sends it so).
      if (!finite(o.x) || !finite(o.y) || !finite(o.z) || !finite(o.q) || !finite(o.vx) ||
          !finite(o.vy) || !finite(o.vz) || !finite(o.rollspeed) || !finite(o.pitchspeed) ||
          !finite(o.yawspeed)) {
        nonfinite(now_ns);
        return false;
      }
      if (o.frame_id != kMavFrameLocalNed && o.frame_id != kMavFrameLocalFrd) {
        ++snapshot_.unsupported_frame;
        return false;
      }
      const Eigen::Quaterniond q = Eigen::Quaterniond(o.q[0], o.q[1], o.q[2], o.q[3]).normalized();
      Eigen::Vector3d v(o.vx, o.vy, o.vz);
      if (o.child_frame_id == kMavFrameBodyFrd) {
        v = q * v;  // body FRD -> local NED (PX4 sends the velocity in the body frame)
      } else if (o.child_frame_id != kMavFrameLocalNed && o.child_frame_id != kMavFrameLocalFrd) {
        ++snapshot_.unsupported_frame;
        return false;
      }
      boot_time(o.time_usec, true, now_ns);
      have_odometry_ = true;
      odometry_rx_ns_ = now_ns;
      publish_state({o.x, o.y, o.z}, v, q, {o.rollspeed, o.pitchspeed, o.yawspeed}, o.time_usec,
                    now_ns);
      return false;
    }
    case kAttitudeQuaternion: {
      AttitudeQuaternion a;
      decode(f, a);
      if (!finite(a.q1) || !finite(a.q2) || !finite(a.q3) || !finite(a.q4) ||
          !finite(a.rollspeed) || !finite(a.pitchspeed) || !finite(a.yawspeed) ||
          !finite(a.repr_offset_q)) {
        nonfinite(now_ns);
        return false;
      }
      boot_time(static_cast<std::uint64_t>(a.time_boot_ms) * 1000, false, now_ns);
      attitude_ = a;
      have_attitude_ = true;
      return false;
    }
    case kLocalPositionNed: {
      LocalPositionNed l;
      decode(f, l);
      if (!finite(l.x) || !finite(l.y) || !finite(l.z) || !finite(l.vx) || !finite(l.vy) ||
          !finite(l.vz)) {
        nonfinite(now_ns);
        return false;
      }
      boot_time(static_cast<std::uint64_t>(l.time_boot_ms) * 1000, false, now_ns);
      const bool odometry_streams =
          have_odometry_ && now_ns - odometry_rx_ns_ < settings_.odometry_preferred_ns;
      if (odometry_streams || !have_attitude_) return false;
      const Eigen::Quaterniond q =
          Eigen::Quaterniond(attitude_.q1, attitude_.q2, attitude_.q3, attitude_.q4).normalized();
      publish_state({l.x, l.y, l.z}, {l.vx, l.vy, l.vz}, q,
                    {attitude_.rollspeed, attitude_.pitchspeed, attitude_.yawspeed},
                    static_cast<std::uint64_t>(l.time_boot_ms) * 1000, now_ns);
      return false;
    }
    default: return false;
  }
}

BrakeReason check_safety(const SafetyInputs& in, const SafetySettings& s) {
  const LinkSnapshot& link = *in.link;
  if (!link.have_heartbeat) return BrakeReason::kNoLink;
  if (in.now_mono_ns - link.heartbeat_rx_ns > s.link_timeout_ns) return BrakeReason::kLinkLost;
  if (link.reboots > 0 && in.now_mono_ns - link.reboot_rx_ns < s.reboot_hold_ns)
    return BrakeReason::kReboot;
  if (link.nonfinite_pending) return BrakeReason::kNonFinite;
  if (!link.have_state) return BrakeReason::kNoState;
  if (in.now_mono_ns - link.state_rx_ns > s.state_timeout_ns) return BrakeReason::kStaleState;
  if (in.depth_connected &&
      (in.depth == nullptr || in.release_ns - in.depth->capture_ns > s.depth_timeout_ns))
    return BrakeReason::kNoDepth;
  if (in.command == nullptr) return BrakeReason::kNoCommand;
  if (in.release_ns - in.command->t_ns > s.command_timeout_ns) return BrakeReason::kStaleCommand;
  if (in.command->source != msg::CommandSource::kMpc) return BrakeReason::kPlannerBrake;
  return BrakeReason::kNone;
}

SetPositionTargetLocalNed position_setpoint(const msg::AccelerationCommand& command,
                                            const Eigen::Vector3d* plan_position_m,
                                            const Eigen::Vector3d* plan_velocity_mps,
                                            double gravity_mps2) {
  SetPositionTargetLocalNed sp;
  sp.coordinate_frame = kMavFrameLocalNed;
  sp.type_mask = kIgnoreYawRate;
  const Eigen::Vector3d a = px4_accel_from_thrust_accel(command.accel_mps2, gravity_mps2);
  sp.afx = static_cast<float>(a.x());
  sp.afy = static_cast<float>(a.y());
  sp.afz = static_cast<float>(a.z());
  sp.yaw = static_cast<float>(yaw_ned_from_enu(command.yaw_rad));
  if (plan_position_m != nullptr) {
    const Eigen::Vector3d p = ned_from_enu(*plan_position_m);
    sp.x = static_cast<float>(p.x());
    sp.y = static_cast<float>(p.y());
    sp.z = static_cast<float>(p.z());
  } else {
    sp.type_mask |= kIgnorePosition;
  }
  if (plan_velocity_mps != nullptr) {
    const Eigen::Vector3d v = ned_from_enu(*plan_velocity_mps);
    sp.vx = static_cast<float>(v.x());
    sp.vy = static_cast<float>(v.y());
    sp.vz = static_cast<float>(v.z());
  } else {
    sp.type_mask |= kIgnoreVelocity;
  }
  return sp;
}

SetPositionTargetLocalNed brake_position_setpoint(double yaw_enu_rad) {
  SetPositionTargetLocalNed sp;
  sp.coordinate_frame = kMavFrameLocalNed;
  sp.type_mask = kIgnorePosition | kIgnoreAcceleration | kIgnoreYawRate;
  sp.vx = sp.vy = sp.vz = 0.0f;
  sp.yaw = static_cast<float>(yaw_ned_from_enu(yaw_enu_rad));
  return sp;
}

SetAttitudeTarget attitude_setpoint(const Eigen::Vector3d& accel_enu_mps2, double yaw_enu_rad,
                                    const AttitudeTargetSettings& s) {
  const AttitudeThrust at = attitude_thrust_from_accel(accel_enu_mps2, yaw_enu_rad, s);
  const Eigen::Quaterniond q = ned_frd_from_enu_flu(at.attitude_enu_flu);
  SetAttitudeTarget m;
  m.q = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()),
         static_cast<float>(q.z())};
  m.thrust = static_cast<float>(at.thrust_normalized);
  m.type_mask = 0x07;  // body rates ignored: attitude + thrust only
  return m;
}

Eigen::Vector3d brake_accel(const Eigen::Vector3d& velocity_enu_mps, double kp_per_s,
                            double gravity_mps2) {
  Eigen::Vector3d a = -kp_per_s * velocity_enu_mps + Eigen::Vector3d(0, 0, gravity_mps2);
  const double xy = a.head<2>().norm();
  if (xy > 10.0) a.head<2>() *= 10.0 / xy;
  a.z() = std::clamp(a.z(), 5.0, 15.0);
  return a;
}

}  // namespace kestrel::mavlink
