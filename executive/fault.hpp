#pragma once
// Fault injection: faults a run applies on purpose, to exercise every fallback path
// (docs/executive.md, "Fault injection"). Given in the schedule's `faults:` list or with
// `kestrel run --fault SPEC`; both parse into a FaultSpec.
//
//   faults:
//     - {action: drop, target: perception.obstacles, from_s: 1.05}   # silent perception
//     - {action: solve_fail, target: mpc, round: 2, at_s: 3.0}       # a plugin's own fault
//     - {action: overrun, target: mpc, overrun_ms: 40, probability: 0.1, seed: 7}
//     - {action: delay, target: perception.obstacles, delay_ms: 150, from_s: 2.0}
//   kestrel run ... --fault drop@perception.obstacles,from_s=1.05
//                   --fault solve_fail@mpc,round=2,at_s=3.0
//
// When it fires: at_s = once, at the first event at or after that time; from_s / until_s
// = every event in [from, until); probability = each event in the window with that
// chance, decided by a hash of (seed, event number): seeded and deterministic, with no
// generator state shared between threads. An event is a commit for a channel fault and
// a job for a task fault; its time is the commit's (deadline) or the job's release.
//
// Actions carried out by the executive itself:
//   drop        (target task.port, an output): the job's values are not committed to
//               the port's channels (the readers keep the previous value)
//   freeze      (task.port): like drop, for ever from the first event on (from_s / at_s)
//   delay       (task.port, delay_ms): the job's values are held back and committed at the
//               producer's first deadline at or after (this deadline + delay_ms), in
//               order, ahead of that job's own values; a consumer sees them late (and
//               its staleness check sees their stamps as old)
//   nan         (task.port): the committed values get NaN in their numeric fields, or
//               `value` (a finite number, e.g. 1e20) (needs a `kestrel_poison(T&, double)`
//               for the message type, plugins/messages/messages.hpp)
//   kill_input  (task.port, an input): the job reads nothing from it (latest() is null,
//               pop() empty), as if the channel were cut
//   overrun     (task): the job busy-waits overrun_ms after its step (real clock: a
//               deadline miss when it passes the deadline; sim: counted in over_budget)
// Any other action is a plugin's own fault (target: the task): the plugin takes it in
// configure() with PluginContext::fault(action); one nobody takes is a configuration
// error. The MPC's: solve_fail (round: 1-based round whose solve fails, 0 = every
// round), nonfinite_solution (the accepted solution gets a NaN).
#include <atomic>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "executive/base/params.hpp"
#include "executive/base/time.hpp"

namespace kestrel {

struct FaultSpec {
  std::string action;
  std::string target;  // "task" or "task.port"
  Nanoseconds from_ns = 0;
  Nanoseconds until_ns = std::numeric_limits<Nanoseconds>::max();
  bool once = false;  // at_s: the first event at or after from_ns only
  double probability = 1.0;
  std::uint64_t seed = 0;
  int round = 0;                                            // solve_fail
  Nanoseconds overrun_ns = 0;                               // overrun
  Nanoseconds delay_ns = 0;                                 // delay
  double value = std::numeric_limits<double>::quiet_NaN();  // nan: what the fields get
  std::string where;  // "file:line: faults[i]" or "--fault SPEC", for messages

  std::string text() const;  // "drop@perception.obstacles" for logs and summaries
};

// The executive's own actions (the rest are plugin faults).
bool is_channel_fault(const std::string& action);  // drop, freeze, nan, delay
bool is_executive_fault(const std::string& action);

// Parses one `faults:` entry (a YAML map) or one --fault string. ConfigError naming
// `where`, the key and the value.
FaultSpec parse_fault(const YAML::Node& map, const std::string& where);
FaultSpec parse_fault_string(const std::string& spec);

// A fault armed for a run: decides, per event, whether it fires, and counts the firings.
// fires() is called by one thread per trigger (the producer's or the job's), allocates
// nothing and locks nothing.
class FaultTrigger {
 public:
  explicit FaultTrigger(FaultSpec spec) : spec_(std::move(spec)) {}
  FaultTrigger(const FaultTrigger& o) : spec_(o.spec_), done_(o.done_), fired_(o.fired()) {}

  // Whether the fault fires at event number `event` (a job index or a commit count) at
  // logical time `t_ns`.
  bool fires(Nanoseconds t_ns, std::uint64_t event) {
    if (done_ || t_ns < spec_.from_ns || t_ns >= spec_.until_ns) return false;
    if (spec_.probability < 1.0 && !chance(event)) return false;
    if (spec_.once) done_ = true;
    fired_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  const FaultSpec& spec() const { return spec_; }
  std::uint64_t fired() const { return fired_.load(std::memory_order_relaxed); }

 private:
  bool chance(std::uint64_t event) const;
  FaultSpec spec_;
  bool done_ = false;
  std::atomic<std::uint64_t> fired_{0};
};

}  // namespace kestrel
