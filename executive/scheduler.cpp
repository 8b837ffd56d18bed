#include "executive/scheduler.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <thread>

#include "executive/channel.hpp"
#include "executive/diagnostics.hpp"
#include "executive/spsc_ring.hpp"

namespace kestrel {
namespace {

constexpr Nanoseconds kNever = std::numeric_limits<Nanoseconds>::max();

// An output fault's effect on one commit; when several fire, the larger wins (a drop over a
// delay over a nan).
constexpr std::uint8_t kFaultNan = 1, kFaultDelay = 2, kFaultDrop = 3;
std::uint8_t fault_kind(const std::string& action) {
  return action == "nan" ? kFaultNan : action == "delay" ? kFaultDelay : kFaultDrop;
}

// A task's job moves idle -> running -> done -> idle (committed by the dispatcher), or,
// when the dispatcher reaches the deadline first (real clock), running -> late -> idle
// (the worker commits when it finishes: publish late).
enum JobState : std::uint32_t { kIdle = 0, kRunning = 1, kDone = 2, kLate = 3 };

Nanoseconds monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<Nanoseconds>(ts.tv_sec) * kNanosecondsPerSecond + ts.tv_nsec;
}

void sleep_until_monotonic(Nanoseconds t) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t / kNanosecondsPerSecond);
  ts.tv_nsec = static_cast<long>(t % kNanosecondsPerSecond);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {}
}

std::size_t next_power_of_two(std::size_t n) {
  std::size_t p = 1;
  while (p < n) p <<= 1;
  return p;
}

struct Task;

class TaskRunControl final : public RunControl {
 public:
  explicit TaskRunControl(Task& task) : task_(task) {}
  void request_stop(const char* name, int exit_code, const char* detail) override;

 private:
  Task& task_;
};

struct Task {
  Task(std::size_t max_samples) : control(*this), timing(max_samples) {}
  // Setup.
  std::size_t index = 0;
  std::string name, plugin_name, where;
  Nanoseconds period = 0, offset = 0, deadline = 0;
  int priority = 0;
  int worker = 0;
  std::unique_ptr<PluginContext> context;  // owns the ports; outlives the plugin
  std::unique_ptr<Plugin> plugin;
  std::vector<ChannelBase*> inputs;        // latched at each release
  std::vector<ChannelBase*> out_channels;  // committed at each deadline
  // Faults (executive/fault.hpp). Out faults act on the channels of one output port.
  struct OutFault {
    FaultTrigger* trigger = nullptr;
    std::uint8_t kind = 0;              // kFaultNan, kFaultDelay or kFaultDrop (drop, freeze)
    std::vector<std::size_t> channels;  // indices into out_channels
  };
  std::vector<OutFault> out_faults;
  std::vector<std::uint8_t> channel_fault;  // per out channel, this commit: 0 or a kFault*
  std::vector<Nanoseconds> channel_delay;   // per out channel: its delay fault's delay, or 0
  std::vector<double> channel_fill;         // per out channel, this commit: a nan's value
  std::vector<std::pair<ChannelBase*, FaultTrigger*>> input_cuts;
  std::vector<FaultTrigger*> overruns;
  std::vector<PortBase*> outputs;
  std::string miss_topic;
  TaskRunControl control;
  TaskTimingRecorder timing;
  // Dispatcher-owned.
  std::int64_t next_k = 0;
  Nanoseconds next_release = 0;
  bool in_flight = false;  // released, and the dispatcher still has to commit it
  // The current job: written by the dispatcher before handing the job over.
  Nanoseconds job_release = 0, job_deadline = 0;
  std::int64_t job_k = 0;
  std::atomic<std::uint32_t> state{kIdle};
  // Written by the job (step), read by whoever commits it.
  bool stop_requested = false;
  const char* stop_name = "";
  int stop_exit_code = 0;
  const char* stop_detail = "";
  std::string error_detail;  // an exception from step() (the error path may allocate)
};

