// slow_task: busy-waits `busy_us` microseconds of wall-clock time in job `first_slow_job`
// and every `every_n`-th job after it (for deadline-miss tests), then publishes one Sample on
// `out`. It can also fail on purpose: `fail_at_job` throws from step() at that job,
// `fail_in_configure` throws from configure() (for the error-path tests).
#include <time.h>

#include <stdexcept>

#include "executive/plugin.hpp"
#include "plugins/test_plugins/sample.hpp"

namespace kestrel::test_plugins {
namespace {

constexpr const char* kDefaults = R"(
busy_us: 1000            # busy-wait per slow job, microseconds
first_slow_job: 0        # the first slow job
every_n: 1               # then every n-th job after it is slow (1: all)
fail_at_job: -1          # -1: never throw from step()
fail_in_configure: false
)";

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

class SlowTask final : public Plugin {
 public:
  void configure(PluginContext& ctx) override {
    const Params p = Params::overlay(
        Params::from_text(kDefaults, "slow_task defaults", ctx.task_name()), ctx.params());
    if (p.get_bool("fail_in_configure"))
      throw std::runtime_error("slow_task: fail_in_configure is set");
    busy_ns_ = p.get_int("busy_us") * 1000;
    every_n_ = p.get_int("every_n");
    if (every_n_ < 1) p.fail("every_n", "must be >= 1 (got " + std::to_string(every_n_) + ")");
    first_slow_job_ = p.get_int("first_slow_job");
    fail_at_job_ = p.get_int("fail_at_job");
    out_ = &ctx.output<Sample>("out");
  }
  void step(const StepContext& ctx) override {
    if (ctx.job_index == fail_at_job_) throw std::runtime_error("slow_task: fail_at_job reached");
    if (ctx.job_index >= first_slow_job_ && (ctx.job_index - first_slow_job_) % every_n_ == 0) {
      const std::int64_t until = now_ns() + busy_ns_;
      while (now_ns() < until) {}
      ++slow_jobs_;
    }
    Sample s;
    s.sequence = count_++;
    s.job_index = ctx.job_index;
    s.release_ns = ctx.release_ns;
    s.payload = static_cast<std::uint64_t>(s.sequence);
    out_->publish(s);
  }
  void report(Report& r) const override { r.add("slow_jobs", slow_jobs_); }

 private:
  OutputPort<Sample>* out_ = nullptr;
  std::int64_t busy_ns_ = 0, every_n_ = 1, first_slow_job_ = 0, fail_at_job_ = -1;
  std::int64_t count_ = 0, slow_jobs_ = 0;
};

}  // namespace
KESTREL_REGISTER_PLUGIN("slow_task", SlowTask);
}  // namespace kestrel::test_plugins
