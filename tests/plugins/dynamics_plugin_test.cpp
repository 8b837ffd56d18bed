// plugins/dynamics: the plant in the loop, driven by hand through its ports (no
// scheduler). Hover holds; a step response shows the lag and latency the PLANT was
// given (not the MPC model's); bad commands never reach the integrator; the estimate
// noise has the configured sigma and rate; runs are reproducible from the seed.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <new>
#include <random>
#include <string>
#include <vector>

#include "executive/testing.hpp"
#include "plugins/dynamics/dynamics_plugin.hpp"
#include "plugins/messages/messages.hpp"

namespace {
std::atomic<long> g_allocations{0};
}
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace kestrel::dynamics {
namespace {

using msg::AccelerationCommand;
using msg::VehicleState;
constexpr Nanoseconds kMs = 1'000'000;
constexpr Nanoseconds kPeriod = 2 * kMs;  // 500 Hz, as in the flight wiring

class CountingDiagnostics final : public Diagnostics {
 public:
  void warn(std::string_view topic, std::string_view) override {
    if (topic == "dynamics.command_rejected") ++rejected;
    if (topic == "dynamics.command_clamped") ++clamped;
    if (topic == "dynamics.command_timeout") ++timeouts;
  }
  int rejected = 0, clamped = 0, timeouts = 0;
};

// The plant's responses are measured on one command held for seconds: the command
// watchdog (max_command_age_s) is off unless a test sets it.
std::string watchdog_off_unless_set(const std::string& params_yaml) {
  if (params_yaml.find("max_command_age_s") != std::string::npos) return params_yaml;
  return "max_command_age_s: 1.0e6\n" + params_yaml;
}

struct Harness {
  explicit Harness(const std::string& params_yaml = "", const std::string& shared_yaml = "")
      : ctx("dynamics",
            Params::from_text(watchdog_off_unless_set(params_yaml), "<test params>", "dynamics"),
            kPeriod, "", Params::from_text(shared_yaml, "<test shared_params>")) {
    plugin = PluginRegistry::instance().create("dynamics");
    plugin->configure(ctx);
    dynamics = dynamic_cast<DynamicsPlugin*>(plugin.get());
    ctx.find_input<AccelerationCommand>("command")->bind(&command);
    truth_port = ctx.find_output<VehicleState>("true_state");
    estimate_port = ctx.find_output<VehicleState>("estimate");
  }
  Nanoseconds now() const { return k * kPeriod; }
  void step() {
    StepContext s = testing::step_at(now(), kPeriod, k);
    s.diagnostics = &diagnostics;
    plugin->step(s);
    for (const auto& v : truth_port->staged()) truths.push_back(v);
    for (const auto& v : estimate_port->staged()) estimates.push_back(v);
    truth_port->clear_staged();
    estimate_port->clear_staged();
    ++k;
  }
  void run_for(Nanoseconds duration) {
    const Nanoseconds end = now() + duration;
    while (now() < end) step();
  }
  void send(double ax, double ay, double az, double yaw = 0.0) {
    AccelerationCommand c;
    c.t_ns = now();
    c.accel_mps2 = Eigen::Vector3d(ax, ay, az);
    c.yaw_rad = yaw;
    c.source = msg::CommandSource::kMpc;
    command.push(c);
  }

  PluginContext ctx;
  std::unique_ptr<Plugin> plugin;
  DynamicsPlugin* dynamics = nullptr;
  testing::Feed<AccelerationCommand> command;
  OutputPort<VehicleState>* truth_port = nullptr;
  OutputPort<VehicleState>* estimate_port = nullptr;
  CountingDiagnostics diagnostics;
  std::vector<VehicleState> truths, estimates;
  std::int64_t k = 0;
};

// Fits y(t) = y_final (1 - exp(-(t - t0) / tau)) on the samples between 10 % and 90 %:
// ln(1 - y / y_final) = -(t - t0) / tau is a straight line.
struct LagFit {
  double tau_s = 0, start_s = 0;
};
LagFit fit_first_order(const std::vector<double>& t, const std::vector<double>& y, double y_final) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double r = y[i] / y_final;
    if (r < 0.1 || r > 0.9) continue;
    const double ly = std::log(1.0 - r);
    sx += t[i];
    sy += ly;
    sxx += t[i] * t[i];
    sxy += t[i] * ly;
    ++n;
  }
  EXPECT_GE(n, 5) << "too few samples on the rise";
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  const double intercept = (sy - slope * sx) / n;
  LagFit fit;
  fit.tau_s = -1.0 / slope;
  fit.start_s = intercept * fit.tau_s;
  return fit;
}

