// The dense KKT solver behind MA27's interface (plugins/mpc/dense_ma27.hpp): solutions and
// inertia against Eigen's eigen-decomposition, MA27's error codes, and the planner's answer
// against the same plan solved by MUMPS.
#include "plugins/mpc/dense_ma27.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>
#include <thread>
#include <vector>

#include "plugins/mpc/mpc_planner.hpp"
#include "tests/plugins/mpc_test_util.hpp"

namespace kestrel::mpc {
namespace {

// A symmetric matrix as MA27 triplets (1-based), each off-diagonal entry once in a random
// triangle, the diagonal split into two summed entries (as Ipopt adds its diagonal terms).
struct Triplets {
  int n = 0;
  std::vector<int> irn, icn;
  std::vector<double> values;
};

Triplets to_triplets(const Eigen::MatrixXd& m, std::mt19937& rng) {
  Triplets t;
  t.n = static_cast<int>(m.rows());
  std::bernoulli_distribution upper(0.5);
  for (int c = 0; c < t.n; ++c)
    for (int r = c; r < t.n; ++r) {
      if (r == c) {
        t.irn.insert(t.irn.end(), {r + 1, r + 1});
        t.icn.insert(t.icn.end(), {r + 1, r + 1});
        t.values.insert(t.values.end(), {0.25 * m(r, r), 0.75 * m(r, r)});
      } else if (m(r, c) != 0.0) {
        const bool swap = upper(rng);
        t.irn.push_back(swap ? c + 1 : r + 1);
        t.icn.push_back(swap ? r + 1 : c + 1);
        t.values.push_back(m(r, c));
      }
    }
  return t;
}

// What Ipopt's Ma27TSolverInterface does: MA27ID, MA27AD, workspaces from INFO(5)/INFO(6),
// the values copied into A, MA27BD, then MA27CD per right-hand side.
struct Ma27Run {
  std::array<int, 30> icntl{};
  std::array<double, 5> cntl{};
  std::array<int, 20> info{};
  std::vector<double> a;
  std::vector<int> iw;
  int nsteps = 0, maxfrt = 0;

  int analyse(Triplets& t) {
    ma27id_(icntl.data(), cntl.data());
    int nz = static_cast<int>(t.values.size()), liw = 2 * (2 * nz + 3 * t.n + 1), iflag = 0;
    std::vector<int> iw0(liw), ikeep(3 * t.n), iw1(2 * t.n);
    double ops = 0;
    ma27ad_(&t.n, &nz, t.irn.data(), t.icn.data(), iw0.data(), &liw, ikeep.data(), iw1.data(),
            &nsteps, &iflag, icntl.data(), cntl.data(), info.data(), &ops);
    if (info[0] == 0) {
      a.assign(std::max<long>(nz, 5L * info[4]), 0.0);
      iw.assign(5 * info[5], 0);
    }
    return info[0];
  }
  int factor(Triplets& t) {
    int nz = static_cast<int>(t.values.size()), la = static_cast<int>(a.size()),
        liw = static_cast<int>(iw.size());
    std::copy(t.values.begin(), t.values.end(), a.begin());
    std::vector<int> ikeep(3 * t.n), iw1(2 * t.n);
    ma27bd_(&t.n, &nz, t.irn.data(), t.icn.data(), a.data(), &la, iw.data(), &liw, ikeep.data(),
            &nsteps, &maxfrt, iw1.data(), icntl.data(), cntl.data(), info.data());
    return info[0];
  }
  Eigen::VectorXd solve(const Triplets& t, const Eigen::VectorXd& b) {
    Eigen::VectorXd x = b;
    int n = t.n, la = static_cast<int>(a.size()), liw = static_cast<int>(iw.size());
    std::vector<double> w(std::max(maxfrt, 1));
    std::vector<int> iw1(std::max(nsteps, 1));
    int cinfo[20] = {};
    ma27cd_(&n, a.data(), &la, iw.data(), &liw, w.data(), &maxfrt, x.data(), iw1.data(), &nsteps,
            icntl.data(), cinfo);
    return x;
  }
};

int negative_eigenvalues(const Eigen::MatrixXd& m) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(m);
  return static_cast<int>((es.eigenvalues().array() < 0).count());
}

TEST(DenseMa27, SolvesAndCountsTheInertiaOfDefiniteAndIndefiniteSystems) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  // Definite (the Cholesky path) and indefinite (Bunch-Kaufman), with 2x2 pivots forced by
  // a zero diagonal; sizes around the MPC's 90 and small ones.
  for (int n : {1, 2, 5, 30, 90, 97})
    for (double shift : {+3.0, 0.0, -0.5}) {
      Eigen::MatrixXd r(n, n);
      for (int i = 0; i < r.size(); ++i) r(i) = g(rng);
      Eigen::MatrixXd m =
          0.5 * (r + r.transpose()) + shift * std::sqrt(n) * Eigen::MatrixXd::Identity(n, n);
      if (shift == 0.0 && n >= 2) m(0, 0) = m(1, 1) = 0.0;
      Triplets t = to_triplets(m, rng);
      Ma27Run run;
      ASSERT_EQ(run.analyse(t), 0);
      ASSERT_EQ(run.factor(t), 0) << "n " << n << " shift " << shift;
      EXPECT_EQ(run.info[14], negative_eigenvalues(m)) << "n " << n << " shift " << shift;
      Eigen::VectorXd b(n);
      for (int i = 0; i < n; ++i) b(i) = g(rng);
      const Eigen::VectorXd x = run.solve(t, b);
      const Eigen::VectorXd reference = m.fullPivLu().solve(b);
      EXPECT_LT((x - reference).norm(), 1e-9 * (1 + reference.norm()))
          << "n " << n << " shift " << shift;
      EXPECT_LT((m * x - b).norm(), 1e-10 * (m.norm() * x.norm() + b.norm()));
    }
}

