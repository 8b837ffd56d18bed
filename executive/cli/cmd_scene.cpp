// Placeholder until the issue that owns `kestrel scene` lands.
#include <cstdio>

#include "executive/cli/commands.hpp"

namespace kestrel::cli {

Command add_scene_command(CLI::App& app) {
  app.add_subcommand("scene", "(not built yet)");
  return [] {
    std::fprintf(stderr, "kestrel scene: not implemented yet\n");
    return 2;
  };
}

}  // namespace kestrel::cli
