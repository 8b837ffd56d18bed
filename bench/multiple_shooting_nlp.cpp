#include "bench/multiple_shooting_nlp.hpp"

#include <algorithm>

namespace kestrel::mpc {

using models::State;

MultipleShootingMpcNlp::MultipleShootingMpcNlp(const CondensedMpcNlp& base)
    : base_(base), n_(base.horizon()) {
  yaw_.assign(n_ + 1, 0.0);
  for (int k = 0; k < n_; ++k)
    for (int r = 0; r < 9; ++r) {
      const int c = 9 * k + r;
      jac_rows_.push_back(c);
      jac_cols_.push_back(s_index(r, k + 1));
      jac_vals_.push_back(1.0);
      if (k >= 1)
        for (int s = 0; s < 9; ++s)
          if (base_.model_a()(kRows[r], kRows[s]) != 0.0) {
            jac_rows_.push_back(c);
            jac_cols_.push_back(s_index(s, k));
            jac_vals_.push_back(-base_.model_a()(kRows[r], kRows[s]));
          }
      for (int a = 0; a < 3; ++a)
        if (base_.model_b()(kRows[r], a) != 0.0) {
          jac_rows_.push_back(c);
          jac_cols_.push_back(u_index(a, k));
          jac_vals_.push_back(-base_.model_b()(kRows[r], a));
        }
    }
  start_.assign(num_variables(), 0.0);
  result_.assign(num_variables(), 0.0);
  zl_.assign(num_variables(), 0.0);
  zu_.assign(num_variables(), 0.0);
  lam_.assign(num_constraints(), 0.0);
}

void MultipleShootingMpcNlp::refresh() const {
  const auto& a = base_.model_a();
  yaw_[0] = base_.problem().x0(models::kYaw);
  for (int k = 0; k < n_; ++k)
    yaw_[k + 1] = a(models::kYaw, models::kYaw) * yaw_[k] +
                  base_.model_b()(models::kYaw, models::kYawCmd) * base_.yaw_commands()[k] +
                  base_.model_c()(models::kYaw);
}

State MultipleShootingMpcNlp::full_state(const double* w, int k) const {
  if (k == 0) return base_.problem().x0;
  State x;
  for (int r = 0; r < 9; ++r) x(kRows[r]) = w[s_index(r, k)];
  x(models::kYaw) = yaw_[k];
  return x;
}

void MultipleShootingMpcNlp::from_inputs(const double* u, double* w) const {
  refresh();
  std::vector<State> xs(n_ + 1);
  base_.predict(u, xs.data());
  for (int j = 0; j < n_; ++j)
    for (int a = 0; a < 3; ++a) w[u_index(a, j)] = u[a * n_ + j];
  for (int k = 1; k <= n_; ++k)
    for (int r = 0; r < 9; ++r) w[s_index(r, k)] = xs[k](kRows[r]);
}

double MultipleShootingMpcNlp::objective(const double* w) const {
  const auto W = base_.waypoint_weight(base_.problem().heading_rad);
  const auto Wg = base_.goal_weight();
  CondensedMpcNlp::CollisionTerm col;
  double f = 0;
  for (int k = 1; k <= n_; ++k) {
    const State x = full_state(w, k);
    const State e = x - base_.waypoint_state(k);
    f += e.dot(W * e);
    base_.collision_stage(k, x, CondensedMpcNlp::Derivatives::kValue, col);
    f += col.value;
    if (k == n_) {
      const State eg = x - base_.goal_state();
      f += eg.dot(Wg * eg);
    }
  }
  const Eigen::Vector4d hover = base_.hover_input();
  for (int j = 0; j < n_; ++j)
    for (int a = 0; a < 4; ++a) {
      const double du = (a < 3 ? w[u_index(a, j)] : base_.yaw_commands()[j]) - hover(a);
      f += base_.settings().input_weight(a) * du * du;
    }
  return f;
}

void MultipleShootingMpcNlp::gradient(const double* w, double* grad) const {
  const auto W = base_.waypoint_weight(base_.problem().heading_rad);
  const auto Wg = base_.goal_weight();
  CondensedMpcNlp::CollisionTerm col;
  for (int k = 1; k <= n_; ++k) {
    const State x = full_state(w, k);
    State dl = 2.0 * (W * (x - base_.waypoint_state(k)));
    if (k == n_) dl += 2.0 * (Wg * (x - base_.goal_state()));
    base_.collision_stage(k, x, CondensedMpcNlp::Derivatives::kGradient, col);
    if (col.active) {
      dl.segment<3>(models::kPx) += col.grad.head<3>();
      dl.segment<3>(models::kVx) += col.grad.tail<3>();
    }
    for (int r = 0; r < 9; ++r) grad[s_index(r, k)] = dl(kRows[r]);
  }
  const Eigen::Vector4d hover = base_.hover_input();
  for (int j = 0; j < n_; ++j)
    for (int a = 0; a < 3; ++a)
      grad[u_index(a, j)] = 2.0 * base_.settings().input_weight(a) * (w[u_index(a, j)] - hover(a));
}

void MultipleShootingMpcNlp::constraints(const double* w, double* g) const {
  for (int k = 0; k < n_; ++k) {
    const State x = full_state(w, k);
    const models::Input u(w[u_index(0, k)], w[u_index(1, k)], w[u_index(2, k)],
                          base_.yaw_commands()[k]);
    const State next = base_.model_a() * x + base_.model_b() * u + base_.model_c();
    for (int r = 0; r < 9; ++r) g[9 * k + r] = w[s_index(r, k + 1)] - next(kRows[r]);
  }
}

void MultipleShootingMpcNlp::jacobian_dense(Eigen::MatrixXd& jac) const {
  jac = Eigen::MatrixXd::Zero(num_constraints(), num_variables());
  for (std::size_t i = 0; i < jac_vals_.size(); ++i)
    jac(jac_rows_[i], jac_cols_[i]) += jac_vals_[i];
}

Eigen::Matrix<double, 10, 10> MultipleShootingMpcNlp::stage_hessian(
    const double* w, int k, const Eigen::Matrix<double, 10, 10>& W,
    const Eigen::Matrix<double, 10, 10>& Wg) const {
  Eigen::Matrix<double, 10, 10> h = 2.0 * W;
  if (k == n_) h += 2.0 * Wg;
  CondensedMpcNlp::CollisionTerm col;
  base_.collision_stage(k, full_state(w, k), CondensedMpcNlp::Derivatives::kHessian, col);
  if (col.active) {
    const int idx[6] = {models::kPx, models::kPy, models::kPz,
                        models::kVx, models::kVy, models::kVz};
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) h(idx[i], idx[j]) += col.hess(i, j);
  }
  return h;
}