void TaskRunControl::request_stop(const char* name, int exit_code, const char* detail) {
  if (task_.stop_requested) return;  // the first request of a job counts
  task_.stop_requested = true;
  task_.stop_name = name != nullptr ? name : "stopped";
  task_.stop_exit_code = exit_code;
  task_.stop_detail = detail != nullptr ? detail : "";
}

struct Worker {
  std::unique_ptr<SpscRing<Task*>> queue;
  std::atomic<std::uint32_t> doorbell{0};
  std::thread thread;
  int index = 0;
};

std::pair<std::string, std::string> split_endpoint(const std::string& endpoint) {
  const auto dot = endpoint.find('.');
  if (dot == std::string::npos) return {endpoint, ""};
  return {endpoint.substr(0, dot), endpoint.substr(dot + 1)};
}

std::string port_list(const PluginContext& ctx, PortBase::Direction direction) {
  std::string out;
  for (const auto& p : ctx.ports())
    if (p->direction() == direction) out += (out.empty() ? "" : ", ") + p->name();
  return out.empty() ? std::string("none") : out;
}

}  // namespace

struct Scheduler::Impl {
  SchedulerOptions options;
  std::unique_ptr<RateLimitedDiagnostics> own_diagnostics;
  Diagnostics* diagnostics = nullptr;
  // Declared before `channels`, so destroyed after them: channels refer to ports.
  std::vector<std::unique_ptr<Task>> tasks;
  std::vector<std::unique_ptr<ChannelBase>> channels;
  std::vector<ChannelStats> channel_info;
  std::vector<Task*> release_order;
  std::vector<std::unique_ptr<Worker>> workers;
  std::vector<std::unique_ptr<FaultTrigger>> faults;  // options.faults, armed
  std::atomic<bool> workers_stop{false};
  bool real = false;
  bool inline_jobs = false;
  Nanoseconds start_mono = 0;  // CLOCK_MONOTONIC at logical time 0 (real clock)
  std::atomic<bool> stop_claimed{false};
  // Progress for other threads (relaxed: a snapshot for summary.json, not synchronisation).
  std::atomic<Nanoseconds> progress_now{0};
  std::atomic<std::int64_t> progress_misses{0}, progress_skips{0};
  std::atomic<Nanoseconds> stop_at{kNever};
  RunOutcome outcome;
  bool ran = false;
  bool stopped_plugins = false;
  std::atomic<bool> warned_affinity{false}, warned_priority{false};

  ~Impl() { stop_workers(); }

  Task* find_task(const std::string& name) const {
    for (const auto& t : tasks)
      if (t->name == name) return t.get();
    return nullptr;
  }

  void warn_once(std::atomic<bool>& flag, const std::string& text) {
    if (!flag.exchange(true)) std::fprintf(stderr, "kestrel: warning: %s\n", text.c_str());
  }

