#pragma once
// The MPC's nonlinear program in condensed (input-only) form, as an Ipopt TNLP.
//
// With drag off the point-mass model is affine, x_{k+1} = A x_k + B u_k + c exactly (RK4
// of a linear ODE is linear), so the states are functions of the inputs and the NLP has
// only the 4N inputs as variables (120 for N = 30) instead of 14N states and inputs with
// 10N equality constraints. A and B are taken from models/point_mass's exact RK4
// Jacobians and the affinity is checked at construction (ConfigError when drag is on).
//
//   min_u  sum_{k=1..N} (x_k - w_k)^T W (x_k - w_k)                waypoints, heading frame
//          + (x_N - g)^T W_goal (x_N - g)                          terminal goal
//          + sum_{j=0..N-1} (u_j - u_hover)^T Q (u_j - u_hover)    smoothness
//          + sum_{k=1..N} sum_i lambda sqrt((v_k . n_ki)^2 + eps^2) softplus(beta (r - |p_k -
//          o_ki|))
//   s.t.   |a_cmd_x| <= a_max, |a_cmd_y| <= a_max, a_cmd_z in [z_min, z_max]   (bounds)
//          a_cmd_x^2 + a_cmd_y^2 <= a_max^2                        (when exact_xy_bound)
//
// n_ki = (o_ki - p_k) / |o_ki - p_k|. sqrt(s^2 + eps^2) is |s| smoothed at its kink
// (curvature bounded by 1/eps, value >= eps, so an obstacle also repels a vehicle at rest).
//
// Derivatives are exact: the gradient by the adjoint recursion; the Hessian is
// H_track (constant for a given heading: precomputed Gram sums of the input->state
// sensitivities, weighted) + sum_k S_k^T H_coll,k S_k with H_coll,k the hand-derived 6x6
// (p, v) Hessian of the collision term + the constraints' diagonal. Collision terms whose
// softplus argument is below -40 (softplus < 4e-18) are dropped consistently from value,
// gradient and Hessian (below double rounding of the rest).
//
// Yaw is decoupled from everything else (its dynamics, its cost terms and its unbounded
// command), so its part of the problem is a strictly convex QP solved exactly, in closed
// form, by problem_changed() (a Cholesky factor precomputed at construction): Ipopt only
// sees the 3N acceleration commands, which shrinks its dense KKT system from 4N to 3N.
//
// Variables are ordered input-major: u[alpha * B + b] is a_cmd component alpha (0..2) of
// input block b (B blocks of input_block_steps stages; 1 step per block = the paper's
// formulation, B = N). The Hessian structure is the dense lower triangle.
//
// Allocation: every buffer is sized in the constructor; set_problem() and the evaluation
// callbacks do not allocate. (Ipopt itself allocates its iterates and the KKT solver's
// workspace on every OptimizeTNLP / ReOptimizeTNLP call; see docs/mpc.md.)
#include <IpTNLP.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <array>
#include <vector>

#include "models/point_mass/point_mass.hpp"
#include "plugins/mpc/mpc_settings.hpp"

namespace kestrel::mpc {

struct StageObstacles {
  int count = 0;
  std::array<Eigen::Vector3d, kMaxNearest> points{};
};

// One NLP instance: the initial state, the references and the obstacle points per stage.
struct MpcProblem {
  models::State x0 = models::State::Zero();
  double heading_rad = 0.0;  // yaw of the frame the waypoint weights act in
  double yaw_ref_rad = 0.0;  // reference yaw, unwrapped to within pi of x0's yaw
  // Index k = 1..N (index 0 unused): waypoint position and velocity for stage k.
  std::array<Eigen::Vector3d, kMaxStages + 1> waypoint_position_m{};
  std::array<Eigen::Vector3d, kMaxStages + 1> waypoint_velocity_mps{};
  Eigen::Vector3d goal_position_m = Eigen::Vector3d::Zero();  // terminal target
  Eigen::Vector3d goal_velocity_mps = Eigen::Vector3d::Zero();
  std::array<StageObstacles, kMaxStages + 1> obstacles{};  // k = 1..N
  // r_q of this problem (m); < 0: the settings' repulsion_radius_m (the stuck escape flies
  // its ways with a smaller one).
  double repulsion_radius_m = -1.0;
};

// The result of one Ipopt run: primal and dual, for the warm start of the next one.
struct NlpIterate {
  std::vector<double> u, z_lower, z_upper, lambda;
  bool has_duals = false;
};

class CondensedMpcNlp final : public Ipopt::TNLP {
 public:
  // Throws ConfigError when the model is not affine (drag on) or N is out of range.
  explicit CondensedMpcNlp(const MpcSettings& settings);

  int horizon() const { return n_stages_; }
  int num_variables() const { return 3 * n_blocks_; }  // Ipopt's variables (a_cmd)
  // Input blocking: stages j of block j / block_size() share one a_cmd (1 = every stage free).
  int blocks() const { return n_blocks_; }
  int block_size() const { return block_; }
  int num_constraints() const { return n_constraints_; }
  static int var(int input, int stage, int n_stages) { return input * n_stages + stage; }

  // The problem the next solve uses. Call problem_changed() after writing it;
  // `heading_changed` false skips rebuilding H_track (only the obstacles changed).
  MpcProblem& problem() { return problem_; }
  void problem_changed(bool heading_changed = true);