TEST(DenseMa27, ASingularSystemIsReportedWithItsRank) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(4, 4);
  m(0, 0) = 2;
  m(1, 1) = -1;
  m(2, 1) = m(1, 2) = 0.5;  // rows 2-3 make a nonsingular 2x2 block (a 2x2 pivot)
  // row 4 is zero: rank 3
  std::mt19937 rng(1);
  Triplets t = to_triplets(m, rng);
  Ma27Run run;
  ASSERT_EQ(run.analyse(t), 0);
  EXPECT_EQ(run.factor(t), 3);
  EXPECT_EQ(run.info[1], 3);
  m(3, 3) = 1e-300;  // tiny but not zero: MA27's default zero threshold is 0
  Triplets tiny = to_triplets(m, rng);
  ASSERT_EQ(run.analyse(tiny), 0);
  EXPECT_EQ(run.factor(tiny), 0);
  EXPECT_EQ(run.info[14], 1);
}

TEST(DenseMa27, BadInputsGetMa27sErrorCodes) {
  std::mt19937 rng(2);
  Triplets t = to_triplets(Eigen::MatrixXd::Identity(3, 3), rng);
  Ma27Run run;
  // An index out of range: IFLAG 1 with the entry's number (Ipopt: fatal, never a solve).
  Triplets bad = t;
  bad.irn[2] = 4;
  EXPECT_EQ(run.analyse(bad), 1);
  EXPECT_EQ(run.info[1], 3);
  Triplets empty = t;
  empty.n = 0;
  EXPECT_EQ(run.analyse(empty), -1);
  // A NaN value: -6 with the entry's number; no factor is left for a solve to use.
  ASSERT_EQ(run.analyse(t), 0);
  Triplets nan = t;
  nan.values[4] = std::nan("");
  EXPECT_EQ(run.factor(nan), -6);
  EXPECT_EQ(run.info[1], 5);
  // Workspaces below what MA27AD asked for: -4 / -3 with the size needed.
  ASSERT_EQ(run.analyse(t), 0);
  const int la_needed = run.info[4], liw_needed = run.info[5];
  run.a.resize(la_needed - 1);
  EXPECT_EQ(run.factor(t), -4);
  EXPECT_EQ(run.info[1], la_needed);
  run.a.resize(la_needed);
  run.iw.resize(liw_needed - 1);
  EXPECT_EQ(run.factor(t), -3);
  EXPECT_EQ(run.info[1], liw_needed);
  run.iw.resize(liw_needed);
  EXPECT_EQ(run.factor(t), 0);
  EXPECT_EQ(kestrel_dense_ma27_workspace(3, static_cast<int>(t.values.size())), la_needed);
}

