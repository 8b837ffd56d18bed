// kestrel: the composition root. Links the built-in plugins (each registers itself by
// name) without including any plugin header.
#include <cstdio>
#include <exception>
#include <vector>

#include "executive/base/error.hpp"
#include "executive/base/printable.hpp"
#include "executive/cli/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "Kestrel: mapless collision-free quadrotor flight on a deterministic real-time executive"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "kestrel 0.1.0");
  std::vector<std::pair<CLI::App*, kestrel::cli::Command>> commands;
  auto add = [&](kestrel::cli::Command (*adder)(CLI::App&)) {
    const std::size_t before = app.get_subcommands({}).size();
    kestrel::cli::Command run = adder(app);
    auto subs = app.get_subcommands({});
    commands.emplace_back(subs.size() > before ? subs.back() : nullptr, std::move(run));
  };
  add(kestrel::cli::add_run_command);
  add(kestrel::cli::add_verify_command);
  add(kestrel::cli::add_scene_command);
  add(kestrel::cli::add_eval_command);
  add(kestrel::cli::add_model_check_command);
  add(kestrel::cli::add_budget_command);
  add(kestrel::cli::add_ulog_command);
  add(kestrel::cli::add_export_command);
  add(kestrel::cli::add_params_command);
  add(kestrel::cli::add_replay_command);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    // CLI11 echoes the bad argument: print it escaped (a terminal escape stays inert).
    std::fprintf(stderr, "%s\nRun with --help for more information.\n",
                 kestrel::printable(e.what()).c_str());
    return 2;
  }
  try {
    for (auto& [sub, run] : commands)
      if (sub != nullptr && sub->parsed()) return run();
  } catch (const kestrel::ConfigError& e) {
    std::fprintf(stderr, "kestrel: %s\n", kestrel::printable(e.what()).c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kestrel: error: %s\n", kestrel::printable(e.what()).c_str());
    return 2;
  }
  return 2;
}