  void apply_thread_realtime(int cpu, int priority) {
    if (cpu >= 0) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(cpu, &set);
      const int rc = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
      if (rc != 0)
        warn_once(warned_affinity, "cannot pin threads to CPUs (CPU " + std::to_string(cpu) + ": " +
                                       std::strerror(rc) + "); running unpinned");
    }
    if (priority > 0) {
      sched_param param{};
      param.sched_priority = std::min(priority, sched_get_priority_max(SCHED_FIFO));
      const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
      if (rc != 0)
        warn_once(warned_priority,
                  std::string("SCHED_FIFO scheduling (realtime.fifo_priority / "
                              "worker_priorities) not granted (") +
                      std::strerror(rc) +
                      "); running at normal priority (needs CAP_SYS_NICE or an rtprio limit)");
    }
  }

  void claim_stop(const Task& task, Nanoseconds at, const char* name, int exit_code,
                  const char* detail) {
    if (stop_claimed.exchange(true, std::memory_order_acq_rel)) return;
    outcome.name = name;
    outcome.exit_code = exit_code;
    outcome.detail = std::string(detail);
    if (outcome.detail.empty()) outcome.detail = "requested by task '" + task.name + "'";
    stop_at.store(at, std::memory_order_release);
  }

  // Makes the job's staged outputs visible: on the dispatcher at the deadline, or on the
  // worker when the job finished late.
  void commit_outputs(Task& task) {
    if (task.out_faults.empty()) {
      for (ChannelBase* channel : task.out_channels) channel->commit();
    } else {
      commit_with_faults(task);
    }
    for (PortBase* port : task.outputs) port->discard_staged();
    if (task.stop_requested) {
      task.stop_requested = false;
      claim_stop(task, task.job_deadline, task.stop_name, task.stop_exit_code, task.stop_detail);
    }
  }

  void commit_with_faults(Task& task) {
    std::fill(task.channel_fault.begin(), task.channel_fault.end(), 0);
    // Values a delay held back and now due go first: they are older than this job's.
    for (std::size_t i = 0; i < task.out_channels.size(); ++i)
      if (task.channel_delay[i] > 0) task.out_channels[i]->commit_due(task.job_deadline);
    for (auto& f : task.out_faults) {
      // A commit with nothing staged is no event: an `at_s` fault waits for a value.
      if (!task.out_channels[f.channels.front()]->has_staged()) continue;
      if (!f.trigger->fires(task.job_deadline, static_cast<std::uint64_t>(task.job_k))) continue;
      for (std::size_t i : f.channels) {
        task.channel_fault[i] = std::max(task.channel_fault[i], f.kind);
        if (f.kind == kFaultNan) task.channel_fill[i] = f.trigger->spec().value;
      }
    }
    for (std::size_t i = 0; i < task.out_channels.size(); ++i) {
      ChannelBase* channel = task.out_channels[i];
      switch (task.channel_fault[i]) {
        case kFaultDrop: break;
        case kFaultDelay: channel->commit_delayed(task.job_deadline + task.channel_delay[i]); break;
        case kFaultNan: channel->commit_poisoned(task.channel_fill[i]); break;
        default: channel->commit(); break;
      }
    }
  }

  void run_job(Task& task) {
    const Nanoseconds start = monotonic_ns();
    const Nanoseconds jitter =
        real ? std::max<Nanoseconds>(0, start - (start_mono + task.job_release)) : 0;
    StepContext ctx;
    ctx.release_ns = task.job_release;
    ctx.deadline_ns = task.job_deadline;
    ctx.job_index = task.job_k;
    ctx.diagnostics = diagnostics;
    ctx.run = &task.control;
    try {
      task.plugin->step(ctx);
    } catch (const std::exception& e) {
      task.error_detail =
          "task '" + task.name + "' job " + std::to_string(task.job_k) + ": " + e.what();
      task.stop_requested = false;
      task.control.request_stop("error", 2, task.error_detail.c_str());
    } catch (...) {
      task.error_detail =
          "task '" + task.name + "' job " + std::to_string(task.job_k) + ": unknown exception";
      task.stop_requested = false;
      task.control.request_stop("error", 2, task.error_detail.c_str());
    }
    for (FaultTrigger* overrun : task.overruns)
      if (overrun->fires(task.job_release, static_cast<std::uint64_t>(task.job_k))) {
        const Nanoseconds until = monotonic_ns() + overrun->spec().overrun_ns;
        while (monotonic_ns() < until) {}
      }
    const Nanoseconds finish = monotonic_ns();
    task.timing.record_job(finish - start, jitter, finish - start > task.deadline);
    if (!real) {
      task.state.store(kDone, std::memory_order_release);
      if (!inline_jobs) task.state.notify_all();
      return;
    }
    std::uint32_t expected = kRunning;
    if (!task.state.compare_exchange_strong(expected, kDone, std::memory_order_acq_rel,
                                            std::memory_order_acquire)) {
      // kLate: the dispatcher passed the deadline before we finished. Publish late.
      task.timing.record_lateness(finish - (start_mono + task.job_deadline));
      commit_outputs(task);
      task.state.store(kIdle, std::memory_order_release);
    }
    task.state.notify_all();
  }

  void worker_loop(Worker& worker) {
    if (real) {
      const auto& rt = options.realtime;
      const int cpu = worker.index < static_cast<int>(rt.worker_cpus.size())
                          ? rt.worker_cpus[worker.index]
                          : -1;
      apply_thread_realtime(cpu, rt.worker_priority(worker.index));
    }
    for (;;) {
      const std::uint32_t bell = worker.doorbell.load(std::memory_order_acquire);
      Task* task = nullptr;
      while (worker.queue->try_pop(task)) run_job(*task);
      if (workers_stop.load(std::memory_order_acquire)) return;
      worker.doorbell.wait(bell, std::memory_order_acquire);
    }
  }

  void start_workers() {
    const std::size_t queue_capacity = next_power_of_two(tasks.size() + 1);
    for (int i = 0; i < options.workers; ++i) {
      auto w = std::make_unique<Worker>();
      w->index = i;
      w->queue = std::make_unique<SpscRing<Task*>>(queue_capacity);
      workers.push_back(std::move(w));
    }
    for (auto& w : workers) {
      Worker* raw = w.get();
      w->thread = std::thread([this, raw] { worker_loop(*raw); });
    }
  }

  void stop_workers() {
    workers_stop.store(true, std::memory_order_release);
    for (auto& w : workers) {
      w->doorbell.fetch_add(1, std::memory_order_release);
      w->doorbell.notify_all();
    }
    for (auto& w : workers)
      if (w->thread.joinable()) w->thread.join();
    workers.clear();
  }

  void release(Task& task, Nanoseconds t) {
    task.timing.record_release();
    const std::int64_t k = task.next_k++;
    task.next_release = release_time(task.offset, task.period, task.next_k);
    if (task.state.load(std::memory_order_acquire) != kIdle) {  // still running late
      task.timing.record_skip();
      progress_skips.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    task.job_release = t;
    task.job_deadline = t + task.deadline;
    task.job_k = k;
    for (ChannelBase* channel : task.inputs) channel->latch();
    for (auto& [channel, trigger] : task.input_cuts)
      channel->set_cut(trigger->fires(t, static_cast<std::uint64_t>(k)));
    task.state.store(kRunning, std::memory_order_relaxed);
    task.in_flight = true;
    if (inline_jobs) {
      run_job(task);
      return;
    }
    Worker& worker = *workers[static_cast<std::size_t>(task.worker % options.workers)];
    // Capacity > number of tasks, and each task has at most one job queued or running.
    while (!worker.queue->try_push(&task)) std::this_thread::yield();
    worker.doorbell.fetch_add(1, std::memory_order_release);
    worker.doorbell.notify_one();
  }

  void complete(Task& task, Nanoseconds t) {
    task.in_flight = false;
    if (real) {
      std::uint32_t expected = kRunning;
      if (task.state.compare_exchange_strong(expected, kLate, std::memory_order_acq_rel,
                                             std::memory_order_acquire)) {
        task.timing.record_miss(task.job_k, task.job_release, t);
        progress_misses.fetch_add(1, std::memory_order_relaxed);
        char text[200];
        std::snprintf(text, sizeof text,
                      "deadline miss: task '%s' job %lld (release %.6f s) still running at its "
                      "deadline %.6f s; "
                      "publishing late",
                      task.name.c_str(), static_cast<long long>(task.job_k),
                      to_seconds(task.job_release), to_seconds(t));
        if (diagnostics) diagnostics->warn(task.miss_topic, text);
        return;
      }
    } else if (!inline_jobs) {
      std::uint32_t s;
      while ((s = task.state.load(std::memory_order_acquire)) != kDone)
        task.state.wait(s, std::memory_order_acquire);
    }
    commit_outputs(task);
    task.state.store(kIdle, std::memory_order_release);
  }

  void wait_for_all_jobs() {
    for (auto& task : tasks) {
      std::uint32_t s;
      while ((s = task->state.load(std::memory_order_acquire)) == kRunning || s == kLate)
        task->state.wait(s, std::memory_order_acquire);
      task->state.store(kIdle, std::memory_order_relaxed);  // done after the end: not committed
      task->in_flight = false;
    }
  }

  Nanoseconds event_loop() {
    Nanoseconds end = options.duration_ns;
    for (auto& task : tasks) {
      task->next_k = 0;
      task->next_release = task->offset;
    }
    for (;;) {
      Nanoseconds t = kNever;
      for (auto& task : tasks) {
        if (task->in_flight) t = std::min(t, task->job_deadline);
        if (task->next_release < end) t = std::min(t, task->next_release);
      }
      if (t == kNever || t > end) break;
      if (real) sleep_until_monotonic(start_mono + t);
      progress_now.store(t, std::memory_order_relaxed);
      for (auto& task : tasks)
        if (task->in_flight && task->job_deadline == t) complete(*task, t);
      const Nanoseconds stop = stop_at.load(std::memory_order_acquire);
      if (stop != kNever) end = std::min(end, std::max(stop, t));
      if (t < end)
        for (Task* task : release_order)
          if (task->next_release == t) release(*task, t);
    }
    return end;
  }
};

