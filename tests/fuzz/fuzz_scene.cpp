// The scene reader, then FCL on what it accepts: a scene that passes parse_scene must
// build a CollisionWorld and answer a query without crashing (the 1e300 cases).
#include "models/collision/collision_world.hpp"
#include "models/scene/scene.hpp"
#include "tests/fuzz/fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return kestrel_fuzz_one(data, size, [](const std::string& text) {
    // Mesh paths resolve under a folder that does not exist: the mesh reader has its own
    // target (fuzz_mesh).
    const kestrel::models::Scene scene =
        kestrel::models::parse_scene(text, "/nonexistent/fuzz_scene.yaml");
    if (scene.obstacles.size() > 200) return;  // FCL's cost, not the reader's
    kestrel::models::CollisionWorld world(scene);
    world.swept_distance_to_scene(scene.start, scene.goal, 0.1);
  });
}
