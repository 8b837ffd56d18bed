// checksum_sink: hashes everything it receives on input `in`, with the job index, so two
// runs with the same traffic give the same hash. `read: pop` takes every visible value
// (fifo); `read: latest` samples the newest one each job. Optionally ends the run after
// `stop_after_jobs` jobs with outcome `stop_outcome` / `stop_exit_code`.
// Reports: hash (hex), items, jobs, empty_jobs, dropped.
#include <cinttypes>
#include <cstdio>

#include "executive/plugin.hpp"
#include "plugins/test_plugins/sample.hpp"

namespace kestrel::test_plugins {
namespace {

constexpr const char* kDefaults = R"(
read: pop              # pop | latest
stop_after_jobs: 0     # 0: never ask for a stop
stop_outcome: reached  # outcome name of that stop
stop_exit_code: 0
)";

class ChecksumSink final : public Plugin {
 public:
  void configure(PluginContext& ctx) override {
    const Params defaults = Params::from_text(kDefaults, "checksum_sink defaults", ctx.task_name());
    const Params p = Params::overlay(defaults, ctx.params());
    const std::string read = p.get_string("read");
    if (read != "pop" && read != "latest")
      p.fail("read", "must be pop or latest (got '" + read + "')");
    latest_ = read == "latest";
    stop_after_jobs_ = p.get_int("stop_after_jobs");
    stop_outcome_ = p.get_string("stop_outcome");
    stop_exit_code_ = static_cast<int>(p.get_int("stop_exit_code"));
    in_ = &ctx.input<Sample>("in");
  }
  void step(const StepContext& ctx) override {
    hash_ = fnv1a_word(hash_, static_cast<std::uint64_t>(ctx.job_index));
    std::int64_t got = 0;
    if (latest_) {
      const Sample* s = in_->latest();
      if (s != nullptr) {
        hash_ = hash_sample(hash_, *s);
        got = 1;
      } else {
        hash_ = fnv1a_word(hash_, 0xdeadbeefull);  // "nothing yet" is part of the traffic too
      }
    } else {
      Sample s;
      while (in_->pop(s)) {
        hash_ = hash_sample(hash_, s);
        ++got;
      }
    }
    items_ += got;
    empty_jobs_ += got == 0 ? 1 : 0;
    ++jobs_;
    if (stop_after_jobs_ > 0 && jobs_ == stop_after_jobs_ && ctx.run != nullptr)
      ctx.run->request_stop(stop_outcome_.c_str(), stop_exit_code_,
                            "checksum_sink: stop_after_jobs reached");
  }
  void report(Report& r) const override {
    char hex[24];
    std::snprintf(hex, sizeof hex, "%016" PRIx64, hash_);
    r.add("hash", std::string(hex));
    r.add("items", items_);
    r.add("jobs", jobs_);
    r.add("empty_jobs", empty_jobs_);
    r.add("dropped", static_cast<std::int64_t>(in_->dropped()));
  }

 private:
  InputPort<Sample>* in_ = nullptr;
  bool latest_ = false;
  std::uint64_t hash_ = kFnvOffset;
  std::int64_t items_ = 0, jobs_ = 0, empty_jobs_ = 0;
  std::int64_t stop_after_jobs_ = 0;
  std::string stop_outcome_;  // outlives the run: request_stop keeps the pointer
  int stop_exit_code_ = 0;
};

}  // namespace
KESTREL_REGISTER_PLUGIN("checksum_sink", ChecksumSink);
}  // namespace kestrel::test_plugins
