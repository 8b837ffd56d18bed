#pragma once
// The same NLP as CondensedMpcNlp in multiple-shooting form, for the measured comparison
// in docs/mpc.md (bench_mpc) and the test that both forms are one problem
// (tests/plugins/mpc_nlp_test.cpp); never part of the flight library kestrel_mpc. The
// states are variables and x_{k+1} = A x_k + B u_k + c are equality constraints (the
// paper's formulation, what CasADi builds for the reference). Variables: for each stage
// k = 0..N-1 the a_cmd u_k (3), then for k = 1..N the states without yaw, s_k = [p, v, a]
// (9); yaw is solved in closed form exactly as in the condensed NLP (shared). Model, cost
// terms, weights and obstacle points come from the condensed NLP it is built on (its
// public per-stage terms; call its problem_changed() first). The Jacobian is constant; the
// Hessian is block diagonal (9 x 9 per stage, 3 x 3 diagonal per input).
#include <IpTNLP.hpp>

#include <vector>

#include "plugins/mpc/condensed_nlp.hpp"

namespace kestrel::mpc {

class MultipleShootingMpcNlp final : public Ipopt::TNLP {
 public:
  explicit MultipleShootingMpcNlp(const CondensedMpcNlp& base);

  int num_variables() const { return 12 * n_; }
  int num_constraints() const { return 9 * n_; }
  // Index of a_cmd component a of stage j, and of state row r (0..8 of p, v, a) of stage k >= 1.
  int u_index(int a, int j) const { return 3 * j + a; }
  int s_index(int r, int k) const { return 3 * n_ + 9 * (k - 1) + r; }

  // Builds the full variable vector of a condensed input vector (states by the model).
  void from_inputs(const double* u_condensed, double* w) const;
  double objective(const double* w) const;
  void gradient(const double* w, double* grad) const;
  void constraints(const double* w, double* g) const;
  // Dense Lagrangian Hessian (the constraints are linear: obj_factor * hess f).
  void hessian_dense(const double* w, double obj_factor, Eigen::MatrixXd& hess) const;
  void jacobian_dense(Eigen::MatrixXd& jac) const;

  std::vector<double>& start() { return start_; }
  const std::vector<double>& result() const { return result_; }
  std::vector<double>& start_z_lower() { return zl_; }
  std::vector<double>& start_z_upper() { return zu_; }
  std::vector<double>& start_lambda() { return lam_; }
  bool warm_duals = false;

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                    Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) override;
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override;
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                          Ipopt::Number* z_L, Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda,
                          Ipopt::Number* lambda) override;
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x,
              Ipopt::Number& obj_value) override;
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x,
                   Ipopt::Number* grad_f) override;
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m,
              Ipopt::Number* g) override;
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m,
                  Ipopt::Index nele_jac, Ipopt::Index* iRow, Ipopt::Index* jCol,
                  Ipopt::Number* values) override;
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor,
              Ipopt::Index m, const Ipopt::Number* lambda, bool new_lambda, Ipopt::Index nele_hess,
              Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override;
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                         const Ipopt::Number* g, const Ipopt::Number* lambda,
                         Ipopt::Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override;

 private:
  static constexpr int kRows[9] = {models::kPx, models::kPy, models::kPz, models::kVx, models::kVy,
                                   models::kVz, models::kAx, models::kAy, models::kAz};
  models::State full_state(const double* w, int k) const;  // with the shared yaw trajectory
  // The objective's Hessian block of stage k over the full state, unscaled by Ipopt's
  // obj_factor: 2 W (+ 2 Wg at k = N) plus the collision term at the stage's state.
  // W and Wg are the condensed NLP's waypoint and goal weights, computed once per call site.
  Eigen::Matrix<double, 10, 10> stage_hessian(const double* w, int k,
                                              const Eigen::Matrix<double, 10, 10>& W,
                                              const Eigen::Matrix<double, 10, 10>& Wg) const;

 public:
  // Recomputes the yaw trajectory from the condensed NLP's yaw commands (after its
  // problem_changed()).
  void refresh() const;

 private:
  const CondensedMpcNlp& base_;
  int n_ = 0;
  mutable std::vector<double> yaw_;  // yaw_k, k = 0..N
  // Constant Jacobian triplets.
  std::vector<int> jac_rows_, jac_cols_;
  std::vector<double> jac_vals_;
  std::vector<double> start_, result_, zl_, zu_, lam_;
};

}  // namespace kestrel::mpc
