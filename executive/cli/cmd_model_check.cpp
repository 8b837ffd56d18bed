// kestrel model-check: RK4 point-mass model (what the MPC plans with) against SUNDIALS
// CVODE at rtol 1e-10 / atol 1e-12. Prints the max error per state group, the observed
// order of convergence and pass/fail against the stated bounds
// (models/cvode_reference/cvode_reference.hpp). Exit 0 within bounds, 1 outside, 2 bad args.
#include <cmath>
#include <cstdio>
#include <string>

#include "executive/base/json.hpp"
#include "executive/cli/commands.hpp"
#include "models/cvode_reference/cvode_reference.hpp"
#include "models/point_mass/point_mass.hpp"

namespace kestrel::cli {
namespace {

struct ModelCheckOptions {
  double dt_s = 0.033;
  int substeps = 1;
  std::string drag = "off";
  bool json = false;
};

void print_table(const models::ModelCheckResult& r) {
  std::printf("kestrel model-check: RK4 point mass vs CVODE (rtol 1e-10, atol 1e-12)\n");
  std::printf("dt %.6g s, %d sub-step(s) (h = %.6g s), drag %s, start: hover at 5 m/s forward\n\n",
              r.config.dt_s, r.config.substeps, r.config.dt_s / r.config.substeps,
              r.config.drag ? "on" : "off");
  std::printf("%-20s %-8s %12s %12s %12s %12s  %s\n", "scenario", "", "position_m", "velocity_mps",
              "accel_mps2", "yaw_rad", "result");
  for (const auto& row : r.rows) {
    std::printf("%-20s %-8s %12.3e %12.3e %12.3e %12.3e  %s\n", row.scenario.c_str(), "error",
                row.error.position_m, row.error.velocity_mps, row.error.acceleration_mps2,
                row.error.yaw_rad, row.pass ? "PASS" : "FAIL");
    std::printf("%-20s %-8s %12.3e %12.3e %12.3e %12.3e\n", "", "bound", row.bound.position_m,
                row.bound.velocity_mps, row.bound.acceleration_mps2, row.bound.yaw_rad);
  }
  std::printf("\nobserved order (least-squares slope, h = dt/1,2,4,8, horizon scenario):\n");
  for (std::size_t i = 0; i < r.order.errors.size(); ++i)
    std::printf("  h %.6g s  max error %.3e\n", r.order.step_sizes_s[i], r.order.errors[i]);
  std::printf("  slope %.3f (bound 3.5..4.5)  %s\n", r.order.slope, r.order_pass ? "PASS" : "FAIL");
  std::printf("\nmodel-check: %s\n", r.pass ? "PASS" : "FAIL");
}

void print_json(const models::ModelCheckResult& r) {
  auto groups = [](const models::StateGroupErrors& e) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "{\"position_m\": %.6e, \"velocity_mps\": %.6e, \"acceleration_mps2\": %.6e, "
                  "\"yaw_rad\": %.6e}",
                  e.position_m, e.velocity_mps, e.acceleration_mps2, e.yaw_rad);
    return std::string(buf);
  };
  auto num = [](double v) {
    if (!std::isfinite(v)) return std::string("null");
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6e", v);
    return std::string(buf);
  };
  std::printf("{\n  \"dt_s\": %.9g,\n  \"substeps\": %d,\n  \"drag\": %s,\n  \"rows\": [\n",
              r.config.dt_s, r.config.substeps, r.config.drag ? "true" : "false");
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const auto& row = r.rows[i];
    std::printf("    {\"scenario\": %s, \"error\": %s, \"bound\": %s, \"pass\": %s}%s\n",
                json::quote(row.scenario).c_str(), groups(row.error).c_str(),
                groups(row.bound).c_str(), row.pass ? "true" : "false",
                i + 1 < r.rows.size() ? "," : "");
  }
  std::printf("  ],\n  \"order\": {\"step_sizes_s\": [");
  for (std::size_t i = 0; i < r.order.step_sizes_s.size(); ++i)
    std::printf("%s%.9g", i ? ", " : "", r.order.step_sizes_s[i]);
  std::printf("], \"errors\": [");
  for (std::size_t i = 0; i < r.order.errors.size(); ++i)
    std::printf("%s%s", i ? ", " : "", num(r.order.errors[i]).c_str());
  std::printf("], \"slope\": %s, \"min\": 3.5, \"max\": 4.5, \"pass\": %s},\n",
              num(r.order.slope).c_str(), r.order_pass ? "true" : "false");
  std::printf("  \"pass\": %s\n}\n", r.pass ? "true" : "false");
}

}  // namespace

Command add_model_check_command(CLI::App& app) {
  auto options = std::make_shared<ModelCheckOptions>();
  CLI::App* sub = app.add_subcommand(
      "model-check", "RK4 point-mass model vs SUNDIALS CVODE: error table and order");
  sub->add_option("--dt", options->dt_s, "MPC step in seconds (default 0.033)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--substeps", options->substeps, "RK4 sub-steps per step (default 1)")
      ->check(CLI::Range(1, 1000));
  sub->add_option("--drag", options->drag,
                  "drag on|off (default off, as the reference configuration)")
      ->check(CLI::IsMember({"on", "off"}));
  sub->add_flag("--json", options->json, "print JSON instead of the table");
  return [options] {
    if (!(options->dt_s <= 1.0)) {
      std::fprintf(stderr, "kestrel model-check: --dt must be in (0, 1] s (got %g)\n",
                   options->dt_s);
      return 2;
    }
    models::ModelCheckConfig config;
    config.dt_s = options->dt_s;
    config.substeps = options->substeps;
    config.drag = options->drag == "on";
    // The shipped parameters; drag on uses their drag_per_s.
    const models::PointMassParams params = models::load_point_mass_params(
        config.drag ? "drag_enabled: true" : "", "<model-check --drag>");
    const models::ModelCheckResult result = models::run_model_check(config, params);
    if (options->json)
      print_json(result);
    else
      print_table(result);
    return result.pass ? 0 : 1;
  };
}

}  // namespace kestrel::cli