void MultipleShootingMpcNlp::hessian_dense(const double* w, double obj_factor,
                                           Eigen::MatrixXd& hess) const {
  const int nv = num_variables();
  hess = Eigen::MatrixXd::Zero(nv, nv);
  const Eigen::Matrix<double, 10, 10> W = base_.waypoint_weight(base_.problem().heading_rad);
  const Eigen::Matrix<double, 10, 10> Wg = base_.goal_weight();
  for (int k = 1; k <= n_; ++k) {
    const Eigen::Matrix<double, 10, 10> h = stage_hessian(w, k, W, Wg);
    for (int r = 0; r < 9; ++r)
      for (int c = 0; c < 9; ++c)
        hess(s_index(r, k), s_index(c, k)) = obj_factor * h(kRows[r], kRows[c]);
  }
  for (int j = 0; j < n_; ++j)
    for (int a = 0; a < 3; ++a)
      hess(u_index(a, j), u_index(a, j)) = obj_factor * 2.0 * base_.settings().input_weight(a);
}

// ---- Ipopt::TNLP ----------------------------------------------------------------------

bool MultipleShootingMpcNlp::get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                                          Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) {
  n = num_variables();
  m = num_constraints();
  nnz_jac_g = static_cast<Ipopt::Index>(jac_vals_.size());
  nnz_h_lag = 45 * n_ + 3 * n_;
  index_style = C_STYLE;
  return true;
}

