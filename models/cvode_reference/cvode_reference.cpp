#include "models/cvode_reference/cvode_reference.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace kestrel::models {

// ---- CvodeIntegrator ------------------------------------------------------------------

struct CvodeIntegrator::Impl {
  int n = 0;
  Rhs rhs;
  CvodeTolerances tol;
  SUNContext context = nullptr;
  N_Vector y = nullptr;
  SUNMatrix matrix = nullptr;
  SUNLinearSolver solver = nullptr;
  void* cvode = nullptr;
  bool initialised = false;
  double t = 0.0;
  long steps_before_reset = 0;

  static int callback(realtype t_s, N_Vector y_in, N_Vector ydot, void* user) {
    auto* self = static_cast<Impl*>(user);
    self->rhs(t_s, N_VGetArrayPointer(y_in), N_VGetArrayPointer(ydot));
    for (int i = 0; i < self->n; ++i)
      if (!std::isfinite(N_VGetArrayPointer(ydot)[i])) return 1;  // recoverable: CVODE cuts h
    return 0;
  }
  void check(int flag, const char* what) const {
    if (flag < 0)
      throw std::runtime_error(std::string("CVODE: ") + what + " failed (flag " +
                               std::to_string(flag) + ")");
  }
  long steps() const {
    long nst = 0;
    if (cvode) CVodeGetNumSteps(cvode, &nst);
    return nst;
  }
};

CvodeIntegrator::CvodeIntegrator(int dimension, Rhs rhs, CvodeTolerances tolerances)
    : impl_(std::make_unique<Impl>()) {
  if (dimension < 1) throw std::invalid_argument("CvodeIntegrator: dimension must be >= 1");
  Impl& m = *impl_;
  m.n = dimension;
  m.rhs = std::move(rhs);
  m.tol = tolerances;
  m.check(SUNContext_Create(nullptr, &m.context), "SUNContext_Create");
  m.y = N_VNew_Serial(dimension, m.context);
  m.matrix = SUNDenseMatrix(dimension, dimension, m.context);
  m.solver = SUNLinSol_Dense(m.y, m.matrix, m.context);
  // Adams-Moulton: the ODEs are smooth and non-stiff between switches, and Adams reaches
  // order 12, so the tight tolerance costs few steps.
  m.cvode = CVodeCreate(CV_ADAMS, m.context);
  if (!m.y || !m.matrix || !m.solver || !m.cvode)
    throw std::runtime_error("CVODE: allocation failed");
}

CvodeIntegrator::~CvodeIntegrator() {
  Impl& m = *impl_;
  if (m.cvode) CVodeFree(&m.cvode);
  if (m.solver) SUNLinSolFree(m.solver);
  if (m.matrix) SUNMatDestroy(m.matrix);
  if (m.y) N_VDestroy(m.y);
  if (m.context) SUNContext_Free(&m.context);
}

void CvodeIntegrator::reset(double t0_s, const double* x0) {
  Impl& m = *impl_;
  std::copy(x0, x0 + m.n, N_VGetArrayPointer(m.y));
  if (!m.initialised) {
    m.check(CVodeInit(m.cvode, &Impl::callback, t0_s, m.y), "CVodeInit");
    m.check(CVodeSStolerances(m.cvode, m.tol.relative, m.tol.absolute), "CVodeSStolerances");
    m.check(CVodeSetUserData(m.cvode, &m), "CVodeSetUserData");
    m.check(CVodeSetLinearSolver(m.cvode, m.solver, m.matrix), "CVodeSetLinearSolver");
    m.check(CVodeSetMaxNumSteps(m.cvode, 100000), "CVodeSetMaxNumSteps");
    m.initialised = true;
  } else {
    m.steps_before_reset += m.steps();
    m.check(CVodeReInit(m.cvode, t0_s, m.y), "CVodeReInit");
  }
  m.t = t0_s;
}

void CvodeIntegrator::advance_to(double t_end_s, double* x_out) {
  Impl& m = *impl_;
  if (!m.initialised) throw std::logic_error("CvodeIntegrator: advance_to() before reset()");
  if (t_end_s > m.t) {
    m.check(CVodeSetStopTime(m.cvode, t_end_s), "CVodeSetStopTime");
    realtype t_reached = m.t;
    while (t_reached < t_end_s) {
      const int flag = CVode(m.cvode, t_end_s, m.y, &t_reached, CV_NORMAL);
      m.check(flag, "CVode");
      if (flag == CV_TSTOP_RETURN) break;
    }
    m.t = t_end_s;
  }
  std::copy(N_VGetArrayPointer(m.y), N_VGetArrayPointer(m.y) + m.n, x_out);
}

