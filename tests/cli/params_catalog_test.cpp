// The parameter catalogue (executive/param_catalog.hpp): the comment rule, read back from
// crafted text; every key of every built-in plugin described; the closest-name suggestions.
#include "executive/param_catalog.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <set>

#include "executive/plugin.hpp"

namespace kestrel {
namespace {

TEST(ParamCatalog, ReadsTrailingCommentsBlocksGroupsAndUnits) {
  const std::string text =
      "# The file's header, not a key's.\n"
      "\n"
      "horizon_s: 1.0   # T (paper: 1.0 s)\n"
      "max_depth_m: 20  # rays end here.\n"
      "                 # = perception depth_max_m\n"
      "# Two keys share this block (1/s).\n"
      "gain_a: 2\n"
      "gain_b: [1, 2, 3]\n"
      "\n"
      "# ---- a section rule ----\n"
      "spacing: 0.2     # (rad; 5 deg) between candidates\n"
      "name: \"\"         # a name, with # inside the comment\n"
      "undocumented: 3\n"
      "ipopt:\n"
      "  max_iter: 10   # paper: 10\n"
      "  tol: 1.0e-4\n";
  const auto docs = document_params(text, "crafted.yaml");
  ASSERT_EQ(docs.size(), 9u);
  EXPECT_EQ(docs[0].key, "horizon_s");
  EXPECT_EQ(docs[0].default_text, "1.0");
  EXPECT_EQ(docs[0].unit, "s");
  EXPECT_EQ(docs[0].description, "T (paper: 1.0 s)");
  EXPECT_EQ(docs[0].line, 3);
  EXPECT_EQ(docs[1].description, "rays end here. = perception depth_max_m");
  EXPECT_EQ(docs[1].unit, "m");
  EXPECT_EQ(docs[2].description, "Two keys share this block (1/s).");
  EXPECT_EQ(docs[3].description, "Two keys share this block (1/s).");
  EXPECT_EQ(docs[3].default_text, "[1, 2, 3]");
  EXPECT_EQ(docs[4].unit, "rad");  // from the comment: the name has no unit suffix
  EXPECT_EQ(docs[5].default_text, "\"\"");
  EXPECT_EQ(docs[5].description, "a name, with # inside the comment");
  EXPECT_EQ(docs[6].key, "undocumented");
  EXPECT_EQ(docs[6].description, "");  // the section rule ended the block above
  EXPECT_EQ(docs[7].key, "ipopt.max_iter");
  EXPECT_EQ(docs[7].unit, "");
  EXPECT_EQ(docs[7].description, "paper: 10");
  EXPECT_EQ(docs[8].key, "ipopt.tol");
  EXPECT_EQ(docs[8].description, "");
  EXPECT_EQ(first_sentence("Two keys. And more."), "Two keys.");
}

TEST(ParamCatalog, UnitRule) {
  EXPECT_EQ(unit_of("accel_z_min_mps2", ""), "m/s^2");
  EXPECT_EQ(unit_of("speed_mps", ""), "m/s");
  EXPECT_EQ(unit_of("brake_kp_per_s", ""), "1/s");
  EXPECT_EQ(unit_of("collision_beta_per_m", ""), "1/m");
  EXPECT_EQ(unit_of("writer_period_ms", ""), "ms");
  EXPECT_EQ(unit_of("ipopt.mumps_mem_percent", ""), "%");
  EXPECT_EQ(unit_of("nearest_count", "M nearest points (paper: 3)"), "");
  EXPECT_EQ(unit_of("nearest_count", "(paper: 3) M nearest points"), "");
  EXPECT_EQ(unit_of("detour_step_rad", "(s)"), "rad");  // the name wins
}

TEST(ParamCatalog, EditDistanceAndClosestNames) {
  EXPECT_EQ(edit_distance("nearest_cont", "nearest_count"), 1);
  EXPECT_EQ(edit_distance("", "abc"), 3);
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3);
  const std::vector<std::string> keys{"nearest_count", "max_rounds", "speed_mps", "seed"};
  EXPECT_EQ(closest_names("nearest_cont", keys), std::vector<std::string>{"nearest_count"});
  EXPECT_EQ(closest_names("speed", keys), (std::vector<std::string>{"speed_mps", "seed"}));
  EXPECT_TRUE(closest_names("zzzzzzzz", keys).empty());
}

// Every leaf key of a YAML tree, walked independently of the comment reader.
std::set<std::string> leaf_keys(const YAML::Node& node, const std::string& prefix) {
  std::set<std::string> out;
  for (const auto& kv : node) {
    const std::string key = prefix + kv.first.as<std::string>();
    if (kv.second.IsMap()) {
      const auto sub = leaf_keys(kv.second, key + ".");
      out.insert(sub.begin(), sub.end());
    } else {
      out.insert(key);
    }
  }
  return out;
}

TEST(ParamCatalog, EveryKeyOfEveryBuiltInPluginIsDescribed) {
  const auto& all = PluginDefaultsRegistry::instance().all();
  std::set<std::string> plugins;
  for (const auto& e : all) plugins.insert(e.plugin);
  for (const char* p : {"camera", "collision_monitor", "dynamics", "goal", "logger", "mavlink",
                        "mpc", "perception"})
    EXPECT_TRUE(plugins.count(p)) << p << " registers no defaults";
  for (const auto& e : all) {
    const auto docs = document_plugin_params(e);
    std::set<std::string> documented;
    for (const auto& d : docs) {
      documented.insert(d.key);
      EXPECT_FALSE(d.description.empty())
          << e.source << ":" << d.line << ": " << d.key << ": no comment describes it";
    }
    const Params parsed = plugin_default_params(e);
    EXPECT_EQ(documented, leaf_keys(parsed.node(), "")) << e.source;
  }
}

}  // namespace
}  // namespace kestrel
