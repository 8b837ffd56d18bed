#pragma once
// The `kestrel` program: one binary, one subcommand per file (cmd_<name>.cpp).
// Each add_*_command registers its options on the app and returns a callable that runs
// it and yields the exit code: 0 success, 1 the flight or check failed, 2 bad input.
#include <CLI/CLI.hpp>
#include <functional>

namespace kestrel::cli {

using Command = std::function<int()>;

Command add_run_command(CLI::App& app);          // cmd_run.cpp
Command add_verify_command(CLI::App& app);       // cmd_verify.cpp
Command add_scene_command(CLI::App& app);        // cmd_scene.cpp
Command add_eval_command(CLI::App& app);         // cmd_eval.cpp
Command add_model_check_command(CLI::App& app);  // cmd_model_check.cpp
Command add_budget_command(CLI::App& app);       // cmd_budget.cpp
Command add_ulog_command(CLI::App& app);         // cmd_ulog.cpp
Command add_export_command(CLI::App& app);       // cmd_export.cpp
Command add_params_command(CLI::App& app);       // cmd_params.cpp
Command add_replay_command(CLI::App& app);       // cmd_replay.cpp

}  // namespace kestrel::cli