  // Starting point of the next solve (primal, and dual when has_duals).
  NlpIterate& start() { return start_; }
  // The last solve's final iterate and status.
  const NlpIterate& result() const { return result_; }
  NlpIterate& mutable_result() { return result_; }  // fault injection: a non-finite solution
  Ipopt::SolverReturn result_status() const { return result_status_; }
  // The optimal yaw commands of the current problem (N values, unwrapped around the
  // problem's yaw reference), solved in problem_changed().
  const std::vector<double>& yaw_commands() const { return yaw_u_; }
  // The yaw part of the cost as a function of the yaw commands (tests: optimality).
  double yaw_cost(const double* yaw_u) const;
  // Makes every evaluation fail (fault injection: the fallback path).
  void set_inject_failure(bool on) { inject_failure_ = on; }

  // ---- the mathematics, also used directly by tests ---------------------------------
  // States x_0..x_N of the inputs u (3N a_cmd values; yaw from yaw_commands()).
  void predict(const double* u, models::State* states) const;
  double objective(const double* u) const;
  void gradient(const double* u, double* grad) const;
  void constraints(const double* u, double* g) const;
  // Dense constraint Jacobian (m x n) and full symmetric Lagrangian Hessian (n x n):
  // obj_factor * hess f + sum lambda_i hess g_i.
  void jacobian_dense(const double* u, Eigen::MatrixXd& jac) const;
  void hessian_dense(const double* u, double obj_factor, const double* lambda,
                     Eigen::MatrixXd& hess) const;
  // The same Hessian's lower triangle (what eval_h hands Ipopt); the strict upper triangle
  // is left as it was, unless inputs are blocked (input_block_steps > 1: then all of it).
  void hessian_lower(const double* u, double obj_factor, const double* lambda,
                     Eigen::MatrixXd& hess) const;
  // Smallest distance of the predicted positions (k = 1..N) to their stage's points.
  double min_stage_clearance(const models::State* states) const;

  // ---- the model and the cost terms, per stage ----------------------------------------
  // (bench/multiple_shooting_nlp.hpp builds the multiple-shooting form of this NLP on them.)
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  struct CollisionTerm {  // value, gradient and Hessian in (p, v) of one stage
    double value = 0;
    Vec6 grad = Vec6::Zero();
    Mat6 hess = Mat6::Zero();
    bool active = false;
  };
  const MpcSettings& settings() const { return settings_; }
  const MpcProblem& problem() const { return problem_; }
  // The affine model x_{k+1} = A x_k + B u_k + c.
  const models::StateJacobian& model_a() const { return a_; }
  const models::InputJacobian& model_b() const { return b_; }
  const models::State& model_c() const { return c_; }
  // What collision_stage computes: the value; and the gradient; and the Hessian.
  enum class Derivatives { kValue, kGradient, kHessian };
  // Sets `out` to stage k's collision terms at state x, up to `order` (the fields beyond it
  // are left zero; the value is the same bits whatever the order).
  void collision_stage(int k, const models::State& x, Derivatives order, CollisionTerm& out) const;
  // The waypoint weight matrix W (10 x 10) in world axes for heading psi.
  Eigen::Matrix<double, 10, 10> waypoint_weight(double heading_rad) const;
  Eigen::Matrix<double, 10, 10> goal_weight() const;
  models::State waypoint_state(int k) const;  // stage k's waypoint target
  models::State goal_state() const;           // the terminal target
  Eigen::Vector4d hover_input() const;        // the input the smoothness term pulls toward

  // ---- Ipopt::TNLP --------------------------------------------------------------------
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
  using Mat = Eigen::MatrixXd;

  void rebuild_track_hessian();
  void solve_yaw();
  void expand(const double* u, double* stage) const;  // blocks -> stages
  void predict_stages(const double* u_stage, models::State* states) const;
  void ensure_states(const double* u) const;  // fills states_ (cached by pointer + values)

  MpcSettings settings_;
  int n_stages_ = 0;
  int n_constraints_ = 0;
  int block_ = 1;
  int n_blocks_ = 0;
  mutable std::vector<double> u_stage_, predict_stage_, grad_stage_;
  mutable Mat hess_stage_;
  // x_{k+1} = A x_k + B u_k + c
  models::StateJacobian a_;
  models::InputJacobian b_;
  models::State c_;
  // sens_[r][m] = d x_{j+1+m}[r] / d u_j[input_of(r)], m = 0..N-1 (lag).
  std::array<std::vector<double>, models::kStateDim> sens_;
  // The same lags in reverse, sens_reversed_[r][N - 1 - m] = sens_[r][m]: the Hessian's
  // inner loop then runs forward through memory (vectorised; the same values).
  std::array<std::vector<double>, models::kStateDim> sens_reversed_;
  static int input_of(int state_index);
  // gram_[r][s] (N x N): sum_{k=1..N} S_k[r] S_k[s]^T for state rows r, s of the same
  // or different inputs (only pairs with a nonzero weight are built).
  std::array<std::array<Mat, models::kStateDim>, models::kStateDim> gram_;
  Eigen::LLT<Mat> yaw_llt_;  // of the (constant) yaw block of the tracking Hessian
  std::vector<double> yaw_u_;
  mutable Eigen::VectorXd yaw_rhs_;
  Mat hess_track_;  // 4N x 4N, symmetric, for the current heading (obj_factor 1)
  mutable Mat hess_work_;
  mutable std::vector<models::State> states_;
  mutable std::vector<models::State> adjoint_;
  mutable std::vector<double> u_cache_;

  MpcProblem problem_;
  NlpIterate start_;
  NlpIterate result_;
  Ipopt::SolverReturn result_status_ = Ipopt::INTERNAL_ERROR;
  bool inject_failure_ = false;
};

}  // namespace kestrel::mpc
