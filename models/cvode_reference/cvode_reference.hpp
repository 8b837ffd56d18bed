#pragma once
// SUNDIALS CVODE as the independent reference for our RK4 models.
//
// CvodeIntegrator wraps CVODE (SUNDIALS 6.4: every object is created in a SUNContext)
// for dx/dt = rhs(t, x): Adams-Moulton, Newton iteration with a dense linear solver,
// tolerances rtol 1e-10 / atol 1e-12 unless told. Inputs are piecewise constant, so the
// right-hand side jumps at every switch: the caller restarts the integrator there
// (reset()), and advance_to() stops exactly at the switch (CVodeSetStopTime), so CVODE's
// multistep history never straddles a discontinuity.
//
// On top of it, the point-mass comparison used by tests/models and `kestrel model-check`:
// RK4 (models/point_mass) vs CVODE over an input sequence, the max error per state group
// (position, velocity, acceleration, yaw) and the observed order of convergence (the
// least-squares slope of log error against log step size).
//
// Not real-time: allocates, and is meant for tests and offline checks only.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "models/point_mass/point_mass.hpp"

namespace kestrel::models {

struct CvodeTolerances {
  double relative = 1e-10;
  double absolute = 1e-12;
};

class CvodeIntegrator {
 public:
  using Rhs = std::function<void(double t_s, const double* x, double* dxdt)>;
  CvodeIntegrator(int dimension, Rhs rhs, CvodeTolerances tolerances = {});
  ~CvodeIntegrator();
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  // (Re)starts at (t0, x0). Call at every input switch.
  void reset(double t0_s, const double* x0);
  // Integrates from the current time to exactly t_end_s and writes x(t_end_s).
  // Throws std::runtime_error with CVODE's flag on failure.
  void advance_to(double t_end_s, double* x_out);
  // Internal CVODE steps taken since construction (for reports).
  long steps_taken() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---- point mass: RK4 vs CVODE ---------------------------------------------------------

// inputs[k] is held on [k dt, (k+1) dt). Both return N+1 states at t = 0, dt, ..., N dt.
std::vector<State> cvode_point_mass_trajectory(const State& x0, const std::vector<Input>& inputs,
                                               double dt_s, const PointMassParams& params,
                                               CvodeTolerances tolerances = {});
std::vector<State> rk4_point_mass_trajectory(const State& x0, const std::vector<Input>& inputs,
                                             double dt_s, int substeps,
                                             const PointMassParams& params);

struct StateGroupErrors {
  double position_m = 0.0;
  double velocity_mps = 0.0;
  double acceleration_mps2 = 0.0;
  double yaw_rad = 0.0;
  double largest() const;
  bool within(const StateGroupErrors& bound) const;
};
// Max absolute error per group over all samples (the two trajectories have equal length).
StateGroupErrors max_group_errors(const std::vector<State>& a, const std::vector<State>& b);

// Hover at the origin with speed `forward_mps` along x: a = (0, 0, g).
State hover_state(const PointMassParams& params, double forward_mps = 0.0);
// The deterministic 1 s manoeuvre: two commanded steps inside the bounds (lateral, up,
// then the other way down) with yaw steps, held 0.5 s each.
std::vector<Input> step_input_sequence(double horizon_s, double dt_s, double gravity_mps2);
// A new input every step, uniform within the command bounds (|a_x|, |a_y| <= 7 so
// |a_xy| <= 10; a_z in [5, 15]; yaw_cmd in [-pi, pi]), from a seeded generator.
std::vector<Input> random_input_sequence(double duration_s, double dt_s, std::uint64_t seed);

struct OrderFit {
  std::vector<double> step_sizes_s;  // RK4 sub-step h
  std::vector<double> errors;        // largest group error at that h
  double slope = 0.0;                // least-squares d log(error) / d log(h)
};
// RK4 with h = dt / 1, 2, 4, 8 over `inputs` against one CVODE trajectory.
OrderFit observed_order(const State& x0, const std::vector<Input>& inputs, double dt_s,
                        const PointMassParams& params);
// Least-squares slope of log(y) over log(x).
double log_log_slope(const std::vector<double>& x, const std::vector<double>& y);

// ---- the model check (tests/models and `kestrel model-check`) -------------------------

// Stated bounds on RK4's max error vs CVODE. They scale with the sub-step h = dt/substeps
// as h^4 (RK4's global order), calibrated at the reference dt = 0.033 s, 1 sub-step,
// with a margin of about 3x over the value measured on this machine (docs/models.md),
// plus a floor for CVODE's own error. The order must come out within [3.5, 4.5].
struct ModelCheckBounds {
  StateGroupErrors horizon_1s;  // at h = 0.033 s
  StateGroupErrors random_10s;  // at h = 0.033 s
  double floor = 1e-8;          // below this an error is CVODE's, not RK4's
  double order_min = 3.5;
  double order_max = 4.5;
};
ModelCheckBounds model_check_bounds(bool drag);
StateGroupErrors scale_bound(const StateGroupErrors& at_reference, double h_s, double floor);

struct ModelCheckConfig {
  double dt_s = 0.033;
  int substeps = 1;
  bool drag = false;
  double horizon_s = 1.0;
  double random_duration_s = 10.0;
  std::uint64_t seed = 1;
};

struct ModelCheckRow {
  std::string scenario;
  StateGroupErrors error;
  StateGroupErrors bound;
  bool pass = false;
};

struct ModelCheckResult {
  ModelCheckConfig config;
  std::vector<ModelCheckRow> rows;
  OrderFit order;
  bool order_pass = false;
  bool pass = false;
};

// `params` gives the model (its drag_per_s is used when config.drag, ignored otherwise).
// Throws std::invalid_argument on a non-positive dt / substeps / duration.
ModelCheckResult run_model_check(const ModelCheckConfig& config, const PointMassParams& params);

}  // namespace kestrel::models