// Every entry's position, with +inf, -inf and NaN: -6 naming that entry. (MA27BD looks for
// them only after a failed Cholesky, so this is the claim that none can pass one.)
TEST(DenseMa27, ANonFiniteEntryAnywhereIsFoundWhateverItsValue) {
  std::mt19937 rng(4);
  Eigen::MatrixXd m = Eigen::MatrixXd::Identity(5, 5) * 4.0;
  for (int r = 1; r < 5; ++r) m(r, r - 1) = m(r - 1, r) = 0.5;
  m(4, 0) = m(0, 4) = 0.25;
  const Triplets t = to_triplets(m, rng);
  for (bool definiteness_only : {false, true}) {
    const DenseMa27DefinitenessOnly mode(definiteness_only);
    for (std::size_t e = 0; e < t.values.size(); ++e)
      for (double bad : {std::numeric_limits<double>::infinity(),
                         -std::numeric_limits<double>::infinity(), std::nan("")}) {
        Triplets u = t;
        u.values[e] = bad;
        Ma27Run run;
        ASSERT_EQ(run.analyse(u), 0);
        EXPECT_EQ(run.factor(u), -6) << "entry " << e + 1 << " = " << bad;
        EXPECT_EQ(run.info[1], static_cast<int>(e) + 1);
      }
  }
}

// Definiteness only (what the planner asks for with bounds only): a matrix that is not
// positive definite gets INFO(15) = 1 and no factor (a solve gives NaN); a definite one the
// same factor, to the bit, as with exact inertia; the flag is per thread and scoped.
TEST(DenseMa27, DefinitenessOnlyReportsAnIndefiniteMatrixWithoutCountingAndLeavesNoFactor) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  const int n = 90;
  Eigen::MatrixXd r(n, n);
  for (int i = 0; i < r.size(); ++i) r(i) = g(rng);
  const Eigen::MatrixXd sym = 0.5 * (r + r.transpose());
  const Eigen::MatrixXd definite = sym + 3.0 * std::sqrt(n) * Eigen::MatrixXd::Identity(n, n);
  // Indefinite with a single negative eigenvalue (the hardest to see): the spectrum of a
  // definite matrix with its smallest eigenvalue moved below zero.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(definite);
  Eigen::VectorXd spectrum = es.eigenvalues();
  spectrum(0) = -1e-3;
  const Eigen::MatrixXd one_negative =
      es.eigenvectors() * spectrum.asDiagonal() * es.eigenvectors().transpose();
  ASSERT_EQ(negative_eigenvalues(one_negative), 1);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) b(i) = g(rng);

  Triplets td = to_triplets(definite, rng), ti = to_triplets(one_negative, rng),
           tn = to_triplets(sym, rng);
  Eigen::VectorXd exact_solution;
  {
    Ma27Run run;
    ASSERT_EQ(run.analyse(td), 0);
    ASSERT_EQ(run.factor(td), 0);
    exact_solution = run.solve(td, b);
  }
  {
    const DenseMa27DefinitenessOnly mode(true);
    EXPECT_EQ(kestrel_dense_ma27_definiteness_only(1), 1);  // reads back, stays on
    Ma27Run run;
    ASSERT_EQ(run.analyse(td), 0);
    ASSERT_EQ(run.factor(td), 0);
    EXPECT_EQ(run.info[14], 0);
    const Eigen::VectorXd x = run.solve(td, b);
    for (int i = 0; i < n; ++i) ASSERT_EQ(x(i), exact_solution(i)) << i;  // the same factor
    for (Triplets* t : {&ti, &tn}) {
      ASSERT_EQ(run.analyse(*t), 0);
      ASSERT_EQ(run.factor(*t), 0);
      EXPECT_EQ(run.info[14], 1);  // not positive definite; not counted
      EXPECT_TRUE(run.solve(*t, b).array().isNaN().all());
    }
    // Another thread still counts exactly: the flag is this thread's.
    int other_thread_count = -1;
    std::thread([&] {
      Ma27Run other;
      if (other.analyse(tn) == 0 && other.factor(tn) == 0) other_thread_count = other.info[14];
    }).join();
    EXPECT_EQ(other_thread_count, negative_eigenvalues(sym));
    {
      const DenseMa27DefinitenessOnly inner(false);
      ASSERT_EQ(run.analyse(ti), 0);
      ASSERT_EQ(run.factor(ti), 0);
      EXPECT_EQ(run.info[14], 1);  // exact: one negative eigenvalue
      ASSERT_EQ(run.analyse(tn), 0);
      ASSERT_EQ(run.factor(tn), 0);
      EXPECT_EQ(run.info[14], negative_eigenvalues(sym));
    }
    EXPECT_EQ(kestrel_dense_ma27_definiteness_only(1), 1);  // the inner scope restored it
  }
  // Out of every scope: exact inertia again.
  EXPECT_EQ(kestrel_dense_ma27_definiteness_only(0), 0);
  Ma27Run run;
  ASSERT_EQ(run.analyse(tn), 0);
  ASSERT_EQ(run.factor(tn), 0);
  EXPECT_EQ(run.info[14], negative_eigenvalues(sym));
  EXPECT_GT(run.info[14], 1);
}