Scheduler::Scheduler(SchedulerOptions options, std::vector<TaskSetup> setups,
                     std::vector<ChannelSpec> connections)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.options = std::move(options);
  if (s.options.workers < 1)
    throw ConfigError("workers: must be >= 1 (got " + std::to_string(s.options.workers) + ")");
  if (s.options.duration_ns < 0) throw ConfigError("duration: must be >= 0");
  for (const auto& spec : s.options.faults) {
    const std::string task_name = split_endpoint(spec.target).first;
    bool known = false;
    for (const auto& setup : setups) known = known || setup.spec.name == task_name;
    if (!known) {
      std::string names;
      for (const auto& setup : setups) names += (names.empty() ? "" : ", ") + setup.spec.name;
      throw ConfigError(spec.where + ": target: no task '" + task_name + "' (tasks: " + names +
                        ")");
    }
    s.faults.push_back(std::make_unique<FaultTrigger>(spec));
  }
  if (s.options.diagnostics == nullptr) {
    s.own_diagnostics = std::make_unique<RateLimitedDiagnostics>();
    s.diagnostics = s.own_diagnostics.get();
  } else {
    s.diagnostics = s.options.diagnostics;
  }

  for (auto& setup : setups) {
    const TaskSpec& spec = setup.spec;
    const std::string where =
        spec.where_text.empty() ? "task '" + spec.name + "'" : spec.where_text;
    if (spec.name.empty()) throw ConfigError(where + ": a task needs a name");
    if (s.find_task(spec.name))
      throw ConfigError(where + ": task name '" + spec.name + "' used twice");
    if (!setup.plugin) throw ConfigError(where + ": task '" + spec.name + "' has no plugin");
    if (spec.period_ns <= 0)
      throw ConfigError(where + ": period must be > 0 ns (got " + std::to_string(spec.period_ns) +
                        ")");
    const Nanoseconds deadline = spec.deadline_ns == 0 ? spec.period_ns : spec.deadline_ns;
    if (deadline <= 0 || deadline > spec.period_ns)
      throw ConfigError(where + ": deadline must be > 0 and <= the period " +
                        std::to_string(spec.period_ns) + " ns (got " + std::to_string(deadline) +
                        " ns)");
    if (spec.offset_ns < 0) throw ConfigError(where + ": offset must be >= 0");
    if (spec.worker < 0) throw ConfigError(where + ": worker must be >= 0");

    const Nanoseconds span = std::max<Nanoseconds>(0, s.options.duration_ns - spec.offset_ns);
    const auto expected_jobs = static_cast<std::size_t>(span / spec.period_ns + 2);
    auto task = std::make_unique<Task>(std::min(s.options.max_timing_samples, expected_jobs));
    task->index = s.tasks.size();
    task->name = spec.name;
    task->plugin_name = spec.plugin;
    task->where = where;
    task->period = spec.period_ns;
    task->offset = spec.offset_ns;
    task->deadline = deadline;
    task->priority = spec.priority;
    task->worker = spec.worker;
    task->miss_topic = "deadline_miss." + spec.name;
    task->context = std::make_unique<PluginContext>(spec.name, spec.params, spec.period_ns,
                                                    s.options.run_dir, s.options.shared_params);
    task->plugin = std::move(setup.plugin);
    const std::string who = "task '" + spec.name + "' (plugin " + spec.plugin + ")";
    for (auto& f : s.faults)
      if (f->spec().target == spec.name && !is_executive_fault(f->spec().action))
        task->context->add_fault(f.get());
    try {
      task->plugin->configure(*task->context);
    } catch (const ConfigError& e) {
      throw ConfigError(who + ": " + e.what());
    } catch (const std::exception& e) {
      throw ConfigError(who + ": configure failed: " + e.what());
    }
    for (const FaultTrigger* f : task->context->unclaimed_faults())
      throw ConfigError(f->spec().where + ": " + who + " implements no fault '" + f->spec().action +
                        "' (the executive's: drop, freeze, nan, delay, kill_input, overrun)");
    for (const auto& port : task->context->ports())
      if (port->direction() == PortBase::Direction::kOutput) task->outputs.push_back(port.get());
    s.tasks.push_back(std::move(task));
  }

  std::vector<const PortBase*> connected_inputs;
  for (const auto& c : connections) {
    const std::string where =
        c.where_text.empty() ? "channel " + c.from + " -> " + c.to : c.where_text;
    auto resolve = [&](const std::string& endpoint, const char* key, PortBase::Direction direction,
                       Task*& task) -> PortBase& {
      const auto [task_name, port_name] = split_endpoint(endpoint);
      if (port_name.empty())
        throw ConfigError(where + ": " + key + ": must be task.port (got '" + endpoint + "')");
      task = s.find_task(task_name);
      if (task == nullptr) {
        std::string known;
        for (const auto& t : s.tasks) known += (known.empty() ? "" : ", ") + t->name;
        throw ConfigError(where + ": " + key + ": no task '" + task_name + "' (tasks: " + known +
                          ")");
      }
      PortBase* port = task->context->find_port(port_name);
      const char* what = direction == PortBase::Direction::kOutput ? "output" : "input";
      if (port == nullptr || port->direction() != direction)
        throw ConfigError(where + ": " + key + ": task '" + task_name + "' (plugin " +
                          task->plugin_name + ") has no " + what + " port '" + port_name + "' (" +
                          what + "s: " + port_list(*task->context, direction) + ")");
      return *port;
    };
    Task* from_task = nullptr;
    Task* to_task = nullptr;
    PortBase& from = resolve(c.from, "from", PortBase::Direction::kOutput, from_task);
    PortBase& to = resolve(c.to, "to", PortBase::Direction::kInput, to_task);
    if (std::find(connected_inputs.begin(), connected_inputs.end(), &to) != connected_inputs.end())
      throw ConfigError(where + ": to: input port " + c.to +
                        " already has a channel (an input takes exactly one)");
    std::unique_ptr<ChannelBase> channel;
    try {
      channel = connect_ports(from, to, c.kind, c.capacity, c.from, c.to);
    } catch (const ConfigError& e) {
      throw ConfigError(where + ": " + e.what());
    }
    connected_inputs.push_back(&to);
    Nanoseconds channel_delay = 0;
    for (auto& f : s.faults) {
      const FaultSpec& spec = f->spec();
      if (spec.action == "kill_input" && spec.target == c.to)
        to_task->input_cuts.emplace_back(channel.get(), f.get());
      if (!is_channel_fault(spec.action) || spec.target != c.from) continue;
      if (spec.action == "nan" && !channel->can_poison())
        throw ConfigError(spec.where + ": " + c.from + " carries " + from.type_name() +
                          ", which has no kestrel_poison() (no NaN fields to set)");
      auto it = std::find_if(from_task->out_faults.begin(), from_task->out_faults.end(),
                             [&](const Task::OutFault& o) { return o.trigger == f.get(); });
      if (it == from_task->out_faults.end()) {
        from_task->out_faults.push_back({f.get(), fault_kind(spec.action), {}});
        it = from_task->out_faults.end() - 1;
      }
      it->channels.push_back(from_task->out_channels.size());
      if (spec.action == "delay") {
        if (channel_delay > 0)
          throw ConfigError(spec.where + ": " + c.from + " already has a delay fault (one each)");
        channel_delay = spec.delay_ns;
        // Room for every job the delay spans (a fifo: a ring's worth each), preallocated.
        const std::size_t jobs =
            static_cast<std::size_t>(spec.delay_ns / std::max<Nanoseconds>(from_task->period, 1)) +
            2;
        channel->reserve_delay(jobs * channel->capacity());
      }
    }
    from_task->out_channels.push_back(channel.get());
    from_task->channel_fault.push_back(0);
    from_task->channel_delay.push_back(channel_delay);
    from_task->channel_fill.push_back(0.0);
    to_task->inputs.push_back(channel.get());
    s.channel_info.push_back({c.from, c.to, from.type_name(), c.kind, channel->capacity(), 0, 0});
    s.channels.push_back(std::move(channel));
  }

  // An input a plugin requires but no channel feeds would read nothing, silently.
  for (const auto& t : s.tasks)
    for (const auto& port : t->context->ports())
      if (port->direction() == PortBase::Direction::kInput && port->wiring() == Wiring::kRequired &&
          std::find(connected_inputs.begin(), connected_inputs.end(), port.get()) ==
              connected_inputs.end())
        throw ConfigError(t->where + ": " + t->name + "." + port->name() +
                          ": input not connected (plugin " + t->plugin_name +
                          " requires it): add a channel {from: TASK.OUTPUT, to: " + t->name + "." +
                          port->name() + "}");

  for (auto& f : s.faults) {
    const FaultSpec& spec = f->spec();
    if (spec.action == "overrun") {
      s.find_task(spec.target)->overruns.push_back(f.get());
      continue;
    }
    if (!is_channel_fault(spec.action) && spec.action != "kill_input") continue;
    const bool input = spec.action == "kill_input";
    bool used = false;
    for (const auto& c : connections) used = used || (input ? c.to : c.from) == spec.target;
    if (!used)
      throw ConfigError(spec.where + ": target: " + spec.target + " is no connected " +
                        (input ? "input" : "output") + " port (no channel's " +
                        (input ? "to" : "from") + ")");
  }
  for (auto& t : s.tasks) s.release_order.push_back(t.get());
  std::stable_sort(s.release_order.begin(), s.release_order.end(),
                   [](const Task* a, const Task* b) { return a->priority > b->priority; });
}

