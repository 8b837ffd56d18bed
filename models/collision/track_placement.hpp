#pragma once
// Does a logged track sit in the scene at all? Checked by `kestrel verify` after the
// plausibility checks and before any verdict, so a log in another frame than the scene (NED
// read as ENU, a motion-capture origin metres away from the scene's) is refused with a hint
// instead of being reported as contacts at t = 0.
//
// Refused (ConfigError, exit 2), in this order:
//   - every sample outside the scene's `bounds`;
//   - the first sample's vehicle sphere wholly below the ground plane (centre more than the
//     radius below ground_z_m);
//   - the first sample's vehicle sphere wholly inside an obstacle (centre deeper than the
//     radius; meshes only when watertight, see collision_world.hpp).
// A first sample that only touches (a vehicle resting on the ground) is not refused: that is
// a contact, and the report says so.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "models/collision/collision_world.hpp"
#include "models/scene/scene.hpp"

namespace kestrel::models {

// `track` and `scene_path` name the files in the message; t_ns and positions_m as for
// verify_path (same length, >= 1 sample). The world must be built from `scene`.
void check_track_placement(const Scene& scene, CollisionWorld& world,
                           const std::vector<std::int64_t>& t_ns,
                           const std::vector<Eigen::Vector3d>& positions_m, double radius_m,
                           const std::string& track, const std::string& scene_path);

}  // namespace kestrel::models
