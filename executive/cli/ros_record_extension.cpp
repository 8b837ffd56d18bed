// `kestrel run SCHEDULE --record FILE.bag`: the run's ROS inputs and outputs to a bag (the
// `ros` task's record_bag parameter, plugins/ros/ros.yaml; docs/ros.md). The schedule must have
// a task of plugin `ros`; the bag is written by that task's ROS thread, not here.
#include <filesystem>
#include <string>

#include "executive/base/error.hpp"
#include "executive/cli/run_extensions.hpp"

namespace {

std::string record_bag;

const kestrel::cli::RunExtensionRegistrar ros_record{{
    "ros_record",
    [](CLI::App& run) {
      run.add_option("--record", record_bag,
                     "Record the ROS inputs and outputs of the schedule's `ros` task to FILE.bag");
    },
    [](kestrel::Schedule& schedule, kestrel::RunOptions&) {
      if (record_bag.empty()) return;
      bool found = false;
      for (kestrel::TaskSpec& task : schedule.tasks) {
        if (task.plugin != "ros") continue;
        task.params.set_from_string("record_bag", std::filesystem::absolute(record_bag).string());
        found = true;
      }
      if (!found)
        throw kestrel::ConfigError("--record " + record_bag + ": schedule '" + schedule.name +
                                   "' has no task of plugin `ros` (docs/ros.md)");
    },
    {},
}};

}  // namespace
