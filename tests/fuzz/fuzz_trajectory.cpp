// The trajectory readers (TUM, EuRoC, kestrel CSV, detected from the content), then verify_path on
// what they accept against a one-post scene (the 1e20 / 1e155 / 9e9 s cases).
#include "models/collision/collision_world.hpp"
#include "models/collision/path_verification.hpp"
#include "models/trajectory/trajectory.hpp"
#include "tests/fuzz/fuzz_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace km = kestrel::models;
  return kestrel_fuzz_one(data, size, [](const std::string& text) {
    const km::Trajectory t = km::parse_trajectory(text, "fuzz.traj");
    t.duration_s();
    t.path_length_m();
    if (t.samples.size() > 500) return;
    static km::Scene scene = [] {
      km::Scene s;
      km::Cylinder post;
      post.center = Eigen::Vector3d(10, 0, 2);
      post.height_m = 4;
      s.obstacles.push_back({post, 1, "post"});
      return s;
    }();
    static km::CollisionWorld world(scene);
    std::vector<std::int64_t> t_ns;
    std::vector<Eigen::Vector3d> p;
    for (const auto& s : t.samples) {
      t_ns.push_back(s.t_ns);
      p.push_back(s.position_m);
    }
    km::verify_path(world, t_ns, p, 0.1, 5);
  });
}
