// tick_sum: adds up the values of every Tick it receives on input `in`.
// Reports `items`, `sum` and `jobs`.
#include "executive/plugin.hpp"
#include "tick.hpp"

namespace example {

class TickSum final : public kestrel::Plugin {
 public:
  void configure(kestrel::PluginContext& ctx) override { in_ = &ctx.input<Tick>("in"); }
  void step(const kestrel::StepContext&) override {
    Tick t;
    while (in_->pop(t)) {
      sum_ += t.value;
      ++items_;
    }
    ++jobs_;
  }
  void report(kestrel::Report& r) const override {
    r.add("items", items_);
    r.add("sum", sum_);
    r.add("jobs", jobs_);
  }

 private:
  kestrel::InputPort<Tick>* in_ = nullptr;
  std::int64_t items_ = 0, sum_ = 0, jobs_ = 0;
};

}  // namespace example

KESTREL_PLUGIN_MODULE("tick_sum", example::TickSum);
