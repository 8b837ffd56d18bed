// Placeholder until the issue that owns `kestrel model-check` lands.
#include <cstdio>

#include "executive/cli/commands.hpp"

namespace kestrel::cli {

Command add_model_check_command(CLI::App& app) {
  app.add_subcommand("model-check", "(not built yet)");
  return [] {
    std::fprintf(stderr, "kestrel model-check: not implemented yet\n");
    return 2;
  };
}

}  // namespace kestrel::cli
