#pragma once
// Extensions of `kestrel run`, each in its own file (flight options such as
// --forest-seed, pictures of the run). An extension registers itself statically:
//
//   namespace {
//   std::string forest_seed;
//   const kestrel::cli::RunExtensionRegistrar forest{{
//       "forest",
//       [](CLI::App& run) { run.add_option("--forest-seed", forest_seed, "..."); },
//       [](kestrel::Schedule& s, kestrel::RunOptions& o) { /* before the run */ },
//       [](const kestrel::RunResult& r) -> std::optional<int> { /* after: the run folder is written
//       */ return {}; },
//   }};
//   }
//
// Order: add_options when the command is built; before_run after the schedule was read
// and the command-line options applied (change the schedule or the options); after_run
// once the run folder is written (add files to r.run_dir). Any member may be empty.
//
// Exit code: after_run may return one to replace the run's own (e.g. the flight
// extension turns a flight whose duration ran out, exit 0 "completed", into a timeout,
// exit 1); std::nullopt keeps it. When several extensions return one, the last wins.
#include <CLI/CLI.hpp>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "executive/runner.hpp"

namespace kestrel::cli {

struct RunExtension {
  std::string name;
  std::function<void(CLI::App& run_command)> add_options;
  std::function<void(Schedule& schedule, RunOptions& options)> before_run;
  std::function<std::optional<int>(const RunResult& result)> after_run;
};

// Every registered extension, in registration order.
std::vector<RunExtension>& run_extensions();

struct RunExtensionRegistrar {
  explicit RunExtensionRegistrar(RunExtension extension) {
    run_extensions().push_back(std::move(extension));
  }
};

}  // namespace kestrel::cli
