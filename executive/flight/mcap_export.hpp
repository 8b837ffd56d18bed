#pragma once
// A run folder as a Foxglove-ready MCAP log (`kestrel export RUN_DIR --format mcap`,
// docs/logs.md): the flight in 3D with a time slider, in Foxglove's published schemas
// (foxglove.SceneUpdate, foxglove.FrameTransform, foxglove.PoseInFrame, foxglove.PointCloud,
// foxglove.RawImage) with JSON encoding.
//
// Topics, from the files of the run folder (docs/file-formats.md, "Run folder"):
//   /scene          foxglove.SceneUpdate, once at the first time: scene.yaml's obstacles
//                   (cylinders, boxes, spheres, capsules as a cylinder and two spheres, meshes
//                   as triangle lists), the ground plane, start and goal, the flown path
//   /tf             foxglove.FrameTransform world -> body, every trajectory.csv row, and
//                   world -> camera at each exported depth image
//   /vehicle/pose   foxglove.PoseInFrame, every trajectory.csv row
//   /horizons       foxglove.SceneUpdate, one line strip "horizon" per horizons.csv plan
//                   (replaced by the next: the same entity id)
//   /commands       kestrel.Command (a JSON schema of ours): every commands.csv row
//   /points/obstacles, /points/edges
//                   foxglove.PointCloud (float32 x y z, world), one per points.bin frame at
//                   its capture time: the frame's obstacle points, the map's edge points
//   /depth          foxglove.RawImage 16UC1 (millimetres, 0 = no return, frame `camera`),
//                   one per depth.bin image, only when `depth_images` is asked
// A missing file leaves its topics out, and a last line or record cut short (a killed run)
// is skipped: the notes say which file and where. Depth images asked for but not recorded
// are noted, not faked.
#include <cstdint>
#include <string>
#include <vector>

namespace kestrel::flight {

struct McapExportOptions {
  bool depth_images = false;           // asked for depth images
  std::size_t chunk_bytes = 1u << 20;  // MCAP chunk size before it is closed
};

struct McapTopic {
  std::string topic;
  std::string schema;
  std::uint64_t messages = 0;
};

struct McapExport {
  std::string bytes;  // the whole .mcap file
  std::vector<McapTopic> topics;
  std::uint64_t messages = 0;
  std::uint32_t chunks = 0;
  std::vector<std::string> notes;  // what the run folder did not hold
};

// Throws ConfigError naming the file (no trajectory.csv, a malformed row, a bad scene).
McapExport export_run_mcap(const std::string& run_dir, const McapExportOptions& options = {});

}  // namespace kestrel::flight
