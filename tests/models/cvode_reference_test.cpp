// models/cvode_reference: CVODE itself matches the closed-form solution (so it can be
// trusted as the reference), and RK4 stays below the stated bounds against it, converging
// at order ~4.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "models/cvode_reference/cvode_reference.hpp"
#include "tests/models/closed_form.hpp"

namespace kestrel::models {
namespace {

constexpr std::uint64_t kSeed = 7;
constexpr double kDt = 0.033;

PointMassParams params_with_drag(bool drag) {
  return load_point_mass_params(drag ? "drag_enabled: true" : "", "<test>");
}

TEST(CvodeIntegrator, ExponentialDecayToTolerance) {
  CvodeIntegrator cvode(1, [](double, const double* x, double* dx) { dx[0] = -3.0 * x[0]; });
  double x = 1.0;
  cvode.reset(0.0, &x);
  cvode.advance_to(2.0, &x);
  EXPECT_NEAR(x, std::exp(-6.0), 1e-10);
  cvode.advance_to(2.0, &x);  // no time to go: unchanged
  EXPECT_NEAR(x, std::exp(-6.0), 1e-10);
  EXPECT_GT(cvode.steps_taken(), 0);
}

TEST(CvodeReference, MatchesClosedFormWithDragOff) {
  const PointMassParams prm = params_with_drag(false);
  const State x0 = hover_state(prm, 5.0);
  std::printf("seed %llu\n", static_cast<unsigned long long>(kSeed));
  for (const auto& inputs :
       {step_input_sequence(1.0, kDt, prm.gravity_mps2), random_input_sequence(10.0, kDt, kSeed)}) {
    const auto exact = testing::closed_form_trajectory(x0, inputs, kDt, prm);
    const auto cvode = cvode_point_mass_trajectory(x0, inputs, kDt, prm);
    const StateGroupErrors e = max_group_errors(cvode, exact);
    EXPECT_LT(e.position_m, 1e-7);
    EXPECT_LT(e.velocity_mps, 1e-8);
    EXPECT_LT(e.acceleration_mps2, 1e-8);
    EXPECT_LT(e.yaw_rad, 1e-8);
  }
}

TEST(CvodeReference, Rk4MatchesClosedFormWithDragOffWithinTheBounds) {
  const PointMassParams prm = params_with_drag(false);
  const State x0 = hover_state(prm, 5.0);
  const auto inputs = random_input_sequence(10.0, kDt, kSeed);
  const auto exact = testing::closed_form_trajectory(x0, inputs, kDt, prm);
  const StateGroupErrors e =
      max_group_errors(rk4_point_mass_trajectory(x0, inputs, kDt, 1, prm), exact);
  EXPECT_TRUE(e.within(model_check_bounds(false).random_10s));
}

struct Case {
  bool drag;
  int substeps;
};

class Rk4VsCvode : public ::testing::TestWithParam<Case> {};

TEST_P(Rk4VsCvode, BelowStatedBoundsOverHorizonAndRandomSequence) {
  const Case c = GetParam();
  const PointMassParams prm = params_with_drag(c.drag);
  const ModelCheckBounds bounds = model_check_bounds(c.drag);
  const double h = kDt / c.substeps;
  const State x0 = hover_state(prm, 5.0);
  std::printf("seed %llu, drag %s, substeps %d\n", static_cast<unsigned long long>(kSeed),
              c.drag ? "on" : "off", c.substeps);

  const auto steps = step_input_sequence(1.0, kDt, prm.gravity_mps2);
  const StateGroupErrors e1 =
      max_group_errors(rk4_point_mass_trajectory(x0, steps, kDt, c.substeps, prm),
                       cvode_point_mass_trajectory(x0, steps, kDt, prm));
  EXPECT_TRUE(e1.within(scale_bound(bounds.horizon_1s, h, bounds.floor)))
      << "1 s: " << e1.position_m << " " << e1.velocity_mps << " " << e1.acceleration_mps2 << " "
      << e1.yaw_rad;

  const auto random = random_input_sequence(10.0, kDt, kSeed);
  const StateGroupErrors e10 =
      max_group_errors(rk4_point_mass_trajectory(x0, random, kDt, c.substeps, prm),
                       cvode_point_mass_trajectory(x0, random, kDt, prm));
  EXPECT_TRUE(e10.within(scale_bound(bounds.random_10s, h, bounds.floor)))
      << "10 s: " << e10.position_m << " " << e10.velocity_mps << " " << e10.acceleration_mps2
      << " " << e10.yaw_rad;
  // The errors are RK4's, not noise: they are well above CVODE's own error.
  EXPECT_GT(e1.largest(), 100 * bounds.floor);
}

INSTANTIATE_TEST_SUITE_P(DragAndSubsteps, Rk4VsCvode,
                         ::testing::Values(Case{false, 1}, Case{false, 4}, Case{true, 1},
                                           Case{true, 4}),
                         [](const auto& info) {
                           return std::string(info.param.drag ? "DragOn" : "DragOff") + "_" +
                                  std::to_string(info.param.substeps) + "substeps";
                         });

TEST(Rk4VsCvode, ObservedOrderIsAboutFour) {
  for (bool drag : {false, true}) {
    const PointMassParams prm = params_with_drag(drag);
    const auto inputs = step_input_sequence(1.0, kDt, prm.gravity_mps2);
    const OrderFit fit = observed_order(hover_state(prm, 5.0), inputs, kDt, prm);
    ASSERT_EQ(fit.errors.size(), 4u);
    for (std::size_t i = 0; i < fit.errors.size(); ++i)
      std::printf("h %.5f err %.3e\n", fit.step_sizes_s[i], fit.errors[i]);
    EXPECT_GE(fit.slope, 3.5) << (drag ? "drag on" : "drag off");
    EXPECT_LE(fit.slope, 4.5) << (drag ? "drag on" : "drag off");
  }
}

TEST(LogLogSlope, RecoversAPowerLaw) {
  EXPECT_NEAR(log_log_slope({0.1, 0.05, 0.025}, {2e-4, 2.5e-5, 3.125e-6}), 3.0, 1e-12);
}

TEST(ModelCheck, PassesAtTheReferenceConfigurationAndFailsWhenUnstable) {
  const PointMassParams prm = params_with_drag(true);
  ModelCheckConfig config;
  EXPECT_TRUE(run_model_check(config, prm).pass);
  config.drag = true;
  EXPECT_TRUE(run_model_check(config, prm).pass);
  config.dt_s = 0.2;  // h * 15.8 1/s = 3.2 > RK4's stability limit 2.79
  config.drag = false;
  EXPECT_FALSE(run_model_check(config, prm).pass);
}

TEST(ModelCheck, RejectsBadConfiguration) {
  ModelCheckConfig config;
  config.substeps = 0;
  EXPECT_THROW(run_model_check(config, params_with_drag(false)), std::invalid_argument);
}

}  // namespace
}  // namespace kestrel::models
