#include "plugins/mpc/condensed_nlp.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include "executive/base/error.hpp"
#include "plugins/mpc/stage_hessian.hpp"

namespace kestrel::mpc {
namespace {

using models::State;
constexpr double kInf = 1e19;            // Ipopt's "no bound"
constexpr double kSoftplusCutoff = -40;  // softplus(-40) = 4e-18: term dropped below this

// softplus(z) = log(1 + e^z) without overflow, and its derivative sigmoid(z), from one
// exponential: e^-|z| serves both (the same bits as computing each on its own).
double softplus_from(double z, double e) { return z > 0 ? z + std::log1p(e) : std::log1p(e); }
double sigmoid_from(double z, double e) { return z >= 0 ? 1.0 / (1.0 + e) : e / (1.0 + e); }
double exp_minus_abs(double z) { return std::exp(z > 0 ? -z : z); }

// State rows of one input: a_cmd_x drives p_x, v_x, a_x; yaw_cmd drives yaw.
constexpr int kGroup[models::kStateDim] = {0, 1, 2, 3, 0, 1, 2, 0, 1, 2};

}  // namespace

int CondensedMpcNlp::input_of(int state_index) { return kGroup[state_index]; }

CondensedMpcNlp::CondensedMpcNlp(const MpcSettings& settings) : settings_(settings) {
  n_stages_ = settings.stages();
  if (n_stages_ < 2 || n_stages_ > kMaxStages)
    throw ConfigError("mpc: horizon_s / dt_s gives N = " + std::to_string(n_stages_) +
                      " stages; must be in [2, " + std::to_string(kMaxStages) + "]");
  if (settings.model.drag_enabled())
    throw ConfigError(
        "mpc: the condensed NLP needs the affine point-mass model; drag_enabled must be false "
        "in models/params/point_mass.yaml (the reference configuration flies without drag)");
  block_ = std::clamp(settings.input_block_steps, 1, n_stages_);
  n_blocks_ = (n_stages_ + block_ - 1) / block_;
  n_constraints_ = settings.exact_xy_bound ? n_blocks_ : 0;

  // A, B, c of x+ = A x + B u + c from the exact RK4 Jacobians at 0, then check affinity
  // at random points (guards against a model change that breaks the condensing).
  const State zero = State::Zero();
  const models::Input u0 = models::Input::Zero();
  c_ = models::rk4_step_with_jacobians(zero, u0, settings.dt_s, settings.rk4_substeps,
                                       settings.model, &a_, &b_);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> uni(-5, 5);
  for (int trial = 0; trial < 4; ++trial) {
    State x;
    models::Input u;
    for (int i = 0; i < models::kStateDim; ++i) x(i) = uni(rng);
    for (int i = 0; i < models::kInputDim; ++i) u(i) = uni(rng);
    const State exact =
        models::rk4_step(x, u, settings.dt_s, settings.rk4_substeps, settings.model);
    const State affine = a_ * x + b_ * u + c_;
    if ((exact - affine).norm() > 1e-9 * (1 + exact.norm()))
      throw ConfigError("mpc: the point-mass model is not affine (drag?); cannot condense");
  }
  for (int r = 0; r < models::kStateDim; ++r) {
    for (int s = 0; s < models::kStateDim; ++s)
      if (kGroup[r] != kGroup[s] && a_(r, s) != 0.0)
        throw ConfigError("mpc: the point-mass model couples axes; cannot condense per axis");
    for (int j = 0; j < models::kInputDim; ++j)
      if (kGroup[r] != j && b_(r, j) != 0.0)
        throw ConfigError("mpc: the point-mass model couples axes; cannot condense per axis");
  }

  // Sensitivities by lag: A^m B.
  const int n = n_stages_;
  models::InputJacobian am_b = b_;
  for (int r = 0; r < models::kStateDim; ++r) sens_[r].assign(n, 0.0);
  for (int m = 0; m < n; ++m) {
    for (int r = 0; r < models::kStateDim; ++r) sens_[r][m] = am_b(r, kGroup[r]);
    am_b = a_ * am_b;
  }
  for (int r = 0; r < models::kStateDim; ++r)
    sens_reversed_[r].assign(sens_[r].rbegin(), sens_[r].rend());

  // Gram sums for the weight pairs that can be nonzero: same kind (p, v, a) among x/y
  // (the heading rotation couples x and y), the z rows, and yaw.
  auto build_gram = [&](int r, int s) {
    Mat g = Mat::Zero(n, n);
    for (int k = 1; k <= n; ++k)
      for (int j = 0; j < k; ++j)
        for (int i = 0; i < k; ++i) g(i, j) += sens_[r][k - 1 - i] * sens_[s][k - 1 - j];
    gram_[r][s] = g;
  };
  using namespace models;
  for (int base : {kPx, kVx, kAx}) {
    for (int dr = 0; dr < 2; ++dr)
      for (int ds = 0; ds < 2; ++ds) build_gram(base + dr, base + ds);
    build_gram(base + 2, base + 2);
  }
  build_gram(kYaw, kYaw);

  const int nv = num_variables();
  hess_track_ = Mat::Zero(4 * n, 4 * n);
  hess_work_ = Mat::Zero(nv, nv);
  hess_stage_ = Mat::Zero(3 * n, 3 * n);
  u_stage_.assign(3 * n, 0.0);
  predict_stage_.assign(3 * n, 0.0);
  grad_stage_.assign(3 * n, 0.0);
  yaw_u_.assign(n, 0.0);
  yaw_rhs_ = Eigen::VectorXd::Zero(n);
  states_.assign(n + 1, State::Zero());
  adjoint_.assign(n + 2, State::Zero());
  u_cache_.assign(nv, std::numeric_limits<double>::quiet_NaN());
  for (NlpIterate* it : {&start_, &result_}) {
    it->u.assign(nv, 0.0);
    it->z_lower.assign(nv, 0.0);
    it->z_upper.assign(nv, 0.0);
    it->lambda.assign(n_constraints_, 0.0);
  }
  rebuild_track_hessian();
  // The yaw block does not depend on the heading (its weight is a scalar): factor once.
  yaw_llt_.compute(hess_track_.block(3 * n, 3 * n, n, n));
  if (yaw_llt_.info() != Eigen::Success) throw ConfigError("mpc: yaw QP is not positive definite");
}

Eigen::Matrix<double, 10, 10> CondensedMpcNlp::waypoint_weight(double heading) const {
  Eigen::Matrix<double, 10, 10> w = Eigen::Matrix<double, 10, 10>::Zero();
  const double c = std::cos(heading), s = std::sin(heading);
  const Eigen::Vector2d fwd(c, s), lat(-s, c);
  auto put = [&](int base, const Eigen::Vector3d& weight) {
    const Eigen::Matrix2d xy =
        weight(0) * fwd * fwd.transpose() + weight(1) * lat * lat.transpose();
    w.block<2, 2>(base, base) = xy;
    w(base + 2, base + 2) = weight(2);
  };
  put(models::kPx, settings_.waypoint_position_weight);
  put(models::kVx, settings_.waypoint_velocity_weight);
  put(models::kAx, settings_.waypoint_accel_weight);
  w(models::kYaw, models::kYaw) = settings_.waypoint_yaw_weight;
  return w;
}

Eigen::Matrix<double, 10, 10> CondensedMpcNlp::goal_weight() const {
  Eigen::Matrix<double, 10, 10> w = Eigen::Matrix<double, 10, 10>::Zero();
  for (int i = 0; i < 3; ++i) {
    w(models::kPx + i, models::kPx + i) = settings_.goal_position_weight(i);
    w(models::kVx + i, models::kVx + i) = settings_.goal_velocity_weight(i);
  }
  w(models::kYaw, models::kYaw) = settings_.goal_yaw_weight;
  return w;
}

State CondensedMpcNlp::waypoint_state(int k) const {
  State w = State::Zero();
  w.segment<3>(models::kPx) = problem_.waypoint_position_m[k];
  w(models::kYaw) = problem_.yaw_ref_rad;
  w.segment<3>(models::kVx) = problem_.waypoint_velocity_mps[k];
  w(models::kAz) = settings_.model.gravity_mps2;  // hover
  return w;
}

State CondensedMpcNlp::goal_state() const {
  State g = State::Zero();
  g.segment<3>(models::kPx) = problem_.goal_position_m;
  g(models::kYaw) = problem_.yaw_ref_rad;
  g.segment<3>(models::kVx) = problem_.goal_velocity_mps;
  g(models::kAz) = settings_.model.gravity_mps2;  // weight 0; kept for clarity
  return g;
}

Eigen::Vector4d CondensedMpcNlp::hover_input() const {
  return Eigen::Vector4d(0, 0, settings_.model.gravity_mps2 / settings_.model.gain_a(2),
                         problem_.yaw_ref_rad / settings_.model.gain_yaw);
}

void CondensedMpcNlp::problem_changed(bool heading_changed) {
  if (heading_changed) {
    rebuild_track_hessian();
    solve_yaw();
  }
  std::fill(u_cache_.begin(), u_cache_.end(), std::numeric_limits<double>::quiet_NaN());
}

void CondensedMpcNlp::rebuild_track_hessian() {
  const int n = n_stages_;
  hess_track_.setZero();
  const auto w = waypoint_weight(problem_.heading_rad);
  for (int r = 0; r < models::kStateDim; ++r)
    for (int s = 0; s < models::kStateDim; ++s) {
      if (w(r, s) == 0.0 || gram_[r][s].size() == 0) continue;
      hess_track_.block(kGroup[r] * n, kGroup[s] * n, n, n) += 2.0 * w(r, s) * gram_[r][s];
    }
  // Terminal: stage N only, diagonal weights -> rank-1 blocks.
  const auto wg = goal_weight();
  for (int r = 0; r < models::kStateDim; ++r) {
    if (wg(r, r) == 0.0) continue;
    const int a = kGroup[r];
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        hess_track_(a * n + i, a * n + j) +=
            2.0 * wg(r, r) * sens_[r][n - 1 - i] * sens_[r][n - 1 - j];
  }
  for (int a = 0; a < 4; ++a)
    for (int j = 0; j < n; ++j)
      hess_track_(a * n + j, a * n + j) += 2.0 * settings_.input_weight(a);
}

// Yaw QP: J(w) = sum_k W_y (yaw_k - ref)^2 + W_gy (yaw_N - ref)^2 + q sum_j (w_j - ref/k)^2,
// yaw_k = free_k + sum_{j<k} S[k-1-j] w_j. Its gradient at w = 0 by the same sums; then
// w = -H^{-1} g(0) (H the constant yaw Hessian block).
void CondensedMpcNlp::solve_yaw() {
  const int n = n_stages_;
  const double ref = problem_.yaw_ref_rad;
  const double wy = settings_.waypoint_yaw_weight, wgy = settings_.goal_yaw_weight;
  const double q = settings_.input_weight(3), hover = ref / settings_.model.gain_yaw;
  // Free response of yaw (all yaw commands 0).
  double yaw = problem_.x0(models::kYaw);
  const double a = a_(models::kYaw, models::kYaw), c = c_(models::kYaw);
  for (int j = 0; j < n; ++j) yaw_rhs_(j) = 2 * q * (0 - hover);
  for (int k = 1; k <= n; ++k) {
    yaw = a * yaw + c;
    const double r = 2 * (wy + (k == n ? wgy : 0.0)) * (yaw - ref);
    for (int j = 0; j < k; ++j) yaw_rhs_(j) += r * sens_[models::kYaw][k - 1 - j];
  }
  yaw_rhs_ = -yaw_rhs_;
  yaw_llt_.solveInPlace(yaw_rhs_);
  for (int j = 0; j < n; ++j) yaw_u_[j] = yaw_rhs_(j);
}

double CondensedMpcNlp::yaw_cost(const double* w) const {
  const int n = n_stages_;
  const double ref = problem_.yaw_ref_rad;
  double yaw = problem_.x0(models::kYaw), f = 0;
  for (int k = 1; k <= n; ++k) {
    yaw = a_(models::kYaw, models::kYaw) * yaw + b_(models::kYaw, models::kYawCmd) * w[k - 1] +
          c_(models::kYaw);
    const double e = yaw - ref;
    f += (settings_.waypoint_yaw_weight + (k == n ? settings_.goal_yaw_weight : 0.0)) * e * e;
    const double du = w[k - 1] - ref / settings_.model.gain_yaw;
    f += settings_.input_weight(3) * du * du;
  }
  return f;
}

void CondensedMpcNlp::expand(const double* u, double* stage) const {
  const int n = n_stages_, nb = n_blocks_;
  for (int a = 0; a < 3; ++a)
    for (int j = 0; j < n; ++j) stage[a * n + j] = u[a * nb + j / block_];
}

void CondensedMpcNlp::predict(const double* u, State* states) const {
  expand(u, predict_stage_.data());
  predict_stages(predict_stage_.data(), states);
}

void CondensedMpcNlp::predict_stages(const double* u, State* states) const {
  const int n = n_stages_;
  states[0] = problem_.x0;
  for (int k = 0; k < n; ++k) {
    const models::Input uk(u[k], u[n + k], u[2 * n + k], yaw_u_[k]);
    states[k + 1] = a_ * states[k] + b_ * uk + c_;
  }
}

void CondensedMpcNlp::ensure_states(const double* u) const {
  const std::size_t bytes = sizeof(double) * u_cache_.size();
  if (std::memcmp(u, u_cache_.data(), bytes) == 0) return;
  expand(u, u_stage_.data());
  predict_stages(u_stage_.data(), states_.data());
  std::memcpy(u_cache_.data(), u, bytes);
}

void CondensedMpcNlp::collision_stage(int k, const State& x, Derivatives order,
                                      CollisionTerm& out) const {
  const bool want_grad = order != Derivatives::kValue;
  const bool want_hess = order == Derivatives::kHessian;
  out.value = 0;
  if (want_grad) out.grad.setZero();
  if (want_hess) out.hess.setZero();
  out.active = false;
  const double lam = settings_.collision_weight;
  const double beta = settings_.collision_beta_per_m;
  const double rq =
      problem_.repulsion_radius_m >= 0 ? problem_.repulsion_radius_m : settings_.repulsion_radius_m;
  const double eps = settings_.collision_speed_smoothing_mps;
  const Eigen::Vector3d p = x.segment<3>(models::kPx);
  const Eigen::Vector3d v = x.segment<3>(models::kVx);
  const StageObstacles& obs = problem_.obstacles[k];
  for (int i = 0; i < obs.count; ++i) {
    Eigen::Vector3d w = p - obs.points[i];
    double d = w.norm();
    if (d < 1e-6) {  // on the point: direction undefined; push along x (not exact here)
      w = Eigen::Vector3d(1e-6, 0, 0);
      d = 1e-6;
    }
    const double z = beta * (rq - d);
    if (z < kSoftplusCutoff) continue;
    out.active = true;
    const Eigen::Vector3d nrm = w / d;
    const double s = v.dot(nrm);
    const double g = std::sqrt(s * s + eps * eps);
    const double e = exp_minus_abs(z);
    const double h = softplus_from(z, e);
    out.value += lam * g * h;
    if (!want_grad) continue;
    const double g1 = s / g;
    const double g2 = eps * eps / (g * g * g);
    const double sig = sigmoid_from(z, e);
    const double h1 = -beta * sig;                    // dh/dd
    const double h2 = beta * beta * sig * (1 - sig);  // d2h/dd2
    const Eigen::Vector3d q = (v - s * nrm) / d;      // ds/dp
    out.grad.head<3>() += lam * (g1 * h * q + g * h1 * nrm);
    out.grad.tail<3>() += lam * g1 * h * nrm;
    if (!want_hess) continue;
    const Eigen::Matrix3d proj = Eigen::Matrix3d::Identity() - nrm * nrm.transpose();
    const Eigen::Matrix3d nq = nrm * q.transpose();
    const Eigen::Matrix3d nn = nrm * nrm.transpose();
    const Eigen::Matrix3d dq_dp = -(nq + nq.transpose()) / d - s * proj / (d * d);
    const Eigen::Matrix3d hpp = g2 * h * q * q.transpose() + g1 * h1 * (nq + nq.transpose()) +
                                g1 * h * dq_dp + g * h2 * nn + g * h1 * proj / d;
    const Eigen::Matrix3d hvp = g2 * h * nq + g1 * h1 * nn + g1 * h * proj / d;
    const Eigen::Matrix3d hvv = h * g2 * nn;
    out.hess.block<3, 3>(0, 0) += lam * hpp;
    out.hess.block<3, 3>(3, 0) += lam * hvp;
    out.hess.block<3, 3>(0, 3) += lam * hvp.transpose();
    out.hess.block<3, 3>(3, 3) += lam * hvv;
  }
}

double CondensedMpcNlp::objective(const double* u) const {
  ensure_states(u);
  const int n = n_stages_;
  const auto w = waypoint_weight(problem_.heading_rad);
  const auto wg = goal_weight();
  double f = 0;
  CollisionTerm col;
  for (int k = 1; k <= n; ++k) {
    const State e = states_[k] - waypoint_state(k);
    f += e.dot(w * e);
    collision_stage(k, states_[k], Derivatives::kValue, col);
    f += col.value;
  }
  const State eg = states_[n] - goal_state();
  f += eg.dot(wg * eg);
  const Eigen::Vector4d hover = hover_input();
  for (int a = 0; a < 4; ++a)
    for (int j = 0; j < n; ++j) {
      const double du = (a < 3 ? u_stage_[a * n + j] : yaw_u_[j]) - hover(a);
      f += settings_.input_weight(a) * du * du;
    }
  return f;
}

void CondensedMpcNlp::gradient(const double* u, double* grad) const {
  ensure_states(u);
  const int n = n_stages_;
  const auto w = waypoint_weight(problem_.heading_rad);
  const auto wg = goal_weight();
  CollisionTerm col;
  adjoint_[n + 1].setZero();
  for (int k = n; k >= 1; --k) {
    State dl = 2.0 * (w * (states_[k] - waypoint_state(k)));
    if (k == n) dl += 2.0 * (wg * (states_[n] - goal_state()));
    collision_stage(k, states_[k], Derivatives::kGradient, col);
    if (col.active) {
      dl.segment<3>(models::kPx) += col.grad.head<3>();
      dl.segment<3>(models::kVx) += col.grad.tail<3>();
    }
    adjoint_[k] = dl + a_.transpose() * adjoint_[k + 1];
  }
  const Eigen::Vector4d hover = hover_input();
  for (int j = 0; j < n; ++j) {
    const models::Input bl = b_.transpose() * adjoint_[j + 1];
    for (int a = 0; a < 3; ++a)
      grad_stage_[a * n + j] =
          2.0 * settings_.input_weight(a) * (u_stage_[a * n + j] - hover(a)) + bl(a);
  }
  // Blocked inputs: d/du_block = sum over the block's stages.
  const int nb = n_blocks_;
  std::fill(grad, grad + num_variables(), 0.0);
  for (int a = 0; a < 3; ++a)
    for (int j = 0; j < n; ++j) grad[a * nb + j / block_] += grad_stage_[a * n + j];
}

void CondensedMpcNlp::constraints(const double* u, double* g) const {
  const int nb = n_blocks_;
  for (int j = 0; j < n_constraints_; ++j) g[j] = u[j] * u[j] + u[nb + j] * u[nb + j];
}

void CondensedMpcNlp::jacobian_dense(const double* u, Eigen::MatrixXd& jac) const {
  const int nb = n_blocks_;
  jac = Eigen::MatrixXd::Zero(n_constraints_, num_variables());
  for (int j = 0; j < n_constraints_; ++j) {
    jac(j, j) = 2 * u[j];
    jac(j, nb + j) = 2 * u[nb + j];
  }
}

// Fills hess_work_ (lower blocks alpha >= beta complete, full k x k for each) with
// obj_factor * (H_track + H_coll) + constraints.
static void add_constraint_diag(Eigen::MatrixXd& h, int n, int m, const double* lambda) {
  if (lambda == nullptr) return;
  for (int j = 0; j < m; ++j) {
    h(j, j) += 2 * lambda[j];
    h(n + j, n + j) += 2 * lambda[j];
  }
}

// Copies the lower triangle of the square matrix m into its strict upper triangle.
static void mirror_lower(Eigen::MatrixXd& m) {
  for (int c = 0; c < m.cols(); ++c)
    for (int r = c + 1; r < m.rows(); ++r) m(c, r) = m(r, c);
}

void CondensedMpcNlp::hessian_dense(const double* u, double obj_factor, const double* lambda,
                                    Eigen::MatrixXd& hess) const {
  hessian_lower(u, obj_factor, lambda, hess);
  if (block_ == 1) mirror_lower(hess);  // blocked: already whole
}

void CondensedMpcNlp::hessian_lower(const double* u, double obj_factor, const double* lambda,
                                    Eigen::MatrixXd& hess) const {
  ensure_states(u);
  const int n = n_stages_;
  Mat& hs = block_ == 1 ? hess : hess_stage_;
  if (block_ == 1 && hess.rows() != 3 * n) hess.resize(3 * n, 3 * n);
  if (block_ == 1)
    hs.triangularView<Eigen::Lower>() = obj_factor * hess_track_.topLeftCorner(3 * n, 3 * n);
  else
    hs = obj_factor * hess_track_.topLeftCorner(3 * n, 3 * n);
  CollisionTerm col;
  const StageHessianLoop loop = widest_stage_hessian_loop();
  StageSensitivities sens;
  for (int a = 0; a < 3; ++a) {
    sens.p_lag[a] = sens_[models::kPx + a].data();
    sens.v_lag[a] = sens_[models::kVx + a].data();
  }
  // sum_k S_k^T H_coll,k S_k, its lower triangle only.
  for (int k = 1; k <= n; ++k) {
    collision_stage(k, states_[k], Derivatives::kHessian, col);
    if (!col.active) continue;
    // Row i of stage k's sensitivity is sens_[r][k - 1 - i] = reversed[n - k + i].
    for (int a = 0; a < 3; ++a) {
      sens.p_reversed[a] = sens_reversed_[models::kPx + a].data() + (n - k);
      sens.v_reversed[a] = sens_reversed_[models::kVx + a].data() + (n - k);
    }
    add_stage_hessian(loop, hs.data(), n, k, col.hess.data(), obj_factor, sens);
  }
  if (block_ != 1) {
    // Blocked inputs sum whole blocks of the per-stage matrix: mirror it first.
    mirror_lower(hs);
    const int nb = n_blocks_, nv = num_variables();
    if (hess.rows() != nv) hess.resize(nv, nv);
    hess.setZero();
    for (int c = 0; c < 3 * n; ++c) {
      const int cb = (c / n) * nb + (c % n) / block_;
      for (int r = 0; r < 3 * n; ++r) hess((r / n) * nb + (r % n) / block_, cb) += hs(r, c);
    }
  }
  add_constraint_diag(hess, n_blocks_, n_constraints_, lambda);
}

double CondensedMpcNlp::min_stage_clearance(const State* states) const {
  double best = std::numeric_limits<double>::infinity();
  for (int k = 1; k <= n_stages_; ++k) {
    const StageObstacles& obs = problem_.obstacles[k];
    for (int i = 0; i < obs.count; ++i)
      best = std::min(best, (states[k].segment<3>(models::kPx) - obs.points[i]).norm());
  }
  return best;
}

// ---- Ipopt::TNLP ----------------------------------------------------------------------

bool CondensedMpcNlp::get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                                   Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) {
  n = num_variables();
  m = n_constraints_;
  nnz_jac_g = 2 * m;
  nnz_h_lag = n * (n + 1) / 2;
  index_style = C_STYLE;
  return true;
}

