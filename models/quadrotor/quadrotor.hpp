#pragma once
// The simulated quadrotor plant: what the dynamics plugin integrates and the MPC flies.
// It is NOT the MPC's model (models/point_mass), so a controller is not tested only on
// its own assumptions.
//
// Frames: world ENU (z up), body FLU (x forward, y left, z up), ROS REP-103; R = R(q)
// rotates body -> world; z_b = R e_z is the thrust axis. Per unit mass (specific forces).
//
// State x = [p (3, m), v (3, m/s), q (4, w x y z), T (1, m/s^2)]:
//   p' = v
//   v' = T z_b - g e_z - R D R^T (v - w)              (linear rotor drag on the air speed)
//   q' = 1/2 q (x) (0, omega),  omega = Log(q^-1 q_target) / tau_attitude   (body, rad/s)
//   T' = (T_target - T) / tau_thrust
// where w is the wind (steady + Ornstein-Uhlenbeck gusts, seeded, held per sub-step) and
// the target comes from the command that is in effect (the command given latency_s
// earlier): the commanded specific thrust a_c (world, gravity included: hover
// (0, 0, g)) is tilt-limited (keeping a_z, shrinking a_xy to the tilt_max_rad cone; a_z
// <= 0 gives the cone edge at minimum thrust), its thrust clamped to
// [min_thrust_to_weight, thrust_to_weight] * g, and the target attitude has z_b along it
// and body x in the commanded yaw's vertical plane.
//
// Integration: classic RK4, fixed sub-step substep_s (2 ms); a sub-step also ends where a
// delayed command takes effect, so the latency is exact, not rounded to the sub-step.
// Real-time: the command-latency ring is allocated in the constructor; reset(), command()
// and advance_to() never allocate, lock or do I/O.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "executive/base/params.hpp"
#include "executive/base/time.hpp"

namespace kestrel::models {

struct QuadrotorParams {
  double mass_kg = 0.73;
  double gravity_mps2 = 9.81;
  double thrust_to_weight = 2.9;
  double min_thrust_to_weight = 0.05;
  double tau_attitude_s = 0.06;
  double tau_thrust_s = 0.03;
  double tilt_max_rad = 1.047;
  Eigen::Vector3d drag_per_s{0.35, 0.35, 0.10};
  double latency_s = 0.02;
  double substep_s = 0.002;
  bool wind_enabled = false;
  Eigen::Vector3d wind_mean_mps = Eigen::Vector3d::Zero();
  double gust_sigma_mps = 0.5;
  double gust_tau_s = 2.0;
};

// The shipped defaults (models/params/quadrotor.yaml, compiled in).
const char* quadrotor_default_yaml();
// From a Params map holding every key of quadrotor.yaml (e.g. the dynamics plugin's
// `plant:` child). Throws ConfigError naming the key on a bad value.
QuadrotorParams load_quadrotor_params(const Params& params);
// The shipped defaults overlaid by `yaml_text` (strict: unknown keys are errors).
QuadrotorParams load_quadrotor_params(const std::string& yaml_text = "",
                                      const std::string& source = "<quadrotor>");

struct QuadrotorCommand {
  Eigen::Vector3d accel_mps2{0.0, 0.0, 9.81};  // world specific thrust incl. gravity compensation
  double yaw_rad = 0.0;
};

struct QuadrotorState {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();   // body -> world
  double thrust_mps2 = 9.81;                                         // along z_b
  Eigen::Vector3d angular_velocity_radps = Eigen::Vector3d::Zero();  // body frame
  // Derived: world specific thrust T z_b, and yaw of the body x axis.
  Eigen::Vector3d thrust_accel_mps2() const {
    return thrust_mps2 * (orientation * Eigen::Vector3d::UnitZ());
  }
  double yaw_rad() const;
};

// ---- the ODE, public so tests integrate exactly it with CVODE -------------------------
constexpr int kPlantDim = 11;
using PlantVector = Eigen::Matrix<double, kPlantDim, 1>;  // p, v, q (w x y z), T
struct PlantTarget {
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();
  double thrust_mps2 = 9.81;
};
// The limited target a command asks for (tilt cone, thrust limits). `command` must be finite.
PlantTarget plant_target(const QuadrotorCommand& command, const QuadrotorParams& params);
// x' for the target held and the wind w (world, m/s).
PlantVector plant_derivative(const PlantVector& x, const PlantTarget& target,
                             const Eigen::Vector3d& wind_mps, const QuadrotorParams& params);
// omega = Log(q^-1 q_target) / tau (body, rad/s), the shorter way round.
Eigen::Vector3d attitude_rate(const Eigen::Quaterniond& q, const Eigen::Quaterniond& target,
                              double tau_s);
PlantVector to_vector(const QuadrotorState& s);
QuadrotorState from_vector(const PlantVector& x, const PlantTarget& target,
                           const QuadrotorParams& params);

class QuadrotorPlant {
 public:
  // Allocates the latency ring. `seed` drives the gusts (unused when wind is off).
  explicit QuadrotorPlant(const QuadrotorParams& params, std::uint64_t seed = 0);

  // At rest at `position_m`, level with yaw `yaw_rad`, hovering (T = g), at time t_ns;
  // the command in effect is hover at that yaw; pending commands are dropped.
  void reset(Nanoseconds t_ns, const Eigen::Vector3d& position_m, double yaw_rad);
  // A command given at t_ns takes effect at t_ns + latency. Commands closer together
  // than one sub-step replace each other (so the ring never overflows). A non-finite
  // command is ignored (the caller validates; the plant never integrates NaN).
  void command(Nanoseconds t_ns, const QuadrotorCommand& command);
  // Integrates to t_ns (no-op when t_ns <= time_ns()).
  void advance_to(Nanoseconds t_ns);

  Nanoseconds time_ns() const { return t_ns_; }
  QuadrotorState state() const;
  const QuadrotorCommand& command_in_effect() const { return applied_; }
  Eigen::Vector3d wind_mps() const { return wind_; }
  const QuadrotorParams& params() const { return params_; }
  std::size_t latency_ring_capacity() const { return ring_.size(); }

 private:
  struct Pending {
    Nanoseconds effective_ns = 0;
    QuadrotorCommand command;
  };
  void apply_due_commands();
  void update_wind(double h_s);

  QuadrotorParams params_;
  Nanoseconds latency_ns_ = 0;
  Nanoseconds substep_ns_ = 0;
  std::vector<Pending> ring_;  // circular, fixed capacity
  std::size_t head_ = 0, count_ = 0;
  QuadrotorCommand applied_;
  PlantTarget target_;
  PlantVector x_ = PlantVector::Zero();
  Nanoseconds t_ns_ = 0;
  Eigen::Vector3d gust_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d wind_ = Eigen::Vector3d::Zero();
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace kestrel::models
