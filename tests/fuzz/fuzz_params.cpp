// Parameter files and --set: parse, overlay on a defaults file, then every getter on
// every top-level key (each must answer a value or a ConfigError). The input's first
// line is also applied as a --set value.
//
// Cost per input is linear in its size: the defaults are parsed once, and the getters run
// on a map holding one key at a time. (A getter on the whole map looks its key up linearly, as
// yaml-cpp does; every getter on every one of n keys was O(n^2): 16 KB of `k: v` lines
// took 30 s under ASan, and libFuzzer spent its time there instead of on new inputs.)
#include "executive/base/params.hpp"
#include "tests/fuzz/fuzz_target.hpp"

namespace {

const kestrel::Params& defaults() {
  static const kestrel::Params d = kestrel::Params::from_text(
      "rate: 1.5\ncount: 3\nname: x\nflag: true\nvec: [1, 2, 3]\nweights: {a: 1, b: 2}\n",
      "defaults.yaml");
  return d;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return kestrel_fuzz_one(data, size, [](const std::string& text) {
    using kestrel::ConfigError;
    using kestrel::Params;
    Params p = Params::from_text(text, "fuzz_params.yaml", "task");
    const std::string first_line = text.substr(0, text.find('\n'));
    Params q = Params::overlay(defaults(), defaults());
    try {
      q.set_from_string("weights.a", first_line);
    } catch (const ConfigError&) {}
    try {
      Params::overlay(defaults(), p, true);
    } catch (const ConfigError&) {}
    Params::overlay_known(defaults(), p);
    if (!p.node().IsMap()) return;
    // One map, reused: its first assignment merges the document's node memory into it
    // (O(n)), later ones find it merged already (a fresh map per key was O(n^2) again).
    YAML::Node one(YAML::NodeType::Map);
    std::string previous;
    for (const auto& kv : p.node()) {
      const std::string key = kv.first.Scalar();
      // The same value node (its line mark too) as the only key of the map.
      if (one.size() > 0) one.remove(previous);
      one[key] = kv.second;
      previous = key;
      const Params single(one, "fuzz_params.yaml", "task");
      auto attempt = [](auto&& f) {
        try {
          f();
        } catch (const ConfigError&) {}
      };
      attempt([&] { single.get_double(key); });
      attempt([&] { single.get_int(key); });
      attempt([&] { single.get_bool(key); });
      attempt([&] { single.get_string(key); });
      attempt([&] { single.get_vec3(key); });
      attempt([&] { single.get_positive(key); });
      attempt([&] { single.child(key).dump(); });
    }
    p.dump();
  });
}