TEST(DenseMa27, ASolveWithoutAFactorGivesNaNNotANumber) {
  Ma27Run run;
  std::mt19937 rng(3);
  Triplets t = to_triplets(Eigen::MatrixXd::Identity(2, 2), rng);
  ASSERT_EQ(run.analyse(t), 0);
  const Eigen::VectorXd x = run.solve(t, Eigen::Vector2d(1, 2));
  EXPECT_TRUE(std::isnan(x(0)) && std::isnan(x(1)));
}

// The planner's answer does not depend on the KKT solver beyond Ipopt's tolerance: one
// plan in front of a pillar (collision terms active, an indefinite Hessian on the way) by
// the dense solver and by MUMPS; with bounds only (definiteness only) and with the disc
// constraints (exact_xy_bound: constraint rows, so the exact inertia).
TEST(DenseMa27, ThePlanMatchesTheSameProblemSolvedByMumps) {
  const PointListSource pillar(test::cylinder_points(2.0, 0.1, 0.3, 0, 3, 16, 24), {});
  models::State x = models::State::Zero();
  x(models::kPz) = 1;
  x(models::kVx) = 3;
  x(models::kAz) = 9.81;
  for (bool constraints : {false, true}) {
    PlanResult plans[2];
    int i = 0;
    for (const char* solver : {"ma27", "mumps"}) {
      MpcSettings s = test::default_settings();
      s.ipopt.linear_solver = solver;
      s.ipopt.max_iter = 100;  // to convergence, so both stop at the same optimum
      s.ipopt.tol = 1e-8;
      s.exact_xy_bound = constraints;
      MpcPlanner planner(s);
      planner.plan(x, {10, 0, 1}, 3.0, pillar, plans[i]);
      EXPECT_EQ(plans[i].fallback, msg::MpcFallback::kNone) << solver << " " << constraints;
      EXPECT_GT(plans[i].iterations, 2) << solver << " " << constraints;
      ++i;
    }
    EXPECT_LT((plans[0].command - plans[1].command).norm(), 1e-5) << constraints;
    for (int k = 1; k <= plans[0].steps; ++k)
      EXPECT_LT((plans[0].states[k] - plans[1].states[k]).norm(), 1e-5)
          << "stage " << k << " " << constraints;
  }
  // The planner's scope ended with its solves.
  EXPECT_EQ(kestrel_dense_ma27_definiteness_only(0), 0);
}

}  // namespace
}  // namespace kestrel::mpc