bool MultipleShootingMpcNlp::get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u,
                                             Ipopt::Index m, Ipopt::Number* g_l,
                                             Ipopt::Number* g_u) {
  const auto& s = base_.settings();
  std::fill(x_l, x_l + n, -1e19);
  std::fill(x_u, x_u + n, 1e19);
  for (int j = 0; j < n_; ++j) {
    x_l[u_index(0, j)] = x_l[u_index(1, j)] = -s.accel_xy_max_mps2;
    x_u[u_index(0, j)] = x_u[u_index(1, j)] = s.accel_xy_max_mps2;
    x_l[u_index(2, j)] = s.accel_z_min_mps2;
    x_u[u_index(2, j)] = s.accel_z_max_mps2;
  }
  std::fill(g_l, g_l + m, 0.0);
  std::fill(g_u, g_u + m, 0.0);
  return true;
}

bool MultipleShootingMpcNlp::get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x,
                                                bool init_z, Ipopt::Number* z_L, Ipopt::Number* z_U,
                                                Ipopt::Index m, bool init_lambda,
                                                Ipopt::Number* lambda) {
  refresh();
  if (init_x) std::copy(start_.begin(), start_.begin() + n, x);
  if (init_z) {
    std::copy(zl_.begin(), zl_.begin() + n, z_L);
    std::copy(zu_.begin(), zu_.begin() + n, z_U);
  }
  if (init_lambda) std::copy(lam_.begin(), lam_.begin() + m, lambda);
  return true;
}

bool MultipleShootingMpcNlp::eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) {
  f = objective(x);
  return true;
}
bool MultipleShootingMpcNlp::eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool,
                                         Ipopt::Number* g) {
  gradient(x, g);
  return true;
}
bool MultipleShootingMpcNlp::eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index,
                                    Ipopt::Number* g) {
  constraints(x, g);
  return true;
}
bool MultipleShootingMpcNlp::eval_jac_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index,
                                        Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol,
                                        Ipopt::Number* values) {
  if (values == nullptr) {
    std::copy(jac_rows_.begin(), jac_rows_.end(), iRow);
    std::copy(jac_cols_.begin(), jac_cols_.end(), jCol);
  } else {
    std::copy(jac_vals_.begin(), jac_vals_.end(), values);
  }
  return true;
}

bool MultipleShootingMpcNlp::eval_h(Ipopt::Index, const Ipopt::Number* x, bool,
                                    Ipopt::Number obj_factor, Ipopt::Index, const Ipopt::Number*,
                                    bool, Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol,
                                    Ipopt::Number* values) {
  int idx = 0;
  if (values == nullptr) {
    for (int k = 1; k <= n_; ++k)
      for (int c = 0; c < 9; ++c)
        for (int r = c; r < 9; ++r, ++idx) {
          iRow[idx] = s_index(r, k);
          jCol[idx] = s_index(c, k);
        }
    for (int j = 0; j < n_; ++j)
      for (int a = 0; a < 3; ++a, ++idx) iRow[idx] = jCol[idx] = u_index(a, j);
    return true;
  }
  const Eigen::Matrix<double, 10, 10> W = base_.waypoint_weight(base_.problem().heading_rad);
  const Eigen::Matrix<double, 10, 10> Wg = base_.goal_weight();
  for (int k = 1; k <= n_; ++k) {
    const Eigen::Matrix<double, 10, 10> h = stage_hessian(x, k, W, Wg);
    for (int c = 0; c < 9; ++c)
      for (int r = c; r < 9; ++r) values[idx++] = obj_factor * h(kRows[r], kRows[c]);
  }
  for (int j = 0; j < n_; ++j)
    for (int a = 0; a < 3; ++a) values[idx++] = obj_factor * 2.0 * base_.settings().input_weight(a);
  return true;
}

void MultipleShootingMpcNlp::finalize_solution(Ipopt::SolverReturn, Ipopt::Index n,
                                               const Ipopt::Number* x, const Ipopt::Number* z_L,
                                               const Ipopt::Number* z_U, Ipopt::Index m,
                                               const Ipopt::Number*, const Ipopt::Number* lambda,
                                               Ipopt::Number, const Ipopt::IpoptData*,
                                               Ipopt::IpoptCalculatedQuantities*) {
  std::copy(x, x + n, result_.begin());
  std::copy(z_L, z_L + n, zl_.begin());
  std::copy(z_U, z_U + n, zu_.begin());
  std::copy(lambda, lambda + m, lam_.begin());
}

}  // namespace kestrel::mpc