long CvodeIntegrator::steps_taken() const { return impl_->steps_before_reset + impl_->steps(); }

// ---- point mass -----------------------------------------------------------------------

std::vector<State> cvode_point_mass_trajectory(const State& x0, const std::vector<Input>& inputs,
                                               double dt_s, const PointMassParams& params,
                                               CvodeTolerances tolerances) {
  Input held = Input::Zero();
  CvodeIntegrator cvode(
      kStateDim,
      [&](double, const double* x, double* dxdt) {
        const State dx = point_mass_derivative(Eigen::Map<const State>(x), held, params);
        Eigen::Map<State> out(dxdt);
        out = dx;
      },
      tolerances);
  std::vector<State> out;
  out.reserve(inputs.size() + 1);
  out.push_back(x0);
  State x = x0;
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    held = inputs[k];
    // Times computed from k, never accumulated: both integrators switch at the same t.
    cvode.reset(static_cast<double>(k) * dt_s, x.data());
    cvode.advance_to(static_cast<double>(k + 1) * dt_s, x.data());
    out.push_back(x);
  }
  return out;
}

std::vector<State> rk4_point_mass_trajectory(const State& x0, const std::vector<Input>& inputs,
                                             double dt_s, int substeps,
                                             const PointMassParams& params) {
  std::vector<State> out;
  out.reserve(inputs.size() + 1);
  out.push_back(x0);
  State x = x0;
  for (const Input& u : inputs) {
    x = rk4_step(x, u, dt_s, substeps, params);
    out.push_back(x);
  }
  return out;
}

double StateGroupErrors::largest() const {
  return std::max({position_m, velocity_mps, acceleration_mps2, yaw_rad});
}

bool StateGroupErrors::within(const StateGroupErrors& b) const {
  // Written so that a NaN error fails.
  return position_m <= b.position_m && velocity_mps <= b.velocity_mps &&
         acceleration_mps2 <= b.acceleration_mps2 && yaw_rad <= b.yaw_rad;
}

StateGroupErrors max_group_errors(const std::vector<State>& a, const std::vector<State>& b) {
  if (a.size() != b.size())
    throw std::invalid_argument("max_group_errors: trajectories differ in length");
  StateGroupErrors e;
  auto upd = [](double& m, double v) { m = std::isnan(v) || std::isnan(m) ? NAN : std::max(m, v); };
  for (std::size_t k = 0; k < a.size(); ++k) {
    const State d = (a[k] - b[k]).cwiseAbs();
    upd(e.position_m, d.segment<3>(kPx).maxCoeff());
    upd(e.yaw_rad, d(kYaw));
    upd(e.velocity_mps, d.segment<3>(kVx).maxCoeff());
    upd(e.acceleration_mps2, d.segment<3>(kAx).maxCoeff());
  }
  return e;
}

State hover_state(const PointMassParams& params, double forward_mps) {
  State x = State::Zero();
  x(kVx) = forward_mps;
  x(kAz) = params.gravity_mps2;
  return x;
}

std::vector<Input> step_input_sequence(double horizon_s, double dt_s, double gravity_mps2) {
  const int n = static_cast<int>(std::lround(horizon_s / dt_s));
  std::vector<Input> out(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const bool first_half = k < n / 2;
    out[static_cast<std::size_t>(k)] = first_half ? Input(4.0, -3.0, gravity_mps2 + 3.0, 1.0)
                                                  : Input(-6.0, 5.0, gravity_mps2 - 4.0, -0.5);
  }
  return out;
}

std::vector<Input> random_input_sequence(double duration_s, double dt_s, std::uint64_t seed) {
  const int n = static_cast<int>(std::lround(duration_s / dt_s));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> horizontal(-7.0, 7.0), vertical(5.0, 15.0),
      yaw(-M_PI, M_PI);
  std::vector<Input> out(static_cast<std::size_t>(n));
  for (auto& u : out) {
    // Evaluation order fixed (not inside one expression) so every compiler draws alike.
    const double ax = horizontal(rng);
    const double ay = horizontal(rng);
    const double az = vertical(rng);
    const double psi = yaw(rng);
    u = Input(ax, ay, az, psi);
  }
  return out;
}

double log_log_slope(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = std::min(x.size(), y.size());
  if (n < 2) return NAN;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double lx = std::log(x[i]), ly = std::log(y[i]);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
  }
  const double dn = static_cast<double>(n);
  return (dn * sxy - sx * sy) / (dn * sxx - sx * sx);
}

