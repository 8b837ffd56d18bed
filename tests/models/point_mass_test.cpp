// models/point_mass: the MPC's model. Its exact Jacobians agree with central finite
// differences, its RK4 matches the closed-form solution with drag off, and its
// parameters load with errors that name the key.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "executive/base/error.hpp"
#include "models/point_mass/point_mass.hpp"
#include "tests/models/closed_form.hpp"

namespace kestrel::models {
namespace {

constexpr std::uint64_t kSeed = 20240611;

State random_state(std::mt19937_64& rng, double g) {
  std::uniform_real_distribution<double> pos(-20, 20), vel(-10, 10), acc(-6, 6), yaw(-M_PI, M_PI);
  State x;
  for (int i = 0; i < 3; ++i) x(kPx + i) = pos(rng);
  x(kYaw) = yaw(rng);
  for (int i = 0; i < 3; ++i) x(kVx + i) = vel(rng);
  for (int i = 0; i < 3; ++i) x(kAx + i) = acc(rng);
  x(kAz) += g;  // thrust direction well away from zero (drag's attitude is defined there)
  return x;
}

Input random_input(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> h(-7, 7), v(5, 15), yaw(-M_PI, M_PI);
  const double ax = h(rng), ay = h(rng), az = v(rng), psi = yaw(rng);
  return Input(ax, ay, az, psi);
}

PointMassParams params_with_drag(bool drag) {
  return load_point_mass_params(drag ? "drag_enabled: true" : "", "<test>");
}

void expect_jacobians_match_finite_differences(bool drag) {
  const PointMassParams prm = params_with_drag(drag);
  ASSERT_EQ(prm.drag_enabled(), drag);
  std::mt19937_64 rng(kSeed + (drag ? 1 : 0));
  std::printf("jacobian test seed %llu (drag %s)\n",
              static_cast<unsigned long long>(kSeed + (drag ? 1 : 0)), drag ? "on" : "off");
  for (int trial = 0; trial < 20; ++trial) {
    const State x = random_state(rng, prm.gravity_mps2);
    const Input u = random_input(rng);
    for (int substeps : {1, 4}) {
      StateJacobian jx;
      InputJacobian ju;
      const State value = rk4_step_with_jacobians(x, u, 0.033, substeps, prm, &jx, &ju);
      // The AD value is the plain RK4 value.
      EXPECT_LT((value - rk4_step(x, u, 0.033, substeps, prm)).cwiseAbs().maxCoeff(), 1e-12);
      const double eps = 1e-6;
      for (int j = 0; j < kStateDim; ++j) {
        State xp = x, xm = x;
        xp(j) += eps;
        xm(j) -= eps;
        const State fd =
            (rk4_step(xp, u, 0.033, substeps, prm) - rk4_step(xm, u, 0.033, substeps, prm)) /
            (2 * eps);
        for (int i = 0; i < kStateDim; ++i)
          ASSERT_NEAR(jx(i, j), fd(i), 1e-6 * (1.0 + std::abs(fd(i))))
              << "d x+[" << i << "] / d x[" << j << "], trial " << trial << ", substeps "
              << substeps;
      }
      for (int j = 0; j < kInputDim; ++j) {
        Input up = u, um = u;
        up(j) += eps;
        um(j) -= eps;
        const State fd =
            (rk4_step(x, up, 0.033, substeps, prm) - rk4_step(x, um, 0.033, substeps, prm)) /
            (2 * eps);
        for (int i = 0; i < kStateDim; ++i)
          ASSERT_NEAR(ju(i, j), fd(i), 1e-6 * (1.0 + std::abs(fd(i))))
              << "d x+[" << i << "] / d u[" << j << "], trial " << trial << ", substeps "
              << substeps;
      }
    }
  }
}

TEST(PointMassJacobian, MatchesCentralFiniteDifferencesDragOff) {
  expect_jacobians_match_finite_differences(false);
}
TEST(PointMassJacobian, MatchesCentralFiniteDifferencesDragOn) {
  expect_jacobians_match_finite_differences(true);
}

TEST(PointMassJacobian, DragChangesTheVelocityJacobian) {
  // Guards the test above against a drag term that is silently zero.
  std::mt19937_64 rng(kSeed);
  const State x = random_state(rng, 9.81);
  const Input u = random_input(rng);
  StateJacobian off, on;
  rk4_step_with_jacobians(x, u, 0.033, 1, params_with_drag(false), &off, nullptr);
  rk4_step_with_jacobians(x, u, 0.033, 1, params_with_drag(true), &on, nullptr);
  const double change = (on - off).block<3, 3>(kVx, kVx).cwiseAbs().maxCoeff();
  EXPECT_GT(change, 1e-3);
}

TEST(PointMassRk4, MatchesClosedFormWithDragOff) {
  // RK4's error against the exact solution: a few 1e-3 m/s^2 at dt = 0.033 (the fastest
  // pole is 15.8 1/s, h*lambda = 0.52) and ~256x less with 4 sub-steps.
  const PointMassParams prm = params_with_drag(false);
  std::mt19937_64 rng(kSeed + 7);
  std::printf("closed-form test seed %llu\n", static_cast<unsigned long long>(kSeed + 7));
  for (int trial = 0; trial < 10; ++trial) {
    State x = random_state(rng, prm.gravity_mps2);
    State exact = x;
    State x4 = x;
    double worst1 = 0, worst4 = 0;
    for (int k = 0; k < 30; ++k) {
      const Input u = random_input(rng);
      x = rk4_step(x, u, 0.033, 1, prm);
      x4 = rk4_step(x4, u, 0.033, 4, prm);
      exact = testing::closed_form_step(exact, u, 0.033, prm);
      worst1 = std::max(worst1, (x - exact).cwiseAbs().maxCoeff());
      worst4 = std::max(worst4, (x4 - exact).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst1, 1e-2) << "trial " << trial;
    EXPECT_LT(worst4, 1e-2 / 100) << "trial " << trial;
    EXPECT_GT(worst1 / worst4, 100.0) << "4 sub-steps must cut the error ~4^4 = 256x";
  }
}

TEST(PointMassModel, HoverIsAnEquilibrium) {
  const PointMassParams prm = params_with_drag(true);
  State x = State::Zero();
  x(kAz) = prm.gravity_mps2;
  const Input hover(0, 0, prm.gravity_mps2, 0);
  EXPECT_LT(point_mass_derivative(x, hover, prm).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((rk4_step(x, hover, 0.033, 1, prm) - x).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(PointMassModel, DragOpposesVelocity) {
  const PointMassParams prm = params_with_drag(true);
  State x = State::Zero();
  x(kAz) = prm.gravity_mps2;
  x(kVx) = 5.0;
  const State dx = point_mass_derivative(x, Input(0, 0, prm.gravity_mps2, 0), prm);
  EXPECT_NEAR(dx(kVx), -prm.drag_per_s.x() * 5.0, 1e-9);  // level, yaw 0: body x = world x
}

TEST(PointMassParams, ShippedDefaultsAreThePapers) {
  const PointMassParams prm = load_point_mass_params();
  EXPECT_DOUBLE_EQ(prm.tau_inv_a_per_s.x(), 6.10);
  EXPECT_DOUBLE_EQ(prm.tau_inv_a_per_s.y(), 6.22);
  EXPECT_DOUBLE_EQ(prm.tau_inv_a_per_s.z(), 15.80);
  EXPECT_FALSE(prm.drag_enabled());
}

TEST(PointMassParams, BadValueNamesTheKey) {
  try {
    load_point_mass_params("tau_inv_a_per_s: [6.1, -1, 15.8]", "override.yaml");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("tau_inv_a_per_s"), std::string::npos) << e.what();
  }
}

TEST(WrapAngle, IntoMinusPiPi) {
  EXPECT_NEAR(wrap_angle(3 * M_PI / 2), -M_PI / 2, 1e-12);
  EXPECT_NEAR(wrap_angle(-3 * M_PI / 2), M_PI / 2, 1e-12);
  EXPECT_NEAR(wrap_angle(M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrap_angle(-M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrap_angle(0.3), 0.3, 1e-15);
}

}  // namespace
}  // namespace kestrel::models
