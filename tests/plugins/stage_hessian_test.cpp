// One stage's collision Hessian into the input Hessian (plugins/mpc/stage_hessian.hpp):
// against S^T h S by Eigen (the mathematics), against a plain loop of the same formula
// (the bits), and every build of the loop the CPU runs against the baseline (the bits).
#include "plugins/mpc/stage_hessian.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <random>
#include <vector>

namespace kestrel::mpc {
namespace {

constexpr int kN = 30;

struct Problem {
  std::array<std::vector<double>, 6> lag, reversed;  // p_x, p_y, p_z, v_x, v_y, v_z
  Eigen::Matrix<double, 6, 6> h;
  double obj_factor = 0.7;
  Eigen::MatrixXd base;  // what hs holds before the stage is added

  explicit Problem(unsigned seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> g(0.0, 1.0);
    for (int r = 0; r < 6; ++r) {
      lag[r].resize(kN);
      reversed[r].resize(kN);
      for (int m = 0; m < kN; ++m) lag[r][m] = g(rng) * (1.0 + m);
      for (int m = 0; m < kN; ++m) reversed[r][kN - 1 - m] = lag[r][m];
    }
    for (int i = 0; i < 36; ++i) h(i) = g(rng);
    h = 0.5 * (h + h.transpose()).eval();
    base = Eigen::MatrixXd(3 * kN, 3 * kN);
    for (int i = 0; i < base.size(); ++i) base(i) = g(rng);
  }
  StageSensitivities at_stage(int k) const {
    StageSensitivities s;
    for (int a = 0; a < 3; ++a) {
      s.p_lag[a] = lag[a].data();
      s.v_lag[a] = lag[3 + a].data();
      s.p_reversed[a] = reversed[a].data() + (kN - k);
      s.v_reversed[a] = reversed[3 + a].data() + (kN - k);
    }
    return s;
  }
  // The formula as plainly as it can be written, in the documented order per entry.
  Eigen::MatrixXd plain(int k) const {
    Eigen::MatrixXd hs = base;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b <= a; ++b)
        for (int j = 0; j < k; ++j) {
          const double tp = lag[b][k - 1 - j], tv = lag[3 + b][k - 1 - j];
          const double c0 = obj_factor * (h(a, b) * tp + h(a, 3 + b) * tv);
          const double c1 = obj_factor * (h(3 + a, b) * tp + h(3 + a, 3 + b) * tv);
          for (int i = a == b ? j : 0; i < k; ++i)
            hs(a * kN + i, b * kN + j) += lag[a][k - 1 - i] * c0 + lag[3 + a][k - 1 - i] * c1;
        }
    return hs;
  }
  Eigen::MatrixXd kernel(StageHessianLoop loop, int k) const {
    Eigen::MatrixXd hs = base;
    add_stage_hessian(loop, hs.data(), kN, k, h.data(), obj_factor, at_stage(k));
    return hs;
  }
};

TEST(StageHessian, AddsTheStagesTermToTheLowerTriangleAndNothingElse) {
  const Problem p(1);
  for (int k : {1, 2, 7, kN}) {
    // S: stage k's p and v rows against the 3N inputs.
    Eigen::MatrixXd s = Eigen::MatrixXd::Zero(6, 3 * kN);
    for (int a = 0; a < 3; ++a)
      for (int j = 0; j < k; ++j) {
        s(a, a * kN + j) = p.lag[a][k - 1 - j];
        s(3 + a, a * kN + j) = p.lag[3 + a][k - 1 - j];
      }
    const Eigen::MatrixXd term = p.obj_factor * s.transpose() * p.h * s;
    const Eigen::MatrixXd got = p.kernel(StageHessianLoop::kBaseline, k);
    for (int c = 0; c < 3 * kN; ++c)
      for (int r = 0; r < 3 * kN; ++r) {
        if (r >= c) {
          EXPECT_NEAR(got(r, c) - p.base(r, c), term(r, c), 1e-9 * (1 + std::abs(term(r, c))))
              << "k " << k << " (" << r << ", " << c << ")";
        } else {
          EXPECT_EQ(got(r, c), p.base(r, c)) << "upper entry touched: k " << k;
        }
      }
  }
}

TEST(StageHessian, EveryBuildOfTheLoopGivesThePlainFormulasBits) {
  ASSERT_TRUE(cpu_supports(StageHessianLoop::kBaseline));
  EXPECT_TRUE(cpu_supports(widest_stage_hessian_loop()));
  for (unsigned seed : {2u, 3u})
    for (int k = 1; k <= kN; ++k) {
      const Problem p(seed);
      const Eigen::MatrixXd plain = p.plain(k);
      for (StageHessianLoop loop : {StageHessianLoop::kBaseline, StageHessianLoop::kAvx2}) {
        if (!cpu_supports(loop)) continue;
        const Eigen::MatrixXd got = p.kernel(loop, k);
        for (int i = 0; i < got.size(); ++i)
          ASSERT_EQ(got(i), plain(i))
              << "loop " << static_cast<int>(loop) << " k " << k << " entry " << i;
      }
    }
}

}  // namespace
}  // namespace kestrel::mpc