OrderFit observed_order(const State& x0, const std::vector<Input>& inputs, double dt_s,
                        const PointMassParams& params) {
  const std::vector<State> reference = cvode_point_mass_trajectory(x0, inputs, dt_s, params);
  OrderFit fit;
  for (int substeps : {1, 2, 4, 8}) {
    const std::vector<State> rk4 = rk4_point_mass_trajectory(x0, inputs, dt_s, substeps, params);
    fit.step_sizes_s.push_back(dt_s / substeps);
    fit.errors.push_back(max_group_errors(rk4, reference).largest());
  }
  fit.slope = log_log_slope(fit.step_sizes_s, fit.errors);
  return fit;
}

// ---- model check ----------------------------------------------------------------------

ModelCheckBounds model_check_bounds(bool drag) {
  // Measured at dt = 0.033 s, 1 sub-step (docs/models.md), times ~3, rounded up.
  ModelCheckBounds b;
  if (!drag) {
    b.horizon_1s = {3e-5, 5e-4, 8e-3, 3e-5};  // measured 9.8e-6, 1.6e-4, 2.5e-3, 7.2e-6
    b.random_10s = {3e-5, 5e-4, 7e-3, 4e-5};  // measured 9.1e-6, 1.4e-4, 2.3e-3, 1.3e-5
  } else {
    b.horizon_1s = {3e-5, 5e-4, 8e-3, 3e-5};    // measured 8.4e-6, 1.6e-4, 2.5e-3, 7.2e-6
    b.random_10s = {1.5e-3, 8e-4, 7e-3, 4e-5};  // measured 4.8e-4, 2.4e-4, 2.3e-3, 1.3e-5
  }
  return b;
}

StateGroupErrors scale_bound(const StateGroupErrors& ref, double h_s, double floor) {
  const double s = std::pow(h_s / 0.033, 4.0);
  auto f = [&](double v) { return std::max(v * s, floor); };
  return {f(ref.position_m), f(ref.velocity_mps), f(ref.acceleration_mps2), f(ref.yaw_rad)};
}

ModelCheckResult run_model_check(const ModelCheckConfig& config, const PointMassParams& params_in) {
  if (!(config.dt_s > 0) || !std::isfinite(config.dt_s))
    throw std::invalid_argument("dt must be > 0");
  if (config.substeps < 1) throw std::invalid_argument("substeps must be >= 1");
  if (!(config.horizon_s >= config.dt_s) || !(config.random_duration_s >= config.dt_s))
    throw std::invalid_argument("durations must be >= dt");
  PointMassParams params = params_in;
  if (!config.drag) params.drag_per_s.setZero();
  if (config.drag && !params.drag_enabled())
    throw std::invalid_argument("drag requested but drag_per_s is zero");

  ModelCheckResult result;
  result.config = config;
  const ModelCheckBounds bounds = model_check_bounds(config.drag);
  const double h = config.dt_s / config.substeps;
  const State x0 = hover_state(params, 5.0);

  const std::vector<Input> steps =
      step_input_sequence(config.horizon_s, config.dt_s, params.gravity_mps2);
  const std::vector<Input> random =
      random_input_sequence(config.random_duration_s, config.dt_s, config.seed);
  struct Scenario {
    const char* name;
    const std::vector<Input>* inputs;
    StateGroupErrors bound;
  };
  const Scenario scenarios[] = {
      {"horizon 1 s, steps", &steps, scale_bound(bounds.horizon_1s, h, bounds.floor)},
      {"random 10 s", &random, scale_bound(bounds.random_10s, h, bounds.floor)},
  };
  result.pass = true;
  for (const Scenario& s : scenarios) {
    ModelCheckRow row;
    row.scenario = s.name;
    row.error = max_group_errors(
        rk4_point_mass_trajectory(x0, *s.inputs, config.dt_s, config.substeps, params),
        cvode_point_mass_trajectory(x0, *s.inputs, config.dt_s, params));
    row.bound = s.bound;
    row.pass = row.error.within(row.bound);
    result.pass = result.pass && row.pass;
    result.rows.push_back(row);
  }
  result.order = observed_order(x0, steps, config.dt_s, params);
  result.order_pass =
      result.order.slope >= bounds.order_min && result.order.slope <= bounds.order_max;
  result.pass = result.pass && result.order_pass;
  return result;
}

}  // namespace kestrel::models
