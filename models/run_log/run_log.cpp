#include "models/run_log/run_log.hpp"

#include <bit>
#include <cstring>
#include <fstream>
#include <iterator>

#include "executive/base/error.hpp"

namespace kestrel::models {
namespace {

static_assert(std::endian::native == std::endian::little,
              "run_log writes and reads its files in the host's (little-endian) byte order");

template <typename T>
void put(unsigned char* out, std::size_t at, T v) {
  std::memcpy(out + at, &v, sizeof v);
}
template <typename T>
T get(const std::string& bytes, std::size_t at) {
  T v;
  std::memcpy(&v, bytes.data() + at, sizeof v);
  return v;
}

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot read");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string cut_note(const std::string& path, std::size_t index, std::size_t at, std::size_t have,
                     std::size_t need) {
  return path + ": record " + std::to_string(index + 1) + " at byte " + std::to_string(at) +
         " is cut (" + std::to_string(have) + " of " + std::to_string(need) +
         " bytes; a killed run): the " + std::to_string(index) + " records before it are used";
}

void check_magic(const std::string& path, const std::string& bytes, std::size_t at,
                 std::size_t index, const char (&magic)[4]) {
  if (std::memcmp(bytes.data() + at, magic, 4) != 0)
    throw ConfigError(path + ": record " + std::to_string(index + 1) + " at byte " +
                      std::to_string(at) + ": not a record (no '" + std::string(magic, 4) +
                      "' magic)");
}

}  // namespace

void encode_point_frame_header(const PointFrameHeader& h,
                               std::array<unsigned char, kPointFrameHeaderBytes>& out) {
  unsigned char* o = out.data();
  std::memcpy(o, kPointFrameMagic, 4);
  put<std::uint32_t>(o, 4, h.obstacle_count);
  put<std::uint32_t>(o, 8, h.edge_count);
  put<std::uint32_t>(o, 12, h.blind ? 1u : 0u);
  put<std::int64_t>(o, 16, h.capture_ns);
  put<std::int64_t>(o, 24, h.frame_index);
  put<std::uint32_t>(o, 32, h.obstacle_total);
  put<std::uint32_t>(o, 36, h.edge_total);
  put<std::uint32_t>(o, 40, h.map_obstacle_total);
  put<std::uint32_t>(o, 44, h.keyframes);
}

void encode_depth_frame_header(const DepthFrameHeader& h,
                               std::array<unsigned char, kDepthFrameHeaderBytes>& out) {
  unsigned char* o = out.data();
  std::memcpy(o, kDepthFrameMagic, 4);
  put<std::uint32_t>(o, 4, h.width_px);
  put<std::uint32_t>(o, 8, h.height_px);
  put<std::uint32_t>(o, 12, h.stride_px);
  put<std::int64_t>(o, 16, h.capture_ns);
  const double d[] = {h.fx_px,
                      h.fy_px,
                      h.cx_px,
                      h.cy_px,
                      h.camera_position_m.x(),
                      h.camera_position_m.y(),
                      h.camera_position_m.z(),
                      h.world_from_camera.w(),
                      h.world_from_camera.x(),
                      h.world_from_camera.y(),
                      h.world_from_camera.z()};
  for (std::size_t i = 0; i < std::size(d); ++i) put<double>(o, 24 + 8 * i, d[i]);
}

RecordFile<PointFrame> read_point_frames(const std::string& path) {
  const std::string bytes = read_all(path);
  RecordFile<PointFrame> out;
  std::size_t at = 0;
  while (at < bytes.size()) {
    const std::size_t index = out.records.size();
    const std::size_t left = bytes.size() - at;
    if (left < kPointFrameHeaderBytes) {
      out.notes.push_back(cut_note(path, index, at, left, kPointFrameHeaderBytes));
      break;
    }
    check_magic(path, bytes, at, index, kPointFrameMagic);
    PointFrame f;
    f.header.obstacle_count = get<std::uint32_t>(bytes, at + 4);
    f.header.edge_count = get<std::uint32_t>(bytes, at + 8);
    f.header.blind = (get<std::uint32_t>(bytes, at + 12) & 1u) != 0;
    f.header.capture_ns = get<std::int64_t>(bytes, at + 16);
    f.header.frame_index = get<std::int64_t>(bytes, at + 24);
    f.header.obstacle_total = get<std::uint32_t>(bytes, at + 32);
    f.header.edge_total = get<std::uint32_t>(bytes, at + 36);
    f.header.map_obstacle_total = get<std::uint32_t>(bytes, at + 40);
    f.header.keyframes = get<std::uint32_t>(bytes, at + 44);
    const std::uint64_t points =
        std::uint64_t{f.header.obstacle_count} + std::uint64_t{f.header.edge_count};
    const std::uint64_t need = kPointFrameHeaderBytes + 12 * points;
    if (need > left) {
      out.notes.push_back(cut_note(path, index, at, left, need));
      break;
    }
    const auto point = [&](std::uint64_t k) {
      const std::size_t p = at + kPointFrameHeaderBytes + 12 * k;
      return Eigen::Vector3f(get<float>(bytes, p), get<float>(bytes, p + 4),
                             get<float>(bytes, p + 8));
    };
    f.obstacle_points.reserve(f.header.obstacle_count);
    for (std::uint64_t k = 0; k < f.header.obstacle_count; ++k)
      f.obstacle_points.push_back(point(k));
    f.edge_points.reserve(f.header.edge_count);
    for (std::uint64_t k = f.header.obstacle_count; k < points; ++k)
      f.edge_points.push_back(point(k));
    out.records.push_back(std::move(f));
    at += need;
  }
  return out;
}

RecordFile<DepthRecord> read_depth_frames(const std::string& path) {
  const std::string bytes = read_all(path);
  RecordFile<DepthRecord> out;
  std::size_t at = 0;
  while (at < bytes.size()) {
    const std::size_t index = out.records.size();
    const std::size_t left = bytes.size() - at;
    if (left < kDepthFrameHeaderBytes) {
      out.notes.push_back(cut_note(path, index, at, left, kDepthFrameHeaderBytes));
      break;
    }
    check_magic(path, bytes, at, index, kDepthFrameMagic);
    DepthRecord r;
    DepthFrameHeader& h = r.header;
    h.width_px = get<std::uint32_t>(bytes, at + 4);
    h.height_px = get<std::uint32_t>(bytes, at + 8);
    h.stride_px = get<std::uint32_t>(bytes, at + 12);
    h.capture_ns = get<std::int64_t>(bytes, at + 16);
    double d[11];
    for (std::size_t i = 0; i < std::size(d); ++i) d[i] = get<double>(bytes, at + 24 + 8 * i);
    h.fx_px = d[0];
    h.fy_px = d[1];
    h.cx_px = d[2];
    h.cy_px = d[3];
    h.camera_position_m = {d[4], d[5], d[6]};
    h.world_from_camera = Eigen::Quaterniond(d[7], d[8], d[9], d[10]);
    const std::uint64_t pixels = std::uint64_t{h.width_px} * std::uint64_t{h.height_px};
    const std::uint64_t need = kDepthFrameHeaderBytes + 2 * pixels;
    if (need > left) {
      out.notes.push_back(cut_note(path, index, at, left, need));
      break;
    }
    r.depth_mm.resize(pixels);
    std::memcpy(r.depth_mm.data(), bytes.data() + at + kDepthFrameHeaderBytes, 2 * pixels);
    out.records.push_back(std::move(r));
    at += need;
  }
  return out;
}

}  // namespace kestrel::models
