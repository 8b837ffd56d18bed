// The URDF reader (iterative XML, link tree, collision shapes), then FCL on the result.
#include "models/collision/collision_world.hpp"
#include "models/scene/import.hpp"
#include "tests/fuzz/fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return kestrel_fuzz_one(data, size, [](const std::string& text) {
    kestrel::models::Scene scene;
    scene.obstacles = kestrel::models::parse_urdf(text, "fuzz.urdf");
    if (scene.obstacles.size() > 200) return;
    kestrel::models::CollisionWorld world(scene);
    world.swept_distance_to_scene(Eigen::Vector3d(-6, 0, 1.5), Eigen::Vector3d(6, 0, 1.5), 0.1);
  });
}
