#pragma once
// Test helpers for the scheduler tests: a producer that publishes its job index and a
// probe that records what each of its jobs saw.
#include <memory>
#include <string>
#include <vector>

#include "executive/scheduler.hpp"
#include "plugins/test_plugins/sample.hpp"

namespace kestrel::testing_support {

using test_plugins::Sample;

// Publishes one Sample per job: sequence = job index, release_ns = the release.
class JobIndexSource final : public Plugin {
 public:
  void configure(PluginContext& ctx) override { out_ = &ctx.output<Sample>("out"); }
  void step(const StepContext& ctx) override {
    Sample s;
    s.sequence = ctx.job_index;
    s.job_index = ctx.job_index;
    s.release_ns = ctx.release_ns;
    out_->publish(s);
  }

 private:
  OutputPort<Sample>* out_ = nullptr;
};

// Records, per job: its release, the sequences popped from `fifo` and the sequence of
// `latest` (-1 when empty). Inputs are optional (unconnected ports read nothing).
class Probe final : public Plugin {
 public:
  struct Seen {
    Nanoseconds release_ns = 0;
    std::int64_t job_index = 0;
    std::vector<std::int64_t> popped;
    std::int64_t latest = -1;
  };
  explicit Probe(std::size_t reserve_jobs = 0, bool record_inputs = true)
      : record_inputs_(record_inputs) {
    releases.reserve(reserve_jobs);
  }
  void configure(PluginContext& ctx) override {
    fifo_ = &ctx.input<Sample>("fifo", Wiring::kOptional);
    latest_ = &ctx.input<Sample>("latest", Wiring::kOptional);
  }
  void step(const StepContext& ctx) override {
    releases.push_back(ctx.release_ns);
    if (!record_inputs_) return;
    Seen s;
    s.release_ns = ctx.release_ns;
    s.job_index = ctx.job_index;
    Sample v;
    while (fifo_->pop(v)) s.popped.push_back(v.sequence);
    if (const Sample* l = latest_->latest()) s.latest = l->sequence;
    seen.push_back(std::move(s));
  }
  std::vector<Nanoseconds> releases;
  std::vector<Seen> seen;

 private:
  bool record_inputs_;
  InputPort<Sample>* fifo_ = nullptr;
  InputPort<Sample>* latest_ = nullptr;
};

inline TaskSetup task(std::string name, std::unique_ptr<Plugin> plugin, Nanoseconds period_ns,
                      Nanoseconds offset_ns = 0, Nanoseconds deadline_ns = 0, int worker = 0) {
  TaskSetup t;
  t.spec.name = std::move(name);
  t.spec.plugin = "test";
  t.plugin = std::move(plugin);
  t.spec.period_ns = period_ns;
  t.spec.offset_ns = offset_ns;
  t.spec.deadline_ns = deadline_ns;
  t.spec.worker = worker;
  return t;
}

}  // namespace kestrel::testing_support
