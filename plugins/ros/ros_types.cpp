#include "plugins/ros/ros_types.hpp"

#include <cmath>

namespace kestrel::ros {

bool CameraIntrinsics::finite() const {
  return std::isfinite(fx_px) && std::isfinite(fy_px) && std::isfinite(cx_px) &&
         std::isfinite(cy_px) && fx_px > 0.0 && fy_px > 0.0 && width_px > 0 && height_px > 0;
}

bool CameraIntrinsics::matches(const CameraIntrinsics& o, double tolerance_px) const {
  return width_px == o.width_px && height_px == o.height_px &&
         std::abs(fx_px - o.fx_px) <= tolerance_px && std::abs(fy_px - o.fy_px) <= tolerance_px &&
         std::abs(cx_px - o.cx_px) <= tolerance_px && std::abs(cy_px - o.cy_px) <= tolerance_px;
}

bool OdometrySample::finite() const {
  return position_m.allFinite() && orientation.coeffs().allFinite() && velocity_mps.allFinite() &&
         angular_velocity_radps.allFinite() && orientation.norm() > 0.5;
}

double yaw_of(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  return std::atan2(r(1, 0), r(0, 0));
}

Setpoint track_setpoint(const msg::AccelerationCommand& command,
                        const msg::PredictedHorizon& horizon) {
  Setpoint s;
  s.kind = SetpointKind::kTrack;
  s.type_mask = kTrackTypeMask;
  const int i = horizon.steps >= 1 ? 1 : 0;
  s.position_m = horizon.position_m[i];
  s.velocity_mps = horizon.velocity_mps[i];
  s.acceleration_mps2 = command.accel_mps2 - Eigen::Vector3d(0, 0, msg::kGravity_mps2);
  s.yaw_rad = command.yaw_rad;
  return s;
}

Setpoint brake_setpoint(double yaw_rad) {
  Setpoint s;
  s.kind = SetpointKind::kBrake;
  s.type_mask = kBrakeTypeMask;
  s.yaw_rad = std::isfinite(yaw_rad) ? yaw_rad : 0.0;
  return s;
}

const char* to_string(BrakeReason reason) {
  switch (reason) {
    case BrakeReason::kNone: return "none";
    case BrakeReason::kNoOdometry: return "no_odometry";
    case BrakeReason::kStaleOdometry: return "stale_odometry";
    case BrakeReason::kNoDepth: return "no_depth";
    case BrakeReason::kStaleDepth: return "stale_depth";
    case BrakeReason::kSilentPlanner: return "silent_planner";
    case BrakeReason::kPlannerBrake: return "planner_brake";
    case BrakeReason::kBadCommand: return "bad_command";
    case BrakeReason::kCount: break;
  }
  return "unknown";
}

Setpoint decide_setpoint(const SetpointInputs& in, const SafetyLimits& limits,
                         BrakeReason* reason) {
  BrakeReason r = BrakeReason::kNone;
  if (in.odometry_age_ns < 0) {
    r = BrakeReason::kNoOdometry;
  } else if (in.odometry_age_ns > limits.odometry_timeout_ns) {
    r = BrakeReason::kStaleOdometry;
  } else if (in.depth_age_ns < 0) {
    r = BrakeReason::kNoDepth;
  } else if (in.depth_age_ns > limits.depth_timeout_ns) {
    r = BrakeReason::kStaleDepth;
  } else if (in.command == nullptr || in.horizon == nullptr || in.command_age_ns < 0 ||
             in.command_age_ns > limits.command_timeout_ns) {
    r = BrakeReason::kSilentPlanner;
  } else if (in.command->source != msg::CommandSource::kMpc) {
    r = BrakeReason::kPlannerBrake;
  }
  if (r == BrakeReason::kNone) {
    const Setpoint s = track_setpoint(*in.command, *in.horizon);
    if (s.position_m.allFinite() && s.velocity_mps.allFinite() && s.acceleration_mps2.allFinite() &&
        std::isfinite(s.yaw_rad)) {
      *reason = BrakeReason::kNone;
      return s;
    }
    r = BrakeReason::kBadCommand;
  }
  *reason = r;
  return brake_setpoint(in.hold_yaw_rad);
}

bool depth_encoding_of(const std::string& e, msg::DepthEncoding* encoding, double* scale_m) {
  if (e == "16UC1" || e == "mono16") {
    *encoding = msg::DepthEncoding::kU16;
    *scale_m = 0.001;
    return true;
  }
  if (e == "32FC1") {
    *encoding = msg::DepthEncoding::kF32;
    *scale_m = 1.0;
    return true;
  }
  return false;
}

}  // namespace kestrel::ros
