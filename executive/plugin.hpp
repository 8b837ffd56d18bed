#pragma once
// The plugin interface: configure once, step once per job, stop once.
//
//   class Counter : public kestrel::Plugin {
//     void configure(kestrel::PluginContext& ctx) override {
//       out_ = &ctx.output<CounterValue>("out");
//       start_ = ctx.params().get_int("start", 0);
//     }
//     void step(const kestrel::StepContext&) override { out_->publish({n_++}); }
//   };
//   KESTREL_REGISTER_PLUGIN("counter_source", Counter);
//
// configure() may allocate, read files and throw ConfigError; step() is the real-time
// path: no allocation, locking or I/O (a plugin that must write files, like the logger,
// hands records to its own background thread through a lock-free ring).
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "executive/base/params.hpp"
#include "executive/base/time.hpp"
#include "executive/fault.hpp"
#include "executive/ports.hpp"

namespace kestrel {

// Rate-limited warnings: the same topic is printed at most once per interval, with the
// count of suppressed repeats (no flood). warn() does not allocate or block; the text is
// copied into a fixed buffer and printed off the real-time path.
class Diagnostics {
 public:
  virtual ~Diagnostics() = default;
  virtual void warn(std::string_view topic, std::string_view message) = 0;
};

// How a run ends early: a plugin (the collision monitor, the goal check) asks for a stop.
// The stop takes effect at the requesting job's deadline, so it is deterministic.
struct RunOutcome {
  std::string name = "completed";  // "completed", "reached", "collision", "timeout", ...
  int exit_code = 0;               // 0 success, 1 flight/check failed
  std::string detail;
};

class RunControl {
 public:
  virtual ~RunControl() = default;
  // Called from step(); `name` and `detail` must be string literals or otherwise outlive
  // the run (no allocation on the real-time path).
  virtual void request_stop(const char* name, int exit_code, const char* detail) = 0;
};

struct StepContext {
  Nanoseconds release_ns = 0;   // this job's release (its logical time)
  Nanoseconds deadline_ns = 0;  // when its outputs become visible
  std::int64_t job_index = 0;   // k in offset + k * period
  Diagnostics* diagnostics = nullptr;
  RunControl* run = nullptr;
  void warn(std::string_view topic, std::string_view message) const {
    if (diagnostics) diagnostics->warn(topic, message);
  }
};

// Key/value pairs a plugin adds to the run's summary.json at the end (after stop()).
class Report {
 public:
  void add(const std::string& key, double value);
  void add(const std::string& key, std::int64_t value);
  void add(const std::string& key, const std::string& value);
  // `json` must already be valid JSON (an object or an array).
  void add_json(const std::string& key, const std::string& json);
  const std::vector<std::pair<std::string, std::string>>& fields() const { return fields_; }
  // One line for the run's console report, printed under the timing table as
  // "kestrel: TASK: LINE" (the counts an operator must see without opening summary.json;
  // they are fields too). Empty: nothing printed.
  void set_console_line(std::string line) { console_line_ = std::move(line); }
  const std::string& console_line() const { return console_line_; }

 private:
  std::vector<std::pair<std::string, std::string>> fields_;  // key -> JSON text
  std::string console_line_;
};

// Given to configure(): the task's identity, its parameters, and the port factory.
class PluginContext {
 public:
  PluginContext(std::string task_name, Params params, Nanoseconds period_ns,
                std::string run_dir = "", Params shared_params = Params())
      : task_name_(std::move(task_name)),
        params_(std::move(params)),
        period_ns_(period_ns),
        run_dir_(std::move(run_dir)),
        shared_params_(std::move(shared_params)) {}

  const std::string& task_name() const { return task_name_; }
  // The task's own `params:` from the schedule (and --set task.key=value).
  const Params& params() const { return params_; }
  // The schedule's `shared_params:` (scene_file, speed_mps, seed, noise, ...): every task
  // sees them; a plugin takes those it knows. The usual pattern in configure():
  //   Params p = Params::overlay(Params::overlay_known(defaults, ctx.shared_params()),
  //                              ctx.params());
  const Params& shared_params() const { return shared_params_; }
  Nanoseconds period_ns() const { return period_ns_; }
  // The run folder (for plugins that write files); empty when the run writes none.
  const std::string& run_dir() const { return run_dir_; }

