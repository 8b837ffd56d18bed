// A track that cannot be in the scene's frame is refused before any verdict
// (models/collision/track_placement.hpp): wholly outside the bounds, starting wholly below
// the ground or inside an obstacle. Touching is not refused (that is a contact).
#include "models/collision/track_placement.hpp"

#include <gtest/gtest.h>

#include <string>

#include "executive/base/error.hpp"

namespace kestrel::models {
namespace {

constexpr double kRadius = 0.1;

Scene room() {
  Scene s;
  s.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(-5, -5, -1), Eigen::Vector3d(5, 5, 4));
  s.ground_z_m = 0.0;
  Obstacle desk;
  desk.shape =
      Box{Eigen::Vector3d(2, 0, 0.5), Eigen::Vector3d(1, 1, 1), Eigen::Quaterniond::Identity()};
  desk.source_line = 7;
  desk.name = "desk";
  s.obstacles.push_back(desk);
  return s;
}

// The message of the refusal, or "" when the track is accepted.
std::string refusal(const Scene& scene, std::vector<Eigen::Vector3d> positions) {
  CollisionWorld world(scene);
  std::vector<std::int64_t> t_ns;
  for (std::size_t i = 0; i < positions.size(); ++i)
    t_ns.push_back(static_cast<std::int64_t>(i) * 10'000'000);
  try {
    check_track_placement(scene, world, t_ns, positions, kRadius, "log.txt", "room.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(TrackPlacement, InsideTheSceneIsAccepted) {
  EXPECT_EQ(refusal(room(), {{0, 0, 1}, {1, 0, 1}}), "");
}

TEST(TrackPlacement, WhollyOutsideTheBoundsIsRefused) {
  const std::string why = refusal(room(), {{20, 0, 1}, {21, 0, 1}});
  EXPECT_NE(why.find("log.txt: the track lies wholly outside the scene's bounds (room.yaml"),
            std::string::npos)
      << why;
  EXPECT_NE(why.find("--transform"), std::string::npos) << why;
  // One sample inside is enough to go on.
  EXPECT_EQ(refusal(room(), {{20, 0, 1}, {4, 0, 1}}), "");
}

TEST(TrackPlacement, StartingUndergroundIsRefusedButTouchingIsNot) {
  const std::string why = refusal(room(), {{0, 0, -0.5}, {0, 0, 1}});
  EXPECT_NE(why.find("is 0.500 m below the ground plane z = 0 of room.yaml"), std::string::npos)
      << why;
  EXPECT_NE(why.find("(--frame ned)"), std::string::npos) << why;
  EXPECT_EQ(refusal(room(), {{0, 0, -0.05}, {0, 0, 1}}), "");  // less than the radius: a touch
  Scene no_ground = room();
  no_ground.ground_plane = false;
  EXPECT_EQ(refusal(no_ground, {{0, 0, -0.5}, {0, 0, 1}}), "");
}

TEST(TrackPlacement, StartingInsideAnObstacleIsRefusedAndNamed) {
  const std::string why = refusal(room(), {{2, 0, 0.5}, {0, 0, 1}});
  EXPECT_NE(why.find("is 0.500 m inside obstacle 0 (box, line 7, desk) of room.yaml"),
            std::string::npos)
      << why;
  EXPECT_EQ(refusal(room(), {{2.45, 0, 0.5}, {0, 0, 1}}), "");  // 5 cm in: a touch
  EXPECT_EQ(refusal(room(), {{0, 0, 1}, {2, 0, 0.5}}), "");     // later samples: contacts
}

}  // namespace
}  // namespace kestrel::models
