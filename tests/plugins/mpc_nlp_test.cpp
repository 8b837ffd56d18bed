// The condensed NLP's exact derivatives against central finite differences, and the
// condensing against the point-mass model's own RK4 (independent of the NLP code).
#include <gtest/gtest.h>

#include <random>
#include <tuple>

#include <IpIpoptApplication.hpp>
#include "models/point_mass/point_mass.hpp"

#include "bench/multiple_shooting_nlp.hpp"
#include "plugins/mpc/condensed_nlp.hpp"
#include "tests/plugins/mpc_test_util.hpp"

namespace kestrel::mpc {
namespace {

using models::State;

// A random problem whose predicted positions pass 0.2..1.1 m from their stage's points,
// so every collision term is active (softplus well above its cutoff).
void random_problem(CondensedMpcNlp& nlp, std::mt19937& rng, std::vector<double>& u) {
  std::uniform_real_distribution<double> uni(-1, 1);
  const int n = nlp.horizon();
  MpcProblem& pr = nlp.problem();
  pr.x0 << uni(rng), uni(rng), 1 + uni(rng), 3 * uni(rng), 3 * uni(rng), 3 * uni(rng), uni(rng),
      2 * uni(rng), 2 * uni(rng), 9.81 + uni(rng);
  pr.heading_rad = 3 * uni(rng);
  pr.yaw_ref_rad = pr.x0(models::kYaw) + uni(rng);
  for (int k = 1; k <= n; ++k) {
    pr.waypoint_position_m[k] = Eigen::Vector3d(0.1 * k, uni(rng), 1 + 0.3 * uni(rng));
    pr.waypoint_velocity_mps[k] = Eigen::Vector3d(3, uni(rng), uni(rng));
  }
  pr.goal_position_m = pr.waypoint_position_m[n];
  pr.goal_velocity_mps = pr.waypoint_velocity_mps[n];
  u.assign(nlp.num_variables(), 0);
  const int nb = nlp.blocks();
  for (int j = 0; j < nb; ++j) {
    u[CondensedMpcNlp::var(0, j, nb)] = 5 * uni(rng);
    u[CondensedMpcNlp::var(1, j, nb)] = 5 * uni(rng);
    u[CondensedMpcNlp::var(2, j, nb)] = 10 + 4 * uni(rng);
  }
  std::vector<State> xs(n + 1);
  nlp.predict(u.data(), xs.data());  // uses x0 only
  std::uniform_real_distribution<double> dist(0.2, 1.1);
  for (int k = 1; k <= n; ++k) {
    StageObstacles& st = pr.obstacles[k];
    st.count = 3;
    for (int i = 0; i < st.count; ++i) {
      Eigen::Vector3d dir(uni(rng), uni(rng), uni(rng));
      st.points[i] = xs[k].segment<3>(models::kPx) + dist(rng) * dir.normalized();
    }
  }
  nlp.problem_changed(true);
}

TEST(MpcNlp, CondensedPredictionMatchesPointMassRk4) {
  CondensedMpcNlp nlp(test::default_settings());
  std::mt19937 rng(7);
  std::vector<double> u;
  random_problem(nlp, rng, u);
  const int n = nlp.horizon();
  std::vector<State> xs(n + 1);
  nlp.predict(u.data(), xs.data());
  const auto settings = test::default_settings();
  State x = nlp.problem().x0;
  for (int k = 0; k < n; ++k) {
    models::Input uk(u[k], u[n + k], u[2 * n + k], nlp.yaw_commands()[k]);
    x = models::rk4_step(x, uk, settings.dt_s, settings.rk4_substeps, settings.model);
    EXPECT_LT((x - xs[k + 1]).norm(), 1e-9 * (1 + x.norm())) << "stage " << k + 1;
  }
}

TEST(MpcNlp, HorizonIsThirtyStagesForPaperValues) {
  CondensedMpcNlp nlp(test::default_settings());
  EXPECT_EQ(nlp.horizon(), 30);
  EXPECT_EQ(nlp.num_variables(), 90);  // a_cmd only: yaw is solved in closed form
}

// (seed, input_block_steps): 1 = the paper's per-stage inputs, 3 = move blocking.
class MpcNlpDerivatives : public ::testing::TestWithParam<std::tuple<int, int>> {};

TEST_P(MpcNlpDerivatives, GradientJacobianHessianMatchCentralDifferences) {
  const int seed = std::get<0>(GetParam());
  SCOPED_TRACE("seed " + std::to_string(seed) + ", block " +
               std::to_string(std::get<1>(GetParam())));
  MpcSettings settings = test::default_settings();
  settings.exact_xy_bound = true;  // include the disc constraints in the check
  settings.input_block_steps = std::get<1>(GetParam());
  CondensedMpcNlp nlp(settings);
  std::mt19937 rng(seed);
  std::vector<double> u;
  random_problem(nlp, rng, u);
  const int nv = nlp.num_variables(), m = nlp.num_constraints();
  ASSERT_GT(m, 0);

  // Gradient vs central differences of the objective.
  std::vector<double> grad(nv), up(u), um(u);
  nlp.gradient(u.data(), grad.data());
  double gmax = 0, gerr = 0;
  for (int i = 0; i < nv; ++i) {
    const double h = 1e-6 * (1 + std::abs(u[i]));
    up = u;
    um = u;
    up[i] += h;
    um[i] -= h;
    const double fd = (nlp.objective(up.data()) - nlp.objective(um.data())) / (2 * h);
    gmax = std::max(gmax, std::abs(fd));
    gerr = std::max(gerr, std::abs(fd - grad[i]));
  }
  EXPECT_LT(gerr, 1e-6 * std::max(1.0, gmax)) << "max |grad| " << gmax;

  // Lagrangian Hessian vs central differences of the Lagrangian gradient.
  std::uniform_real_distribution<double> uni(0.1, 2.0);
  std::vector<double> lambda(m);
  for (double& l : lambda) l = uni(rng);
  const double obj_factor = 0.7;
  auto lagrangian_grad = [&](const std::vector<double>& x, std::vector<double>& out) {
    nlp.gradient(x.data(), out.data());
    Eigen::MatrixXd jac;
    nlp.jacobian_dense(x.data(), jac);
    for (int i = 0; i < nv; ++i) {
      out[i] *= obj_factor;
      for (int j = 0; j < m; ++j) out[i] += lambda[j] * jac(j, i);
    }
  };
  Eigen::MatrixXd hess;
  nlp.hessian_dense(u.data(), obj_factor, lambda.data(), hess);
  Eigen::MatrixXd hfd(nv, nv);
  std::vector<double> gp(nv), gm(nv);
  for (int i = 0; i < nv; ++i) {
    const double h = 1e-5 * (1 + std::abs(u[i]));
    up = u;
    um = u;
    up[i] += h;
    um[i] -= h;
    lagrangian_grad(up, gp);
    lagrangian_grad(um, gm);
    for (int r = 0; r < nv; ++r) hfd(r, i) = (gp[r] - gm[r]) / (2 * h);
  }
  const double hmax = hfd.cwiseAbs().maxCoeff();
  EXPECT_LT((hess - hfd).cwiseAbs().maxCoeff(), 1e-5 * std::max(1.0, hmax)) << "max |H| " << hmax;
  EXPECT_LT((hess - hess.transpose()).cwiseAbs().maxCoeff(), 1e-9 * hmax);

  // Constraint Jacobian vs central differences.
  Eigen::MatrixXd jac;
  nlp.jacobian_dense(u.data(), jac);
  std::vector<double> cp(m), cm(m);
  double jerr = 0;
  for (int i = 0; i < nv; ++i) {
    const double h = 1e-6 * (1 + std::abs(u[i]));
    up = u;
    um = u;
    up[i] += h;
    um[i] -= h;
    nlp.constraints(up.data(), cp.data());
    nlp.constraints(um.data(), cm.data());
    for (int j = 0; j < m; ++j)
      jerr = std::max(jerr, std::abs((cp[j] - cm[j]) / (2 * h) - jac(j, i)));
  }
  EXPECT_LT(jerr, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Seeds, MpcNlpDerivatives,
                         ::testing::Combine(::testing::Values(1, 2, 3, 4, 5),
                                            ::testing::Values(1, 3)));

// The yaw commands solved in closed form are the minimiser of the yaw cost (zero gradient
// by central differences, and any perturbation raises the cost), with no 2 pi jump when
// the reference crosses +-pi.
TEST(MpcNlp, YawCommandsMinimiseTheYawCostAcrossTheWrap) {
  CondensedMpcNlp nlp(test::default_settings());
  std::mt19937 rng(3);
  std::vector<double> u;
  random_problem(nlp, rng, u);
  MpcProblem& pr = nlp.problem();
  pr.x0(models::kYaw) = 3.1;                              // just below +pi
  pr.yaw_ref_rad = 3.1 + models::wrap_angle(-3.1 - 3.1);  // -3.1 unwrapped: 3.183
  nlp.problem_changed(true);
  std::vector<double> w = nlp.yaw_commands();
  const double f0 = nlp.yaw_cost(w.data());
  for (std::size_t j = 0; j < w.size(); ++j) {
    std::vector<double> wp = w, wm = w;
    wp[j] += 1e-5;
    wm[j] -= 1e-5;
    EXPECT_NEAR((nlp.yaw_cost(wp.data()) - nlp.yaw_cost(wm.data())) / 2e-5, 0.0, 1e-5) << j;
    wp[j] += 0.01;
    EXPECT_GT(nlp.yaw_cost(wp.data()), f0);
  }
  std::vector<models::State> xs(nlp.horizon() + 1);
  nlp.predict(u.data(), xs.data());
  for (const auto& x : xs) {
    EXPECT_GE(x(models::kYaw), 3.09);
    EXPECT_LE(x(models::kYaw), 3.19);
  }
}

// The sparse triplets handed to Ipopt are exactly the dense Hessian's lower triangle,
// and the structure covers every nonzero of the dense matrix.
TEST(MpcNlp, SparseHessianTripletsMatchDenseLowerTriangle) {
  MpcSettings settings = test::default_settings();
  settings.exact_xy_bound = true;
  CondensedMpcNlp nlp(settings);
  std::mt19937 rng(11);
  std::vector<double> u;
  random_problem(nlp, rng, u);
  Ipopt::Index n, m, nnz_jac, nnz_h;
  Ipopt::TNLP::IndexStyleEnum style;
  ASSERT_TRUE(nlp.get_nlp_info(n, m, nnz_jac, nnz_h, style));
  std::vector<Ipopt::Index> rows(nnz_h), cols(nnz_h);
  std::vector<double> vals(nnz_h);
  ASSERT_TRUE(nlp.eval_h(n, u.data(), true, 1.0, m, nullptr, true, nnz_h, rows.data(), cols.data(),
                         nullptr));
  std::vector<double> lambda(m, 0.5);
  ASSERT_TRUE(nlp.eval_h(n, u.data(), true, 1.0, m, lambda.data(), true, nnz_h, nullptr, nullptr,
                         vals.data()));
  Eigen::MatrixXd dense;
  nlp.hessian_dense(u.data(), 1.0, lambda.data(), dense);
  Eigen::MatrixXd from_triplets = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < nnz_h; ++i) {
    ASSERT_GE(rows[i], cols[i]);
    from_triplets(rows[i], cols[i]) = vals[i];
  }
  Eigen::MatrixXd lower = dense.triangularView<Eigen::Lower>();
  EXPECT_LT((lower - from_triplets).cwiseAbs().maxCoeff(),
            1e-12 * (1 + dense.cwiseAbs().maxCoeff()));
}

// The multiple-shooting form (kept for the measured comparison): the same objective at
// consistent states, zero defects there, exact derivatives, and the same optimum.
TEST(MpcNlp, MultipleShootingFormIsTheSameProblemWithExactDerivatives) {
  Ipopt::SmartPtr<CondensedMpcNlp> cptr = new CondensedMpcNlp(test::default_settings());
  CondensedMpcNlp& nlp = *cptr;
  std::mt19937 rng(21);
  std::vector<double> u;
  random_problem(nlp, rng, u);
  Ipopt::SmartPtr<MultipleShootingMpcNlp> mptr = new MultipleShootingMpcNlp(nlp);
  MultipleShootingMpcNlp& ms = *mptr;
  const int nv = ms.num_variables(), m = ms.num_constraints();
  std::vector<double> w(nv), g(m);
  ms.from_inputs(u.data(), w.data());
  ms.constraints(w.data(), g.data());
  for (double d : g) EXPECT_NEAR(d, 0.0, 1e-9);
  EXPECT_NEAR(ms.objective(w.data()), nlp.objective(u.data()),
              1e-9 * std::abs(nlp.objective(u.data())));

  std::normal_distribution<double> noise(0, 0.05);
  for (int i = 3 * nlp.horizon(); i < nv; ++i) w[i] += noise(rng);  // off the dynamics
  std::vector<double> grad(nv), gp(nv), gm(nv), wp, wm;
  ms.gradient(w.data(), grad.data());
  Eigen::MatrixXd hess, hfd(nv, nv), jac, jfd(m, nv);
  ms.hessian_dense(w.data(), 1.0, hess);
  ms.jacobian_dense(jac);
  std::vector<double> cp(m), cm(m);
  double gerr = 0, gmax = 0;
  for (int i = 0; i < nv; ++i) {
    const double h = 1e-6 * (1 + std::abs(w[i]));
    wp = w;
    wm = w;
    wp[i] += h;
    wm[i] -= h;
    const double fd = (ms.objective(wp.data()) - ms.objective(wm.data())) / (2 * h);
    gerr = std::max(gerr, std::abs(fd - grad[i]));
    gmax = std::max(gmax, std::abs(fd));
    ms.gradient(wp.data(), gp.data());
    ms.gradient(wm.data(), gm.data());
    for (int r = 0; r < nv; ++r) hfd(r, i) = (gp[r] - gm[r]) / (2 * h);
    ms.constraints(wp.data(), cp.data());
    ms.constraints(wm.data(), cm.data());
    for (int r = 0; r < m; ++r) jfd(r, i) = (cp[r] - cm[r]) / (2 * h);
  }
  EXPECT_LT(gerr, 1e-6 * std::max(1.0, gmax));
  EXPECT_LT((hess - hfd).cwiseAbs().maxCoeff(), 1e-5 * std::max(1.0, hfd.cwiseAbs().maxCoeff()));
  EXPECT_LT((jac - jfd).cwiseAbs().maxCoeff(), 1e-6);

  // Both forms solved to tight tolerance from the same start reach the same optimum.
  auto app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", 1e-9);
  app->Options()->SetIntegerValue("max_iter", 200);
  ASSERT_EQ(app->Initialize(), Ipopt::Solve_Succeeded);
  std::fill(nlp.start().u.begin(), nlp.start().u.end(), 0.0);
  for (int j = 0; j < nlp.horizon(); ++j) nlp.start().u[2 * nlp.horizon() + j] = 9.81;
  const auto s1 = app->OptimizeTNLP(cptr);
  ASSERT_TRUE(s1 == Ipopt::Solve_Succeeded || s1 == Ipopt::Solved_To_Acceptable_Level) << s1;
  ms.from_inputs(nlp.start().u.data(), ms.start().data());
  const auto s2 = app->OptimizeTNLP(mptr);
  ASSERT_TRUE(s2 == Ipopt::Solve_Succeeded || s2 == Ipopt::Solved_To_Acceptable_Level) << s2;
  const double f1 = nlp.objective(nlp.result().u.data()), f2 = ms.objective(ms.result().data());
  EXPECT_NEAR(f1, f2, 1e-5 * std::abs(f1));
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(nlp.result().u[a * nlp.horizon()], ms.result()[ms.u_index(a, 0)], 1e-3) << a;
}

}  // namespace
}  // namespace kestrel::mpc