TEST(DynamicsPlugin, RegisteredWithItsPorts) {
  ASSERT_TRUE(PluginRegistry::instance().contains("dynamics"));
  Harness h;
  ASSERT_NE(h.dynamics, nullptr);
  EXPECT_NE(h.ctx.find_input<AccelerationCommand>("command"), nullptr);
  EXPECT_NE(h.truth_port, nullptr);
  EXPECT_NE(h.estimate_port, nullptr);
}

TEST(DynamicsPlugin, HoversAtTheStartBeforeAnyCommandAndOnAHoverCommand) {
  Harness h("start_m: [3, -2, 4]\nstart_yaw_rad: 0.4");
  h.run_for(5000 * kMs);  // no command at all
  ASSERT_FALSE(h.truths.empty());
  EXPECT_LT((h.truths.back().position_m - Eigen::Vector3d(3, -2, 4)).norm(), 1e-9);
  EXPECT_NEAR(h.truths.back().yaw_rad, 0.4, 1e-9);
  h.send(0, 0, msg::kGravity_mps2, 0.4);
  h.run_for(5000 * kMs);
  double worst_altitude = 0;
  for (const auto& s : h.truths)
    worst_altitude = std::max(worst_altitude, std::abs(s.position_m.z() - 4.0));
  EXPECT_LT(worst_altitude, 1e-9);
  EXPECT_LT(h.truths.back().velocity_mps.norm(), 1e-9);
  // true_state every job, stamped with the job's deadline.
  EXPECT_EQ(static_cast<std::int64_t>(h.truths.size()), h.k);
  EXPECT_EQ(h.truths.back().t_ns, h.k * kPeriod);
}

// The plant is given its own lag and latency, different from the MPC model's
// (tau_x = 1 / 6.10 = 164 ms, tau_z = 1 / 15.8 = 63 ms, no latency); the response must
// show the plant's.
TEST(DynamicsPlugin, StepResponseShowsThePlantsLagAndLatency) {
  const double latency_s = 0.03, tau_attitude_s = 0.08, tau_thrust_s = 0.04;
  const std::string params =
      "plant: {latency_s: 0.03, tau_attitude_s: 0.08, tau_thrust_s: 0.04, drag_per_s: [0, 0, 0]}";
  {
    // Horizontal: a_x follows the tilt, i.e. the attitude lag.
    Harness h(params);
    h.run_for(100 * kMs);
    const double t_cmd = to_seconds(h.now());
    h.send(2.0, 0.0, msg::kGravity_mps2);
    const std::size_t first = h.truths.size();
    h.run_for(600 * kMs);
    std::vector<double> t, y;
    double t_first_move = NAN;
    for (std::size_t i = first; i < h.truths.size(); ++i) {
      t.push_back(to_seconds(h.truths[i].t_ns));
      y.push_back(h.truths[i].thrust_accel_mps2.x());
      if (std::isnan(t_first_move) && std::abs(y.back()) > 1e-9) t_first_move = t.back();
    }
    const LagFit fit = fit_first_order(t, y, 2.0);
    std::printf(
        "horizontal step: delay %.4f s (given %.3f), tau %.4f s (given %.3f; MPC model %.3f)\n",
        fit.start_s - t_cmd, latency_s, fit.tau_s, tau_attitude_s, 1 / 6.10);
    EXPECT_NEAR(fit.start_s - t_cmd, latency_s, 0.002);
    EXPECT_NEAR(fit.tau_s, tau_attitude_s, 0.05 * tau_attitude_s);
    EXPECT_GT(std::abs(fit.tau_s - 1 / 6.10), 0.05);
    // Nothing at all moves before the latency has passed (first sample after it).
    EXPECT_GT(t_first_move - t_cmd, latency_s - 1e-9);
    EXPECT_LE(t_first_move - t_cmd, latency_s + to_seconds(kPeriod) + 1e-9);
    EXPECT_NEAR(h.truths.back().thrust_accel_mps2.x(), 2.0, 5e-3);  // e^(-570/80) left
  }
  {
    // Vertical: a_z follows the thrust (motor) lag; the attitude stays level.
    Harness h(params);
    h.run_for(100 * kMs);
    const double t_cmd = to_seconds(h.now());
    h.send(0.0, 0.0, 12.0);
    const std::size_t first = h.truths.size();
    h.run_for(400 * kMs);
    std::vector<double> t, y;
    for (std::size_t i = first; i < h.truths.size(); ++i) {
      t.push_back(to_seconds(h.truths[i].t_ns));
      y.push_back(h.truths[i].thrust_accel_mps2.z() - msg::kGravity_mps2);
    }
    const LagFit fit = fit_first_order(t, y, 12.0 - msg::kGravity_mps2);
    std::printf(
        "vertical step: delay %.4f s (given %.3f), tau %.4f s (given %.3f; MPC model %.3f)\n",
        fit.start_s - t_cmd, latency_s, fit.tau_s, tau_thrust_s, 1 / 15.8);
    EXPECT_NEAR(fit.start_s - t_cmd, latency_s, 0.001);
    EXPECT_NEAR(fit.tau_s, tau_thrust_s, 0.02 * tau_thrust_s);
  }
}

