#include "executive/plugin.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "executive/base/json.hpp"

namespace kestrel {

void Report::add(const std::string& key, double value) {
  if (!std::isfinite(value)) {
    fields_.emplace_back(key, "null");
    return;
  }
  std::ostringstream s;
  s.precision(17);
  s << value;
  fields_.emplace_back(key, s.str());
}
void Report::add(const std::string& key, std::int64_t value) {
  fields_.emplace_back(key, std::to_string(value));
}
void Report::add(const std::string& key, const std::string& value) {
  fields_.emplace_back(key, json::quote(value));
}
void Report::add_json(const std::string& key, const std::string& json) {
  fields_.emplace_back(key, json);
}

PluginDefaultsRegistry& PluginDefaultsRegistry::instance() {
  static PluginDefaultsRegistry registry;
  return registry;
}

void PluginDefaultsRegistry::add(const char* plugin, const char* text, const char* source) {
  for (auto& e : entries_) {
    if (e.plugin == plugin) {
      e.text = text;
      e.source = source;
      return;
    }
  }
  entries_.push_back(PluginDefaults{plugin, text, source, {}});
  std::sort(entries_.begin(), entries_.end(),
            [](const PluginDefaults& a, const PluginDefaults& b) { return a.plugin < b.plugin; });
}

void PluginDefaultsRegistry::add_nested(const char* plugin, const char* key, const char* text,
                                        const char* source) {
  // Static initialisation order across files is unspecified: the plugin's own entry may
  // come later (add() then fills in its text).
  if (find(plugin) == nullptr) add(plugin, nullptr, "");
  for (auto& e : entries_)
    if (e.plugin == plugin) e.nested.push_back(NestedDefaults{key, text, source});
}

const PluginDefaults* PluginDefaultsRegistry::find(const std::string& plugin) const {
  for (const auto& e : entries_)
    if (e.plugin == plugin) return &e;
  return nullptr;
}

PluginRegistry& PluginRegistry::instance() {
  static PluginRegistry registry;
  return registry;
}

void PluginRegistry::add(const std::string& name, PluginFactory factory) {
  for (auto& entry : factories_) {
    if (entry.first == name) {
      entry.second = std::move(factory);
      return;
    }
  }
  factories_.emplace_back(name, std::move(factory));
}

bool PluginRegistry::contains(const std::string& name) const {
  return std::any_of(factories_.begin(), factories_.end(),
                     [&](const auto& e) { return e.first == name; });
}

std::vector<std::string> PluginRegistry::names() const {
  std::vector<std::string> out;
  for (const auto& e : factories_) out.push_back(e.first);
  std::sort(out.begin(), out.end());
  return out;
}

std::unique_ptr<Plugin> PluginRegistry::create(const std::string& name) const {
  for (const auto& e : factories_)
    if (e.first == name) return e.second();
  std::string known;
  for (const auto& n : names()) known += (known.empty() ? "" : ", ") + n;
  throw ConfigError("unknown plugin '" + name + "' (known: " + known + ")");
}

std::string PluginRegistry::load_module(const std::string& path) {
  // Modules stay loaded for the life of the process: plugins created from them may be
  // alive until exit.
  void* lib = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (lib == nullptr) throw ConfigError(path + ": cannot load plugin module: " + dlerror());
  using Entry = const PluginModuleInfo* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(lib, "kestrel_plugin_module"));
  if (entry == nullptr)
    throw ConfigError(path +
                      ": not a Kestrel plugin module (no kestrel_plugin_module entry point)");
  const PluginModuleInfo* info = entry();
  if (info == nullptr || info->abi_version != kPluginAbiVersion)
    throw ConfigError(path + ": plugin ABI version " +
                      std::to_string(info ? info->abi_version : -1) + ", this Kestrel needs " +
                      std::to_string(kPluginAbiVersion));
  const std::string name = info->name;
  auto create = info->create;
  // Plugin has a virtual destructor, so deleting through unique_ptr<Plugin> runs the
  // module's own destructor; the table's `destroy` is kept for C callers.
  add(name, [create]() -> std::unique_ptr<Plugin> { return std::unique_ptr<Plugin>(create()); });
  return name;
}

}  // namespace kestrel
