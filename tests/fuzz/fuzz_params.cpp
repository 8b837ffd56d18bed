// Parameter files and --set: parse, overlay on a defaults file, then every getter on
// every top-level key (each must answer a value or a ConfigError). The input's first
// line is also applied as a --set value.
#include "executive/base/params.hpp"
#include "tests/fuzz/fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return kestrel_fuzz_one(data, size, [](const std::string& text) {
    using kestrel::ConfigError;
    using kestrel::Params;
    const Params defaults = Params::from_text(
        "rate: 1.5\ncount: 3\nname: x\nflag: true\nvec: [1, 2, 3]\nweights: {a: 1, b: 2}\n",
        "defaults.yaml");
    Params p = Params::from_text(text, "fuzz_params.yaml", "task");
    const std::string first_line = text.substr(0, text.find('\n'));
    Params q = Params::overlay(defaults, defaults);
    try {
      q.set_from_string("weights.a", first_line);
    } catch (const ConfigError&) {}
    try {
      Params::overlay(defaults, p, true);
    } catch (const ConfigError&) {}
    Params::overlay_known(defaults, p);
    if (!p.node().IsMap()) return;
    for (const auto& kv : p.node()) {
      const std::string key = kv.first.Scalar();
      auto attempt = [](auto&& f) {
        try {
          f();
        } catch (const ConfigError&) {}
      };
      attempt([&] { p.get_double(key); });
      attempt([&] { p.get_int(key); });
      attempt([&] { p.get_bool(key); });
      attempt([&] { p.get_string(key); });
      attempt([&] { p.get_vec3(key); });
      attempt([&] { p.get_positive(key); });
      attempt([&] { p.child(key).dump(); });
    }
    p.dump();
  });
}