TEST(DynamicsPlugin, NonFiniteCommandIsRejectedAndTheLastGoodOneHeld) {
  Harness h;
  h.send(1.0, 0.0, 10.0);
  h.run_for(200 * kMs);
  h.send(NAN, 0.0, 10.0);
  h.run_for(200 * kMs);  // read 100 times: counted once
  h.send(0.0, INFINITY, 10.0);
  h.run_for(200 * kMs);
  h.send(0.0, 0.0, 10.0, NAN);
  h.run_for(200 * kMs);
  EXPECT_EQ(h.dynamics->commands_rejected(), 3);
  EXPECT_EQ(h.diagnostics.rejected, 3);
  EXPECT_EQ(h.dynamics->plant().command_in_effect().accel_mps2, Eigen::Vector3d(1.0, 0.0, 10.0));
  for (const auto& s : h.truths) {
    ASSERT_TRUE(s.position_m.allFinite() && s.velocity_mps.allFinite() &&
                s.thrust_accel_mps2.allFinite());
    ASSERT_TRUE(s.orientation.coeffs().allFinite());
  }
  Report report;
  h.plugin->report(report);
  bool found = false;
  for (const auto& [key, value] : report.fields())
    if (key == "commands_rejected") found = value == "3";
  EXPECT_TRUE(found);
}

TEST(DynamicsPlugin, OutOfBoundsCommandIsClamped) {
  Harness h;
  h.send(30.0, 40.0, 30.0);  // |a_xy| = 50 > 10, a_z = 30 > 15
  h.run_for(100 * kMs);
  EXPECT_EQ(h.dynamics->commands_clamped(), 1);
  EXPECT_EQ(h.diagnostics.clamped, 1);
  const Eigen::Vector3d applied = h.dynamics->plant().command_in_effect().accel_mps2;
  EXPECT_NEAR(applied.x(), 6.0, 1e-12);  // direction kept, length 10
  EXPECT_NEAR(applied.y(), 8.0, 1e-12);
  EXPECT_NEAR(applied.z(), 15.0, 1e-12);
  h.send(0.0, 0.0, 1.0);  // a_z below 5
  h.run_for(100 * kMs);
  EXPECT_EQ(h.dynamics->commands_clamped(), 2);
  EXPECT_NEAR(h.dynamics->plant().command_in_effect().accel_mps2.z(), 5.0, 1e-12);
}