bool CondensedMpcNlp::get_bounds_info(Ipopt::Index, Ipopt::Number* x_l, Ipopt::Number* x_u,
                                      Ipopt::Index m, Ipopt::Number* g_l, Ipopt::Number* g_u) {
  const int n = n_blocks_;
  const double axy = settings_.accel_xy_max_mps2;
  for (int j = 0; j < n; ++j) {
    x_l[j] = -axy;
    x_u[j] = axy;
    x_l[n + j] = -axy;
    x_u[n + j] = axy;
    x_l[2 * n + j] = settings_.accel_z_min_mps2;
    x_u[2 * n + j] = settings_.accel_z_max_mps2;
  }
  for (int j = 0; j < m; ++j) {
    g_l[j] = -kInf;
    g_u[j] = axy * axy;
  }
  return true;
}

bool CondensedMpcNlp::get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                                         Ipopt::Number* z_L, Ipopt::Number* z_U, Ipopt::Index m,
                                         bool init_lambda, Ipopt::Number* lambda) {
  if (init_x) std::copy(start_.u.begin(), start_.u.begin() + n, x);
  if (init_z) {
    std::copy(start_.z_lower.begin(), start_.z_lower.begin() + n, z_L);
    std::copy(start_.z_upper.begin(), start_.z_upper.begin() + n, z_U);
  }
  if (init_lambda) std::copy(start_.lambda.begin(), start_.lambda.begin() + m, lambda);
  return true;
}

