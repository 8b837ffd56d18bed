// Placeholder until the issue that owns `kestrel eval` lands.
#include <cstdio>

#include "executive/cli/commands.hpp"

namespace kestrel::cli {

Command add_eval_command(CLI::App& app) {
  app.add_subcommand("eval", "(not built yet)");
  return [] {
    std::fprintf(stderr, "kestrel eval: not implemented yet\n");
    return 2;
  };
}

}  // namespace kestrel::cli
