// kestrel params [PLUGIN]: every parameter of the built-in plugins (or of one), with its
// default, unit and meaning, read from the embedded defaults files the plugins parse
// (executive/param_catalog.hpp states the rule the files follow). Exit 2 for an unknown
// plugin.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>

#include "executive/base/error.hpp"
#include "executive/cli/commands.hpp"
#include "executive/param_catalog.hpp"
#include "executive/plugin.hpp"

namespace kestrel::cli {
namespace {

struct ParamsCommandOptions {
  std::string plugin;
  bool full = false;
};

void print_plugin(const PluginDefaults& defaults, bool full) {
  const auto docs = document_plugin_params(defaults);
  std::size_t key_width = 3, default_width = 7, unit_width = 4;
  for (const auto& d : docs) {
    key_width = std::max(key_width, d.key.size());
    default_width = std::max(default_width, std::min<std::size_t>(d.default_text.size(), 24));
    unit_width = std::max(unit_width, d.unit.size());
  }
  std::printf("%s (%s, %zu parameters; --set %s.KEY=VALUE)\n", defaults.plugin.c_str(),
              defaults.source.c_str(), docs.size(), defaults.plugin.c_str());
  std::printf("  %-*s  %-*s  %-*s  %s\n", static_cast<int>(key_width), "key",
              static_cast<int>(default_width), "default", static_cast<int>(unit_width), "unit",
              "meaning");
  for (const auto& d : docs) {
    const std::string meaning = full ? d.description : first_sentence(d.description);
    std::printf("  %-*s  %-*s  %-*s  %s\n", static_cast<int>(key_width), d.key.c_str(),
                static_cast<int>(default_width), d.default_text.c_str(),
                static_cast<int>(unit_width), d.unit.empty() ? "-" : d.unit.c_str(),
                meaning.c_str());
  }
}

int params_command(const ParamsCommandOptions& o) {
  const auto& registry = PluginDefaultsRegistry::instance();
  if (!o.plugin.empty()) {
    const PluginDefaults* defaults = registry.find(o.plugin);
    if (defaults == nullptr) {
      std::vector<std::string> names;
      for (const auto& e : registry.all()) names.push_back(e.plugin);
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
      const auto near = closest_names(o.plugin, names);
      throw ConfigError("params: unknown plugin '" + o.plugin + "'" +
                        (near.empty() ? "" : "; did you mean " + near.front() + "?") +
                        " (plugins with parameters: " + known + ")");
    }
    print_plugin(*defaults, o.full);
    return 0;
  }
  bool first = true;
  for (const auto& e : registry.all()) {
    if (!first) std::printf("\n");
    first = false;
    print_plugin(e, o.full);
  }
  return 0;
}

}  // namespace

Command add_params_command(CLI::App& app) {
  auto o = std::make_shared<ParamsCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "params",
      "List the parameters of the built-in plugins (default, unit, meaning), from the "
      "defaults files they read. Unit '-': a count, a flag or a name.");
  cmd->add_option("plugin", o->plugin, "Only this plugin (e.g. mpc)");
  cmd->add_flag("--full", o->full, "The whole comment, not its first sentence");
  return [o] { return params_command(*o); };
}

}  // namespace kestrel::cli