bool CondensedMpcNlp::eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& obj_value) {
  if (inject_failure_) return false;
  obj_value = objective(x);
  return std::isfinite(obj_value);
}

bool CondensedMpcNlp::eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool,
                                  Ipopt::Number* grad_f) {
  if (inject_failure_) return false;
  gradient(x, grad_f);
  return true;
}

bool CondensedMpcNlp::eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index,
                             Ipopt::Number* g) {
  if (inject_failure_) return false;
  constraints(x, g);
  return true;
}

bool CondensedMpcNlp::eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index m,
                                 Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol,
                                 Ipopt::Number* values) {
  if (inject_failure_) return false;
  const int n = n_blocks_;
  if (values == nullptr) {
    for (int j = 0; j < m; ++j) {
      iRow[2 * j] = j;
      jCol[2 * j] = j;
      iRow[2 * j + 1] = j;
      jCol[2 * j + 1] = n + j;
    }
    return true;
  }
  for (int j = 0; j < m; ++j) {
    values[2 * j] = 2 * x[j];
    values[2 * j + 1] = 2 * x[n + j];
  }
  return true;
}

bool CondensedMpcNlp::eval_h(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number obj_factor,
                             Ipopt::Index, const Ipopt::Number* lambda, bool, Ipopt::Index,
                             Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) {
  if (inject_failure_) return false;
  const int nxyz = num_variables();
  if (values == nullptr) {
    int idx = 0;
    for (int c = 0; c < nxyz; ++c)
      for (int r = c; r < nxyz; ++r, ++idx) {
        iRow[idx] = r;
        jCol[idx] = c;
      }
    return true;
  }
  hessian_lower(x, obj_factor, lambda, hess_work_);
  int idx = 0;
  for (int c = 0; c < nxyz; ++c) {
    const double* col = &hess_work_(0, c);
    for (int r = c; r < nxyz; ++r) values[idx++] = col[r];
  }
  return true;
}

void CondensedMpcNlp::finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n,
                                        const Ipopt::Number* x, const Ipopt::Number* z_L,
                                        const Ipopt::Number* z_U, Ipopt::Index m,
                                        const Ipopt::Number*, const Ipopt::Number* lambda,
                                        Ipopt::Number, const Ipopt::IpoptData*,
                                        Ipopt::IpoptCalculatedQuantities*) {
  result_status_ = status;
  std::copy(x, x + n, result_.u.begin());
  std::copy(z_L, z_L + n, result_.z_lower.begin());
  std::copy(z_U, z_U + n, result_.z_upper.begin());
  if (m > 0) std::copy(lambda, lambda + m, result_.lambda.begin());
  result_.has_duals = true;
}

}  // namespace kestrel::mpc