Scheduler::~Scheduler() = default;

SchedulerResult Scheduler::run() {
  Impl& s = *impl_;
  if (s.ran) throw std::logic_error("Scheduler::run() called twice");
  s.ran = true;
  s.real = s.options.clock == ClockKind::kReal;
  s.inline_jobs = !s.real && s.options.workers == 1;
  if (s.own_diagnostics) s.own_diagnostics->start_printer();

  // The dispatcher is the calling thread: remember its scheduling to restore it after.
  sched_param saved_param{};
  int saved_policy = SCHED_OTHER;
  cpu_set_t saved_cpus;
  CPU_ZERO(&saved_cpus);
  const bool have_saved =
      pthread_getschedparam(pthread_self(), &saved_policy, &saved_param) == 0 &&
      pthread_getaffinity_np(pthread_self(), sizeof saved_cpus, &saved_cpus) == 0;
  if (s.real) {
    const auto& rt = s.options.realtime;
    if (rt.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
      std::fprintf(stderr, "kestrel: warning: mlockall failed (%s); running with pageable memory\n",
                   std::strerror(errno));
    s.apply_thread_realtime(rt.dispatcher_cpu, rt.dispatcher_priority(s.options.workers));
  }
  if (!s.inline_jobs) s.start_workers();

  const auto wall_start = std::chrono::steady_clock::now();
  // Logical time 0 a little in the future, so every worker is waiting when it comes.
  s.start_mono = monotonic_ns() + (s.real ? 2'000'000 : 0);
  SchedulerResult result;
  result.end_ns = s.event_loop();
  s.wait_for_all_jobs();
  s.stop_workers();
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  if (s.real) {
    if (s.options.realtime.lock_memory) munlockall();
    if (have_saved) {
      pthread_setschedparam(pthread_self(), saved_policy, &saved_param);
      pthread_setaffinity_np(pthread_self(), sizeof saved_cpus, &saved_cpus);
    }
  }

  for (auto& task : s.tasks) {
    try {
      task->plugin->stop();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "kestrel: task '%s': stop() failed: %s\n", task->name.c_str(), e.what());
      if (!s.stop_claimed.exchange(true)) {
        s.outcome = {"error", 2, "task '" + task->name + "': stop() failed: " + e.what()};
      }
    }
  }
  if (s.own_diagnostics) s.own_diagnostics->finish();

  result.outcome = s.outcome;
  for (std::size_t i = 0; i < s.channels.size(); ++i) {
    ChannelStats stats = s.channel_info[i];
    stats.committed = s.channels[i]->committed();
    stats.dropped = s.channels[i]->dropped();
    result.channels.push_back(stats);
  }
  for (const auto& f : s.faults) result.faults.push_back({f->spec().text(), f->fired()});
  for (auto& task : s.tasks) {
    TaskTiming timing = task->timing.summarize(s.real);
    timing.task = task->name;
    timing.plugin = task->plugin_name;
    timing.period_ns = task->period;
    timing.deadline_ns = task->deadline;
    timing.worker = task->worker % s.options.workers;
    std::uint64_t overflows = 0;
    for (ChannelBase* c : task->out_channels) overflows += c->dropped();
    for (PortBase* p : task->outputs) overflows += p->staging_overflows();
    timing.overflows = static_cast<std::int64_t>(overflows);
    result.tasks.push_back(std::move(timing));
  }
  return result;
}

std::vector<std::pair<std::string, Report>> Scheduler::reports() const {
  std::vector<std::pair<std::string, Report>> out;
  for (const auto& task : impl_->tasks) {
    Report report;
    task->plugin->report(report);
    out.emplace_back(task->name, std::move(report));
  }
  return out;
}

Scheduler::Progress Scheduler::progress() const {
  Progress p;
  p.now_ns = impl_->progress_now.load(std::memory_order_relaxed);
  p.deadline_misses = impl_->progress_misses.load(std::memory_order_relaxed);
  p.skipped_releases = impl_->progress_skips.load(std::memory_order_relaxed);
  return p;
}

Plugin* Scheduler::plugin(const std::string& task) const {
  Task* t = impl_->find_task(task);
  return t ? t->plugin.get() : nullptr;
}

}  // namespace kestrel
