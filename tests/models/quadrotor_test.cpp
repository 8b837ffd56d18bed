// models/quadrotor: the simulated plant. CVODE integrates the same ODE with the delayed
// commands held (an independent check of the RK4 sub-stepping and of the exact latency);
// hover holds; the limits (tilt, thrust) hold; wind moves the vehicle through the drag;
// advancing the plant never allocates.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <random>

#include "models/cvode_reference/cvode_reference.hpp"
#include "models/quadrotor/quadrotor.hpp"

// Counts heap allocations so a test can assert the real-time path makes none.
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

namespace kestrel::models {
namespace {

constexpr Nanoseconds kMs = 1'000'000;

QuadrotorCommand cmd(double ax, double ay, double az, double yaw) {
  QuadrotorCommand c;
  c.accel_mps2 = Eigen::Vector3d(ax, ay, az);
  c.yaw_rad = yaw;
  return c;
}

double quaternion_distance(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return std::min((a.coeffs() - b.coeffs()).norm(), (a.coeffs() + b.coeffs()).norm());
}

TEST(QuadrotorParams, ShippedDefaults) {
  const QuadrotorParams p = load_quadrotor_params();
  EXPECT_DOUBLE_EQ(p.mass_kg, 0.73);
  EXPECT_DOUBLE_EQ(p.thrust_to_weight, 2.9);
  EXPECT_DOUBLE_EQ(p.latency_s, 0.02);
  EXPECT_DOUBLE_EQ(p.substep_s, 0.002);
  EXPECT_FALSE(p.wind_enabled);
  EXPECT_THROW(load_quadrotor_params("tau_attitude_s: -1"), ConfigError);
  EXPECT_THROW(load_quadrotor_params("no_such_key: 1"), ConfigError);
}

// The plant (RK4, 2 ms, exact latency) against CVODE on the same ODE: commands change
// every 100 ms (including tilt- and thrust-limited ones) and take effect latency later.
TEST(QuadrotorPlant, MatchesCvodeWithCommandsHeld) {
  for (double latency : {0.0, 0.02, 0.013}) {
    QuadrotorParams prm = load_quadrotor_params();
    prm.latency_s = latency;
    const std::vector<QuadrotorCommand> commands = {
        cmd(0, 0, 9.81, 0),   cmd(3, -2, 12, 0.5),
        cmd(-6, 4, 7, -1.0),  cmd(25, 0, 9.81, 2.0),  // tilt-limited
        cmd(0, 0, 40, 2.5),   cmd(1, 1, -3, -2.8),
        cmd(-8, -6, 15, 3.1), cmd(0, 0, 9.81, 0.0)};
    const Nanoseconds hold_ns = 100 * kMs;
    QuadrotorPlant plant(prm);
    plant.reset(0, Eigen::Vector3d(1, 2, 3), 0.0);

    PlantTarget held = plant_target(cmd(0, 0, prm.gravity_mps2, 0.0), prm);
    CvodeIntegrator cvode(kPlantDim, [&](double, const double* x, double* dx) {
      Eigen::Map<PlantVector> out(dx);
      out = plant_derivative(Eigen::Map<const PlantVector>(x), held, Eigen::Vector3d::Zero(), prm);
    });
    PlantVector ref = to_vector(plant.state());
    double t_ref = 0.0;
    double worst_p = 0, worst_v = 0, worst_q = 0, worst_t = 0;
    auto compare = [&](Nanoseconds t) {
      plant.advance_to(t);
      const QuadrotorState s = plant.state();
      worst_p = std::max(worst_p, (s.position_m - ref.segment<3>(0)).cwiseAbs().maxCoeff());
      worst_v = std::max(worst_v, (s.velocity_mps - ref.segment<3>(3)).cwiseAbs().maxCoeff());
      const Eigen::Quaterniond qr(ref(6), ref(7), ref(8), ref(9));
      worst_q = std::max(worst_q, quaternion_distance(s.orientation, qr.normalized()));
      worst_t = std::max(worst_t, std::abs(s.thrust_mps2 - ref(10)));
    };
    // Reference: piecewise constant target, switching at k * hold + latency.
    const double latency_exact = to_seconds(from_seconds(latency));
    std::vector<double> switches;
    for (std::size_t k = 0; k < commands.size(); ++k)
      switches.push_back(to_seconds(k * hold_ns) + latency_exact);
    std::size_t next_switch = 0;
    const Nanoseconds end_ns = static_cast<Nanoseconds>(commands.size()) * hold_ns + 50 * kMs;
    Nanoseconds t_plant = 0;
    cvode.reset(0.0, ref.data());
    for (Nanoseconds t = 0; t <= end_ns; t += 10 * kMs) {
      const std::size_t k = static_cast<std::size_t>(t / hold_ns);
      if (t % hold_ns == 0 && k < commands.size()) {
        plant.advance_to(t);
        plant.command(t, commands[k]);
      }
      // Reference up to t, restarting at each switch it passes.
      const double t_s = to_seconds(t);
      while (next_switch < switches.size() && switches[next_switch] <= t_s) {
        cvode.advance_to(switches[next_switch], ref.data());
        t_ref = switches[next_switch];
        held = plant_target(commands[next_switch], prm);
        cvode.reset(t_ref, ref.data());
        ++next_switch;
      }
      cvode.advance_to(t_s, ref.data());
      t_ref = t_s;
      compare(t);
      t_plant = t;
    }
    std::printf(
        "latency %.3f s: max error p %.2e m, v %.2e m/s, q %.2e, T %.2e m/s^2 over %.2f s\n",
        latency, worst_p, worst_v, worst_q, worst_t, to_seconds(t_plant));
    EXPECT_LT(worst_p, 1e-6);
    EXPECT_LT(worst_v, 1e-6);
    EXPECT_LT(worst_q, 1e-6);
    EXPECT_LT(worst_t, 5e-6);  // relative 2.5e-7 of the 19 m/s^2 thrust-limited jump
    // The flight went somewhere: the comparison is not of two resting vehicles.
    EXPECT_GT((plant.state().position_m - Eigen::Vector3d(1, 2, 3)).norm(), 0.5);
  }
}

TEST(QuadrotorPlant, HoverHoldsAltitude) {
  QuadrotorPlant plant(load_quadrotor_params());
  plant.reset(0, Eigen::Vector3d(0, 0, 2), 0.7);
  for (Nanoseconds t = 0; t <= 10'000 * kMs; t += 2 * kMs) {
    plant.command(t, cmd(0, 0, 9.81, 0.7));
    plant.advance_to(t);
  }
  const QuadrotorState s = plant.state();
  EXPECT_LT((s.position_m - Eigen::Vector3d(0, 0, 2)).norm(), 1e-9);
  EXPECT_LT(s.velocity_mps.norm(), 1e-9);
  EXPECT_NEAR(s.yaw_rad(), 0.7, 1e-9);
  EXPECT_NEAR(s.thrust_accel_mps2().z(), 9.81, 1e-9);
}

TEST(QuadrotorPlant, NothingMovesBeforeTheLatencyHasPassed) {
  QuadrotorParams prm = load_quadrotor_params();
  QuadrotorPlant plant(prm);
  plant.reset(0, Eigen::Vector3d::Zero(), 0.0);
  plant.command(0, cmd(5, 0, 15, 0));
  plant.advance_to(from_seconds(prm.latency_s));
  EXPECT_LT(plant.state().velocity_mps.norm(), 1e-12);
  EXPECT_NEAR(plant.state().thrust_mps2, 9.81, 1e-12);
  plant.advance_to(from_seconds(prm.latency_s) + 2 * kMs);
  EXPECT_GT(plant.state().thrust_mps2, 9.81 + 0.1);
}

TEST(QuadrotorPlant, TiltAndThrustLimitsHold) {
  const QuadrotorParams prm = load_quadrotor_params();
  QuadrotorPlant plant(prm);
  plant.reset(0, Eigen::Vector3d::Zero(), 0.0);
  plant.command(0, cmd(30, 0, 9.81, 0));  // asks for 72 deg
  double max_tilt = 0;
  for (Nanoseconds t = 0; t <= 1000 * kMs; t += 2 * kMs) {
    plant.advance_to(t);
    const Eigen::Vector3d z = plant.state().orientation * Eigen::Vector3d::UnitZ();
    max_tilt = std::max(max_tilt, std::acos(std::clamp(z.z(), -1.0, 1.0)));
  }
  EXPECT_LE(max_tilt, prm.tilt_max_rad + 1e-9);
  EXPECT_NEAR(max_tilt, prm.tilt_max_rad, 1e-3);  // it gets there (1 s >> 60 ms)
  // Vertical part kept: thrust = g / cos(tilt_max), so the vehicle holds altitude.
  EXPECT_NEAR(plant.state().thrust_accel_mps2().z(), 9.81, 1e-3);

  plant.reset(0, Eigen::Vector3d::Zero(), 0.0);
  plant.command(0, cmd(0, 0, 100, 0));
  plant.advance_to(1000 * kMs);
  EXPECT_NEAR(plant.state().thrust_mps2, prm.thrust_to_weight * prm.gravity_mps2, 1e-6);

  plant.reset(0, Eigen::Vector3d::Zero(), 0.0);
  plant.command(0, cmd(0, 0, -50, 0));  // "pull down": never negative thrust
  plant.advance_to(1000 * kMs);
  EXPECT_NEAR(plant.state().thrust_mps2, prm.min_thrust_to_weight * prm.gravity_mps2, 1e-6);
}

TEST(QuadrotorPlant, NonFiniteCommandIsIgnored) {
  QuadrotorPlant plant(load_quadrotor_params());
  plant.reset(0, Eigen::Vector3d::Zero(), 0.0);
  plant.command(0, cmd(NAN, 0, 9.81, 0));
  plant.command(2 * kMs, cmd(0, 0, 9.81, INFINITY));
  plant.advance_to(1000 * kMs);
  const QuadrotorState s = plant.state();
  EXPECT_TRUE(s.position_m.allFinite() && s.velocity_mps.allFinite());
  EXPECT_LT(s.position_m.norm(), 1e-12);
}

TEST(QuadrotorPlant, SteadyWindCarriesAHoveringVehicleThroughTheDrag) {
  QuadrotorParams prm = load_quadrotor_params();
  prm.wind_enabled = true;
  prm.gust_sigma_mps = 0.0;
  prm.wind_mean_mps = Eigen::Vector3d(2.0, -1.0, 0.0);
  QuadrotorPlant plant(prm);
  plant.reset(0, Eigen::Vector3d::Zero(), 0.0);
  plant.advance_to(30'000 * kMs);  // 30 s >> 1 / 0.35 s
  EXPECT_NEAR(plant.state().velocity_mps.x(), 2.0, 1e-3);
  EXPECT_NEAR(plant.state().velocity_mps.y(), -1.0, 1e-3);
}

TEST(QuadrotorPlant, GustsAreSeededAndHaveTheirSigma) {
  QuadrotorParams prm = load_quadrotor_params();
  prm.wind_enabled = true;
  auto run = [&](std::uint64_t seed, double* sigma) {
    QuadrotorPlant plant(prm, seed);
    plant.reset(0, Eigen::Vector3d::Zero(), 0.0);
    double sum2 = 0;
    int n = 0;
    for (Nanoseconds t = 0; t < 600'000 * kMs; t += 100 * kMs) {
      plant.advance_to(t);
      sum2 += plant.wind_mps().squaredNorm() / 3.0;
      ++n;
    }
    if (sigma) *sigma = std::sqrt(sum2 / n);
    return plant.state().position_m;
  };
  double sigma = 0;
  const Eigen::Vector3d a = run(5, &sigma), b = run(5, nullptr), c = run(6, nullptr);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  std::printf("gust rms over 600 s: %.3f m/s (sigma %.3f)\n", sigma, prm.gust_sigma_mps);
  EXPECT_NEAR(sigma, prm.gust_sigma_mps, 0.2 * prm.gust_sigma_mps);  // 300 correlation times
}

TEST(QuadrotorPlant, RingCoalescesFastCommandsAndStaysBounded) {
  const QuadrotorParams prm = load_quadrotor_params();
  QuadrotorPlant plant(prm);
  plant.reset(0, Eigen::Vector3d::Zero(), 0.0);
  // One command every 0.5 ms, faster than the sub-step: never more pending than the ring.
  for (Nanoseconds t = 0; t <= 200 * kMs; t += kMs / 2) {
    plant.command(t, cmd(1, 0, 9.81, 0));
    plant.advance_to(t);
  }
  EXPECT_LE(plant.latency_ring_capacity(),
            static_cast<std::size_t>(prm.latency_s / prm.substep_s) + 3);
  EXPECT_DOUBLE_EQ(plant.command_in_effect().accel_mps2.x(), 1.0);
}

TEST(QuadrotorPlant, StepAndCommandNeverAllocate) {
  QuadrotorParams prm = load_quadrotor_params();
  prm.wind_enabled = true;
  QuadrotorPlant plant(prm, 3);
  plant.reset(0, Eigen::Vector3d::Zero(), 0.0);
  const long before = g_allocations.load();
  for (Nanoseconds t = 0; t <= 2000 * kMs; t += 2 * kMs) {
    plant.command(t, cmd(std::sin(t * 1e-9), 0, 10, 0.1));
    plant.advance_to(t);
    volatile double sink = plant.state().position_m.x();
    (void)sink;
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
}

}  // namespace
}  // namespace kestrel::models
