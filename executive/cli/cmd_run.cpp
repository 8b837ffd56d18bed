// Placeholder until the issue that owns `kestrel run` lands.
#include <cstdio>

#include "executive/cli/commands.hpp"

namespace kestrel::cli {

Command add_run_command(CLI::App& app) {
  app.add_subcommand("run", "(not built yet)");
  return [] {
    std::fprintf(stderr, "kestrel run: not implemented yet\n");
    return 2;
  };
}

}  // namespace kestrel::cli
