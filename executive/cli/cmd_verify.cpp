// Placeholder until the issue that owns `kestrel verify` lands.
#include <cstdio>

#include "executive/cli/commands.hpp"

namespace kestrel::cli {

Command add_verify_command(CLI::App& app) {
  app.add_subcommand("verify", "(not built yet)");
  return [] {
    std::fprintf(stderr, "kestrel verify: not implemented yet\n");
    return 2;
  };
}

}  // namespace kestrel::cli