TEST(DynamicsPlugin, EstimateNoiseHasItsSigmaAndRate) {
  Harness h("", "noise: stereo\nseed: 42");
  std::printf("seed 42\n");
  h.run_for(20'000 * kMs);
  // 200 Hz on average (published at the first job at or after each 5 ms mark).
  const double rate = h.estimates.size() / 20.0;
  EXPECT_NEAR(rate, 200.0, 1.0);
  std::vector<double> dp;
  double mean = 0;
  std::size_t j = 0;
  for (const auto& e : h.estimates) {
    while (h.truths[j].t_ns != e.t_ns) ++j;  // the truth of the same instant
    for (int i = 0; i < 3; ++i) dp.push_back(e.position_m(i) - h.truths[j].position_m(i));
    EXPECT_EQ(e.velocity_mps,
              h.truths[j].velocity_mps);  // velocity sigma 0 (paper: positions only)
  }
  for (double d : dp) mean += d;
  mean /= dp.size();
  double var = 0;
  for (double d : dp) var += (d - mean) * (d - mean);
  const double sigma = std::sqrt(var / (dp.size() - 1));
  std::printf("estimate position noise: n %zu, mean %.5f m, sigma %.5f m (configured 0.05)\n",
              dp.size(), mean, sigma);
  EXPECT_NEAR(sigma, 0.05, 0.05 * 0.05);  // standard error of sigma ~0.6 % at n = 12000
  EXPECT_NEAR(mean, 0.0, 4 * 0.05 / std::sqrt(dp.size()));
}

TEST(DynamicsPlugin, NoNoiseByDefault) {
  Harness h;
  h.run_for(100 * kMs);
  ASSERT_FALSE(h.estimates.empty());
  for (const auto& e : h.estimates) {
    bool matched = false;
    for (const auto& s : h.truths)
      if (s.t_ns == e.t_ns)
        matched = s.position_m == e.position_m && s.velocity_mps == e.velocity_mps;
    EXPECT_TRUE(matched);
  }
}

TEST(DynamicsPlugin, SameSeedSameStates) {
  auto run = [](const std::string& seed) {
    Harness h("plant: {wind_enabled: true}", "noise: stereo\nseed: " + seed);
    std::mt19937_64 rng(9);
    std::uniform_real_distribution<double> u(-8, 8), w(6, 14);
    for (int i = 0; i < 60; ++i) {
      const double ax = u(rng), ay = u(rng), az = w(rng);
      h.send(ax, ay, az, 0.01 * i);
      h.run_for(34 * kMs);
    }
    return h;
  };
  const Harness a = run("7"), b = run("7"), c = run("8");
  ASSERT_EQ(a.truths.size(), b.truths.size());
  ASSERT_EQ(a.estimates.size(), b.estimates.size());
  for (std::size_t i = 0; i < a.truths.size(); ++i) {
    ASSERT_EQ(a.truths[i].position_m, b.truths[i].position_m) << i;
    ASSERT_EQ(a.truths[i].velocity_mps, b.truths[i].velocity_mps) << i;
    ASSERT_EQ(a.truths[i].orientation.coeffs(), b.truths[i].orientation.coeffs()) << i;
  }
  for (std::size_t i = 0; i < a.estimates.size(); ++i)
    ASSERT_EQ(a.estimates[i].position_m, b.estimates[i].position_m);
  EXPECT_NE(a.estimates.back().position_m, c.estimates.back().position_m);  // the seed matters
  EXPECT_NE(a.truths.back().position_m, c.truths.back().position_m);        // gusts too
}

TEST(DynamicsPlugin, StartPoseFromTheSceneFile) {
  const std::string path = std::string(KESTREL_BINARY_DIR) + "/dynamics_test_scene.yaml";
  {
    std::ofstream out(path);
    out << "name: test\nstart: [1.5, -2.0, 3.0]\nstart_yaw_rad: 0.5\ngoal: [40, 0, 2]\n"
           "obstacles:\n  - {type: cylinder, center: [10, 0, 0], radius: 0.5, height: 5}\n";
  }
  Harness h("start_m: [9, 9, 9]", "scene_file: " + path);
  h.step();
  EXPECT_LT((h.truths.back().position_m - Eigen::Vector3d(1.5, -2.0, 3.0)).norm(), 1e-12);
  EXPECT_NEAR(h.truths.back().yaw_rad, 0.5, 1e-12);

  {
    std::ofstream out(path);
    out << "goal: [40, 0, 2]\n";
  }
  try {
    Harness bad("", "scene_file: " + path);
    FAIL() << "expected ConfigError for a scene without start";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("start"), std::string::npos) << e.what();
  }
}

