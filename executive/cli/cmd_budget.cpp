// Placeholder until the issue that owns `kestrel budget` lands.
#include <cstdio>

#include "executive/cli/commands.hpp"

namespace kestrel::cli {

Command add_budget_command(CLI::App& app) {
  app.add_subcommand("budget", "(not built yet)");
  return [] {
    std::fprintf(stderr, "kestrel budget: not implemented yet\n");
    return 2;
  };
}

}  // namespace kestrel::cli
