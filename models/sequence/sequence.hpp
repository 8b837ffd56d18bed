#pragma once
// Recorded depth + pose sequences for `kestrel replay` (docs/replay.md), read whole into
// memory before a run: no notion of tasks (plugins/sequence plays them into a schedule).
//
// Layouts (detect_sequence_layout tells them apart by what the path holds):
//   kTum          a TUM RGB-D folder: depth.txt ("timestamp filename", PNGs 16-bit at 1/5000 m)
//                 and groundtruth.txt ("timestamp tx ty tz qx qy qz qw", the camera's optical
//                 centre in the world). Each depth frame takes the ground-truth pose
//                 associated with it by TUM's associate.py rule: every (depth, pose) pair
//                 closer in time than max_difference_s is a candidate, candidates are taken
//                 by increasing difference, each stamp used at most once; a frame left
//                 without a pose is skipped (a warning names its depth.txt line). The
//                 intrinsics: SequenceOptions::camera, else the Freiburg camera the folder's
//                 name says (fr1 / fr2 / fr3, or freiburg1..3; the TUM documentation's values).
//   kSevenScenes  a 7-Scenes folder: frame-XXXXXX.depth.png (16-bit millimetres; 0 and 65535
//                 invalid) + frame-XXXXXX.pose.txt (4x4 camera-to-world), no timestamps:
//                 frame i is at i / frame_rate_hz. Intrinsics: camera-intrinsics.txt
//                 (3x3), else SequenceOptions::camera.
//   kRunFolder    a `kestrel run` folder: its trajectory.csv (the true body state) as the
//                 poses, no depth frames (a run folder stores none: the replay renders them
//                 again from the folder's scene.yaml, executive/examples/replay_run.yaml).
//   kBag          a ROS 1 bag; read by the loader plugins/ros registers (register_sequence_loader)
//                 when Kestrel is built with ROS.
//
// Times are integer nanoseconds from the first depth frame (the first pose for a run
// folder); origin_s keeps that instant in the file's own clock. Bad lines (unparsable,
// NaN / inf, a time not after the previous one), missing or unreadable PNGs and gaps longer
// than max_gap_s are skipped or kept with a warning in `warnings`, each naming the file and
// line ("kestrel: DIR/depth.txt:12: timestamp: not after the previous line's (got ...)").
// A sequence with no usable frame (or pose) is a ConfigError.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace kestrel::models {

enum class SequenceLayout { kAuto, kTum, kSevenScenes, kRunFolder, kBag };
const char* sequence_layout_name(SequenceLayout layout);
// "auto", "tum", "7scenes", "run", "bag"; ConfigError otherwise.
SequenceLayout sequence_layout_from_name(const std::string& name);
// What `path` holds: a .bag file, a folder with depth.txt + groundtruth.txt, one with
// frame-000000.depth.png, one with trajectory.csv + summary.json. ConfigError otherwise,
// saying what was looked for.
SequenceLayout detect_sequence_layout(const std::string& path);

// A pinhole camera in the image's own pixels (x right, y down, z forward).
struct SequenceCamera {
  int width_px = 0, height_px = 0;
  double fx_px = 0, fy_px = 0, cx_px = 0, cy_px = 0;
};

struct SequencePose {
  std::int64_t t_ns = 0;  // from the sequence's origin
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // unit
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();           // world
  // The specific thrust (hover (0, 0, 9.81)) where the file records it (run folders).
  std::optional<Eigen::Vector3d> thrust_accel_mps2;
};

struct SequenceFrame {
  std::int64_t t_ns = 0;  // capture, from the sequence's origin
  SequencePose pose;      // at capture (the associated pose)
  SequenceCamera camera;
  bool f32 = false;                 // float metres; else uint16 * scale_m
  double scale_m = 1.0;             // metres per unit (uint16)
  std::vector<std::uint8_t> bytes;  // row-major, width * height * (2 or 4)
  std::string source;               // "FILE:LINE" or "FILE" of the frame, for messages
};

struct RecordedSequence {
  SequenceLayout layout = SequenceLayout::kAuto;
  std::string path;
  double origin_s = 0.0;              // time 0 in the file's own clock
  bool poses_are_camera = true;       // TUM, 7-Scenes: the optical frame's pose; else the body's
  std::vector<SequencePose> poses;    // strictly increasing t_ns
  std::vector<SequenceFrame> frames;  // strictly increasing t_ns
  std::vector<std::string> warnings;  // "kestrel: FILE:LINE: key: what (got VALUE)"
  std::int64_t end_ns() const;        // the last frame's time (the last pose's without frames)
};

struct SequenceOptions {
  std::string path;
  SequenceLayout layout = SequenceLayout::kAuto;
  double max_difference_s = 0.02;        // TUM association (associate.py's default)
  double max_gap_s = 0.1;                // a longer gap between frames or poses is warned about
  double frame_rate_hz = 30.0;           // 7-Scenes (no timestamps)
  std::optional<SequenceCamera> camera;  // overrides the dataset's intrinsics
  // Bags: the topics (depth sensor_msgs/Image, its CameraInfo, the pose).
  std::string depth_topic, camera_info_topic, pose_topic;
  double max_bytes = 4e9;  // all depth images together; more is a ConfigError
};

// Reads the sequence (the layout detected when kAuto). ConfigError on a missing or unusable
// sequence, naming the file.
RecordedSequence load_sequence(const SequenceOptions& options);

// The kBag loader lives where the ROS headers may be included (plugins/ros): it registers
// itself at start-up. Without it load_sequence refuses bags with a clear message.
using SequenceLoader = RecordedSequence (*)(const SequenceOptions& options);
void register_sequence_loader(SequenceLayout layout, SequenceLoader loader);

// --- building blocks for loaders -------------------------------------------------------

// TUM associate.py: pairs (index into a, index into b) with |a - b| < max_difference, taken
// greedily by increasing difference, each index at most once; sorted by the index into a.
// Both lists sorted ascending.
std::vector<std::pair<std::size_t, std::size_t>> associate_by_time(const std::vector<double>& a,
                                                                   const std::vector<double>& b,
                                                                   double max_difference);
// Velocities of poses (sorted, >= 2) by central differences (one-sided at the ends).
void set_velocities_by_differences(std::vector<SequencePose>& poses);
// Warns (into `warnings`) about each step between consecutive times longer than max_gap_s.
void warn_gaps(const std::vector<std::int64_t>& t_ns, double max_gap_s, const std::string& what,
               std::vector<std::string>& warnings);
// Reads a 16-bit single-channel PNG (libpng) into host-order uint16 values. Returns an
// empty string and fills the output on success, else what is wrong.
std::string read_png_u16(const std::string& path, int& width, int& height,
                         std::vector<std::uint8_t>& bytes);

}  // namespace kestrel::models