TEST(DynamicsPlugin, AnOldCommandCountsAsNoneAndThePlantBrakesToAHover) {
  Harness h("max_command_age_s: 0.1\nfailsafe_brake_kp_per_s: 2.5");
  h.send(12, 0, msg::kGravity_mps2);  // accelerate along x, then the command goes silent
  h.run_for(100 * kMs);               // age 0..98 ms: still followed
  EXPECT_EQ(h.dynamics->command_timeouts(), 0);
  const double vx_at_timeout = h.truths.back().velocity_mps.x();
  EXPECT_GT(vx_at_timeout, 0.3);
  h.run_for(4000 * kMs);
  EXPECT_EQ(h.dynamics->command_timeouts(), 1);  // one lapse, warned once
  EXPECT_EQ(h.dynamics->failsafe_jobs(), 1999);  // every job from 102 ms (age > 0.1 s) on
  EXPECT_EQ(h.diagnostics.timeouts, 1);
  EXPECT_LT(h.truths.back().velocity_mps.norm(), 0.01);  // braked, and holds
  double top = 0;
  for (const auto& t : h.truths) top = std::max(top, t.velocity_mps.x());
  EXPECT_LT(top, vx_at_timeout + 0.5);  // it did not keep accelerating on the old command
  // A fresh command ends the lapse and is flown again.
  for (int i = 0; i < 8; ++i) {
    h.send(0, 3, msg::kGravity_mps2);
    h.run_for(50 * kMs);
  }
  EXPECT_EQ(h.dynamics->failsafe_jobs(), 1999);
  EXPECT_GT(h.truths.back().velocity_mps.y(), 0.1);
}

TEST(DynamicsPlugin, ACommandUpToTheLimitIsStillFlown) {
  // The LET age of a 30 Hz MPC command reaches 58 ms; the default limit is 0.1 s.
  Harness h("max_command_age_s: 0.1");
  for (int i = 0; i < 60; ++i) {
    h.send(2.0, 0, msg::kGravity_mps2);
    h.run_for(58 * kMs);
  }
  EXPECT_EQ(h.dynamics->command_timeouts(), 0);
  EXPECT_EQ(h.dynamics->failsafe_jobs(), 0);
}

TEST(DynamicsPlugin, BadParametersNameTheKey) {
  EXPECT_THROW(Harness("no_such_key: 1"), ConfigError);
  EXPECT_THROW(Harness("plant: {latency_s: -1}"), ConfigError);
  EXPECT_THROW(Harness("max_command_age_s: 0"), ConfigError);
  EXPECT_THROW(Harness("", "noise: loud"), ConfigError);
}

TEST(DynamicsPlugin, StepNeverAllocates) {
  Harness h("plant: {wind_enabled: true}", "noise: stereo");
  h.truths.reserve(2000);
  h.estimates.reserve(2000);
  h.send(2, 1, 11);
  h.step();
  long during = 0;
  for (int i = 0; i < 1000; ++i) {
    if (i % 17 == 0) h.send(std::sin(i), 1, 10 + std::cos(i));  // Feed allocates: outside the count
    StepContext s = testing::step_at(h.now(), kPeriod, h.k);
    const long before = g_allocations.load();
    h.plugin->step(s);
    during += g_allocations.load() - before;
    h.truth_port->clear_staged();
    h.estimate_port->clear_staged();
    ++h.k;
  }
  EXPECT_EQ(during, 0);
}

}  // namespace
}  // namespace kestrel::dynamics