  // An input port; a required one (the default) must be wired by the schedule, an
  // optional one may be left without a channel (see Wiring in executive/ports.hpp).
  template <typename T>
  InputPort<T>& input(const std::string& name, Wiring wiring = Wiring::kRequired) {
    return add_port(std::make_unique<InputPort<T>>(name, wiring));
  }
  template <typename T>
  OutputPort<T>& output(const std::string& name, std::size_t max_per_job = 1) {
    return add_port(std::make_unique<OutputPort<T>>(name, max_per_job));
  }

  PortBase* find_port(const std::string& name) const {
    for (const auto& port : ports_)
      if (port->name() == name) return port.get();
    return nullptr;
  }
  template <typename T>
  InputPort<T>* find_input(const std::string& name) const {
    return dynamic_cast<InputPort<T>*>(find_port(name));
  }
  template <typename T>
  OutputPort<T>* find_output(const std::string& name) const {
    return dynamic_cast<OutputPort<T>*>(find_port(name));
  }
  const std::vector<std::unique_ptr<PortBase>>& ports() const { return ports_; }

  // A fault the plugin implements itself (executive/fault.hpp), injected into this task:
  // the trigger of the first one with this action, now claimed, or nullptr when none.
  // Call in configure(); call fires() on it in step(). A fault no plugin claims is a
  // configuration error.
  FaultTrigger* fault(const std::string& action) {
    for (auto& [trigger, claimed] : faults_)
      if (trigger->spec().action == action) {
        claimed = true;
        return trigger;
      }
    return nullptr;
  }
  // Executive side: the plugin faults of this task, before configure().
  void add_fault(FaultTrigger* trigger) { faults_.emplace_back(trigger, false); }
  std::vector<const FaultTrigger*> unclaimed_faults() const {
    std::vector<const FaultTrigger*> out;
    for (const auto& [trigger, claimed] : faults_)
      if (!claimed) out.push_back(trigger);
    return out;
  }

 private:
  template <typename P>
  P& add_port(std::unique_ptr<P> port) {
    if (find_port(port->name()) != nullptr)
      throw ConfigError("task '" + task_name_ + "': port '" + port->name() + "' declared twice");
    P& ref = *port;
    ports_.push_back(std::move(port));
    return ref;
  }
  std::string task_name_;
  Params params_;
  Nanoseconds period_ns_;
  std::string run_dir_;
  Params shared_params_;
  std::vector<std::unique_ptr<PortBase>> ports_;
  std::vector<std::pair<FaultTrigger*, bool>> faults_;  // trigger, claimed by the plugin
};

class Plugin {
 public:
  virtual ~Plugin() = default;
  // Declare ports, read parameters, allocate everything the run needs. May throw
  // ConfigError (the message names the task and key).
  virtual void configure(PluginContext& ctx) = 0;
  // One job. Real-time path: no allocation, locking or I/O.
  virtual void step(const StepContext& ctx) = 0;
  // After the last job: flush files, join helper threads.
  virtual void stop() {}
  // Adds the plugin's results to summary.json (called after stop()).
  virtual void report(Report&) const {}
};

using PluginFactory = std::function<std::unique_ptr<Plugin>()>;

// Plugins register themselves by name (a static registrar in their own object library).
class PluginRegistry {
 public:
  static PluginRegistry& instance();
  void add(const std::string& name, PluginFactory factory);
  // Throws ConfigError "unknown plugin 'x' (known: a, b, c)".
  std::unique_ptr<Plugin> create(const std::string& name) const;
  bool contains(const std::string& name) const;
  std::vector<std::string> names() const;
  // Loads a plugin built as a separate shared module (see KESTREL_PLUGIN_MODULE) and
  // registers it under its own name, which is returned. Throws ConfigError naming the
  // path and dlerror() on failure, or on an ABI version mismatch.
  std::string load_module(const std::string& path);

