#pragma once
// A run folder as a Foxglove-ready MCAP log (`kestrel export RUN_DIR --format mcap`,
// docs/logs.md): the flight in 3D with a time slider, in Foxglove's published schemas
// (foxglove.SceneUpdate, foxglove.FrameTransform, foxglove.PoseInFrame) with JSON encoding.
//
// Topics, from the files of the run folder (docs/file-formats.md, "Run folder"):
//   /scene          foxglove.SceneUpdate, once at the first time: scene.yaml's obstacles
//                   (cylinders, boxes, spheres, capsules as a cylinder and two spheres, meshes
//                   as triangle lists), the ground plane, start and goal, the flown path
//   /tf             foxglove.FrameTransform world -> body, every trajectory.csv row
//   /vehicle/pose   foxglove.PoseInFrame, every trajectory.csv row
//   /horizons       foxglove.SceneUpdate, one line strip "horizon" per horizons.csv plan
//                   (replaced by the next: the same entity id)
//   /commands       kestrel.Command (a JSON schema of ours): every commands.csv row
// A missing commands.csv or horizons.csv leaves its topic out (a note says so). The run
// folder holds no per-frame obstacle or edge points and no depth images (the logger writes
// none): the notes say so, and asking for depth images (`depth_images`) is noted, not faked.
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
