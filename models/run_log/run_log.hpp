#pragma once
// The binary files the logger writes into a run folder beside its CSV files
// (docs/file-formats.md, "Run folder: points.bin and depth.bin"): one record per perception
// frame, appended whole and flushed pass by pass, so a killed run leaves at most one cut
// record at the end. Little-endian; every record starts with a 4-byte magic.
//
//   points.bin  per frame: a 48-byte header, then float32 x y z (metres, world) of the
//               frame's obstacle points, then of the map's edge points (both decimated
//               to a bound)
//   depth.bin   per recorded depth frame: a 112-byte header (time, size, intrinsics, the
//               camera's pose), then uint16 depth in millimetres, row-major, 0 = no return
//
// The encoders are for the logger's writer thread (they fill a caller's buffer); the
// readers load a whole file (export, tests) and say where a cut record stopped them.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace kestrel::models {

inline constexpr char kPointFrameMagic[4] = {'K', 'P', 'T', '1'};
inline constexpr std::size_t kPointFrameHeaderBytes = 48;
inline constexpr char kDepthFrameMagic[4] = {'K', 'D', 'P', '1'};
inline constexpr std::size_t kDepthFrameHeaderBytes = 112;

// One frame of points.bin (the header fields, then the points).
struct PointFrameHeader {
  std::uint32_t obstacle_count = 0;      // obstacle points in this record
  std::uint32_t edge_count = 0;          // edge points in this record
  bool blind = false;                    // flags bit 0: perception called the frame blind
  std::int64_t capture_ns = 0;           // the depth frame's capture time (run clock)
  std::int64_t frame_index = 0;          // perception's frame counter
  std::uint32_t obstacle_total = 0;      // the frame's obstacle points before decimation
  std::uint32_t edge_total = 0;          // the map's edge points before decimation
  std::uint32_t map_obstacle_total = 0;  // the map's obstacle points (frame + keyframes)
  std::uint32_t keyframes = 0;           // the map's keyframes
};
void encode_point_frame_header(const PointFrameHeader& h,
                               std::array<unsigned char, kPointFrameHeaderBytes>& out);

struct PointFrame {
  PointFrameHeader header;
  std::vector<Eigen::Vector3f> obstacle_points;
  std::vector<Eigen::Vector3f> edge_points;
};

// One frame of depth.bin.
struct DepthFrameHeader {
  std::uint32_t width_px = 0;   // of the written image (after decimation)
  std::uint32_t height_px = 0;  // of the written image
  std::uint32_t stride_px = 1;  // every stride-th pixel of every stride-th row was written
  std::int64_t capture_ns = 0;
  double fx_px = 0, fy_px = 0, cx_px = 0, cy_px = 0;            // intrinsics of the written image
  Eigen::Vector3d camera_position_m = Eigen::Vector3d::Zero();  // optical centre, world
  Eigen::Quaterniond world_from_camera = Eigen::Quaterniond::Identity();  // camera x right,
                                                                          // y down, z forward
};
void encode_depth_frame_header(const DepthFrameHeader& h,
                               std::array<unsigned char, kDepthFrameHeaderBytes>& out);

struct DepthRecord {
  DepthFrameHeader header;
  std::vector<std::uint16_t> depth_mm;  // width * height, row-major
};

// What a reader got: the whole records, and notes (a cut last record: where it stopped).
template <typename Record>
struct RecordFile {
  std::vector<Record> records;
  std::vector<std::string> notes;
};

// Throws ConfigError naming the file and byte offset for a record that is not one (wrong
// magic, impossible counts) before the last; a last record cut short is left out with a
// note "FILE: record N at byte B is cut (S of T bytes): the N records before it are used".
RecordFile<PointFrame> read_point_frames(const std::string& path);
RecordFile<DepthRecord> read_depth_frames(const std::string& path);

}  // namespace kestrel::models