 private:
  std::vector<std::pair<std::string, PluginFactory>> factories_;
};

struct PluginRegistrar {
  PluginRegistrar(const char* name, PluginFactory factory) {
    PluginRegistry::instance().add(name, std::move(factory));
  }
};

// A built-in plugin's parameter defaults: the text of its embedded YAML file (the same text
// its configure() parses) and that file's path in the repo. `kestrel params`, the checks of
// --set / --shared and summary.json's effective parameters read them from here.
// A map-valued parameter whose defaults live in a file of their own (the dynamics task's
// `plant:` map, models/params/quadrotor.yaml): `kestrel params` lists its keys as
// `plant.KEY` and `--set task.plant.KEY=V` is checked against them.
struct NestedDefaults {
  std::string key;
  const char* text = nullptr;
  std::string source;
};
struct PluginDefaults {
  std::string plugin;
  const char* text = nullptr;
  std::string source;
  std::vector<NestedDefaults> nested;
};
class PluginDefaultsRegistry {
 public:
  static PluginDefaultsRegistry& instance();
  void add(const char* plugin, const char* text, const char* source);
  void add_nested(const char* plugin, const char* key, const char* text, const char* source);
  const PluginDefaults* find(const std::string& plugin) const;         // nullptr when unknown
  const std::vector<PluginDefaults>& all() const { return entries_; }  // sorted by plugin

 private:
  std::vector<PluginDefaults> entries_;
};
struct PluginDefaultsRegistrar {
  PluginDefaultsRegistrar(const char* plugin, const char* text, const char* source) {
    PluginDefaultsRegistry::instance().add(plugin, text, source);
  }
};
// Once per plugin, in the file that registers the plugin.
#define KESTREL_REGISTER_PLUGIN_DEFAULTS(NAME, TEXT, SOURCE)                               \
  namespace {                                                                              \
  const ::kestrel::PluginDefaultsRegistrar kestrel_defaults_registrar(NAME, TEXT, SOURCE); \
  }

struct NestedDefaultsRegistrar {
  NestedDefaultsRegistrar(const char* plugin, const char* key, const char* text,
                          const char* source) {
    PluginDefaultsRegistry::instance().add_nested(plugin, key, text, source);
  }
};
// At most once per plugin, beside KESTREL_REGISTER_PLUGIN_DEFAULTS.
#define KESTREL_REGISTER_NESTED_PLUGIN_DEFAULTS(NAME, KEY, TEXT, SOURCE)                      \
  namespace {                                                                                 \
  const ::kestrel::NestedDefaultsRegistrar kestrel_nested_defaults_registrar(NAME, KEY, TEXT, \
                                                                             SOURCE);         \
  }

#define KESTREL_REGISTER_PLUGIN(NAME, TYPE)                         \
  static const ::kestrel::PluginRegistrar kestrel_registrar_##TYPE( \
      NAME, []() -> std::unique_ptr<::kestrel::Plugin> { return std::make_unique<TYPE>(); })

// A loadable module has one C entry point returning this table.
constexpr int kPluginAbiVersion = 2;  // raised when a type a module compiles in changes
struct PluginModuleInfo {
  int abi_version;
  const char* name;
  ::kestrel::Plugin* (*create)();
  void (*destroy)(::kestrel::Plugin*);
};

#define KESTREL_PLUGIN_MODULE(NAME, TYPE)                                                      \
  extern "C" const ::kestrel::PluginModuleInfo* kestrel_plugin_module() {                      \
    static const ::kestrel::PluginModuleInfo info{                                             \
        ::kestrel::kPluginAbiVersion, NAME, []() -> ::kestrel::Plugin* { return new TYPE(); }, \
        [](::kestrel::Plugin* p) { delete p; }};                                               \
    return &info;                                                                              \
  }

}  // namespace kestrel
