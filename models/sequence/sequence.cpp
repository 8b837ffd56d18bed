#include "models/sequence/sequence.hpp"

#include <png.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "executive/base/error.hpp"
#include "models/trajectory/trajectory.hpp"

namespace kestrel::models {
namespace fs = std::filesystem;
namespace {

std::map<SequenceLayout, SequenceLoader>& loaders() {
  static std::map<SequenceLayout, SequenceLoader> m;
  return m;
}

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string where(const std::string& file, int line) { return file + ":" + std::to_string(line); }

// "kestrel: FILE:LINE: key: what (got VALUE)"
std::string warning(const std::string& at, const std::string& key, const std::string& what,
                    const std::string& got) {
  return "kestrel: " + at + ": " + key + ": " + what + (got.empty() ? "" : " (got " + got + ")");
}

// Seconds text -> integer nanoseconds, exact to the nanosecond for epoch stamps.
bool parse_seconds_ns(const std::string& text, std::int64_t& ns) {
  errno = 0;
  char* end = nullptr;
  const long double s = std::strtold(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || errno != 0 || !std::isfinite(s) ||
      std::fabs(s) > 9.0e9L)
    return false;
  ns = static_cast<std::int64_t>(std::llroundl(s * 1e9L));
  return true;
}

bool finite_pose(const SequencePose& p) {
  return p.position_m.allFinite() && p.orientation.coeffs().allFinite() &&
         std::abs(p.orientation.norm() - 1.0) < 1e-3;
}

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream in(line);
  std::string f;
  while (in >> f) out.push_back(f);
  return out;
}

struct StampedLine {
  std::int64_t t_ns = 0;  // file clock
  int line = 0;
  std::vector<std::string> fields;  // after the timestamp
};

// A "timestamp ..." file (TUM): comments '#', fields split on white space. Lines that do not
// parse or whose time does not increase are skipped with a warning.
std::vector<StampedLine> read_stamped_lines(const std::string& file, std::size_t fields,
                                            std::vector<std::string>& warnings) {
  std::ifstream in(file);
  if (!in) throw ConfigError(file + ": cannot open");
  std::vector<StampedLine> out;
  std::string text;
  int line = 0;
  while (std::getline(in, text)) {
    ++line;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    if (text.find_first_not_of(" \t") == std::string::npos ||
        text[text.find_first_not_of(" \t")] == '#')
      continue;
    std::vector<std::string> f = split_fields(text);
    StampedLine s;
    s.line = line;
    if (f.size() < fields + 1) {
      warnings.push_back(warning(where(file, line), "line",
                                 "expected " + std::to_string(fields + 1) + " fields, skipped",
                                 std::to_string(f.size())));
      continue;
    }
    if (!parse_seconds_ns(f[0], s.t_ns)) {
      warnings.push_back(warning(where(file, line), "timestamp", "not a number, skipped", f[0]));
      continue;
    }
    if (!out.empty() && s.t_ns <= out.back().t_ns) {
      warnings.push_back(warning(where(file, line), "timestamp",
                                 s.t_ns == out.back().t_ns
                                     ? "the same as the previous line's, skipped"
                                     : "before the previous line's (unsorted), skipped",
                                 f[0]));
      continue;
    }
    s.fields.assign(f.begin() + 1, f.end());
    out.push_back(std::move(s));
  }
  return out;
}

bool parse_doubles(const std::vector<std::string>& f, std::size_t from, std::size_t n,
                   double* out) {
  for (std::size_t i = 0; i < n; ++i) {
    char* end = nullptr;
    const std::string& s = f[from + i];
    out[i] = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0') return false;
  }
  return true;
}

// The Freiburg cameras (TUM RGB-D documentation) by the folder's name.
std::optional<SequenceCamera> freiburg_camera(const std::string& dir) {
  std::string name = fs::path(dir).lexically_normal().filename().string();
  if (name.empty()) name = fs::path(dir).lexically_normal().parent_path().filename().string();
  auto has = [&](const char* a, const char* b) {
    return name.find(a) != std::string::npos || name.find(b) != std::string::npos;
  };
  SequenceCamera c;
  c.width_px = 640, c.height_px = 480;
  if (has("freiburg1", "fr1")) {
    c.fx_px = 517.3, c.fy_px = 516.5, c.cx_px = 318.6, c.cy_px = 255.3;
  } else if (has("freiburg2", "fr2")) {
    c.fx_px = 520.9, c.fy_px = 521.0, c.cx_px = 325.1, c.cy_px = 249.7;
  } else if (has("freiburg3", "fr3")) {
    c.fx_px = 535.4, c.fy_px = 539.2, c.cx_px = 320.1, c.cy_px = 247.6;
  } else {
    return std::nullopt;
  }
  return c;
}

// Loads the PNG into the frame; false (with a warning) when it cannot.
bool load_depth_png(const std::string& png, const std::string& at, SequenceFrame& frame,
                    std::vector<std::string>& warnings, double& total_bytes, double max_bytes) {
  int w = 0, h = 0;
  const std::string error = read_png_u16(png, w, h, frame.bytes);
  if (!error.empty()) {
    warnings.push_back(warning(at, "depth", error + ", frame skipped", png));
    return false;
  }
  if (frame.camera.width_px == 0) frame.camera.width_px = w, frame.camera.height_px = h;
  if (w != frame.camera.width_px || h != frame.camera.height_px) {
    warnings.push_back(warning(at, "depth",
                               "image size differs from the camera's " +
                                   std::to_string(frame.camera.width_px) + "x" +
                                   std::to_string(frame.camera.height_px) + ", frame skipped",
                               std::to_string(w) + "x" + std::to_string(h)));
    return false;
  }
  total_bytes += static_cast<double>(frame.bytes.size());
  if (total_bytes > max_bytes)
    throw ConfigError(at + ": the depth images exceed " + num(max_bytes / 1e6) +
                      " MB in memory (replay a shorter part of the sequence)");
  frame.source = at;
  return true;
}

void check_usable(const RecordedSequence& s) {
  if (s.layout != SequenceLayout::kRunFolder && s.frames.empty())
    throw ConfigError(s.path + ": no usable depth frame (" + std::to_string(s.warnings.size()) +
                      " warnings" + (s.warnings.empty() ? "" : ", first: " + s.warnings.front()) +
                      ")");
  if (s.poses.size() < 2) throw ConfigError(s.path + ": fewer than two usable poses");
}

// A folder with TUM's depth.txt but not TUM's groundtruth.txt: why it is not a TUM RGB-D
// sequence, or "" when it is one (or has no depth.txt at all).
std::string not_tum_reason(const fs::path& p) {
  if (!fs::exists(p / "depth.txt") || fs::exists(p / "groundtruth.txt")) return "";
  const std::string path = p.string();
  if (fs::exists(p / "truth_cam_poses.txt"))
    return path +
           ": not a TUM RGB-D sequence: a keyframe subset re-laid out by another tool "
           "(depth.txt's timestamps are frame numbers 0, 1, 2, ..., the poses are in "
           "truth_cam_poses.txt, one per keyframe by line, ~0.7 s apart) and no "
           "groundtruth.txt. kestrel replay reads TUM's own layout (depth.txt with the "
           "recording's timestamps + groundtruth.txt, associated by time), 7-Scenes, run "
           "folders and bags (docs/replay.md, \"Layouts\")";
  return path +
         ": depth.txt but no groundtruth.txt: a TUM RGB-D sequence needs both (its poses are "
         "associated with the depth frames by time)";
}

RecordedSequence load_tum(const SequenceOptions& o) {
  RecordedSequence s;
  s.layout = SequenceLayout::kTum;
  s.path = o.path;
  s.poses_are_camera = true;
  if (const std::string why = not_tum_reason(o.path); !why.empty()) throw ConfigError(why);
  const std::string depth_txt = (fs::path(o.path) / "depth.txt").string();
  const std::string gt_txt = (fs::path(o.path) / "groundtruth.txt").string();
  std::optional<SequenceCamera> camera = o.camera ? o.camera : freiburg_camera(o.path);
  if (!camera)
    throw ConfigError(o.path +
                      ": cannot tell the camera (the folder's name says no fr1/fr2/fr3): give "
                      "the intrinsics (kestrel replay --intrinsics FX,FY,CX,CY)");
  const std::vector<StampedLine> depth = read_stamped_lines(depth_txt, 1, s.warnings);
  const std::vector<StampedLine> gt = read_stamped_lines(gt_txt, 7, s.warnings);
  if (depth.empty()) throw ConfigError(depth_txt + ": no depth frame listed");

  // Ground truth, NaN-free.
  std::vector<SequencePose> poses;
  std::vector<std::int64_t> pose_file_ns;
  for (const StampedLine& l : gt) {
    double v[7];
    SequencePose p;
    if (!parse_doubles(l.fields, 0, 7, v)) {
      s.warnings.push_back(warning(where(gt_txt, l.line), "pose", "not 7 numbers, skipped", ""));
      continue;
    }
    p.position_m = Eigen::Vector3d(v[0], v[1], v[2]);
    p.orientation = Eigen::Quaterniond(v[6], v[3], v[4], v[5]);
    if (!finite_pose(p)) {
      s.warnings.push_back(warning(where(gt_txt, l.line), "pose",
                                   "NaN / inf or a quaternion that is not unit, skipped",
                                   l.fields[0] + " ..."));
      continue;
    }
    p.orientation.normalize();
    poses.push_back(p);
    pose_file_ns.push_back(l.t_ns);
  }
  if (poses.size() < 2) throw ConfigError(gt_txt + ": fewer than two usable poses");

  const std::int64_t origin_ns = depth.front().t_ns;
  s.origin_s = 1e-9 * static_cast<double>(origin_ns);
  for (std::size_t i = 0; i < poses.size(); ++i) poses[i].t_ns = pose_file_ns[i] - origin_ns;
  set_velocities_by_differences(poses);

  std::vector<double> depth_s, pose_s;
  for (const StampedLine& l : depth) depth_s.push_back(1e-9 * static_cast<double>(l.t_ns));
  for (std::int64_t t : pose_file_ns) pose_s.push_back(1e-9 * static_cast<double>(t));
  const auto pairs = associate_by_time(depth_s, pose_s, o.max_difference_s);
  std::vector<std::size_t> pose_of(depth.size(), SIZE_MAX);
  for (const auto& [d, p] : pairs) pose_of[d] = p;

  double total = 0;
  for (std::size_t i = 0; i < depth.size(); ++i) {
    const std::string at = where(depth_txt, depth[i].line);
    if (pose_of[i] == SIZE_MAX) {
      s.warnings.push_back(warning(at, "timestamp",
                                   "no ground-truth pose within max_difference_s " +
                                       num(o.max_difference_s) + " s, frame skipped",
                                   depth[i].fields.empty() ? "" : depth[i].fields[0]));
      continue;
    }
    SequenceFrame f;
    f.t_ns = depth[i].t_ns - origin_ns;
    f.pose = poses[pose_of[i]];
    f.camera = *camera;
    f.f32 = false;
    f.scale_m = 1.0 / 5000.0;  // TUM: 5000 per metre
    const std::string png = (fs::path(o.path) / depth[i].fields[0]).string();
    if (!load_depth_png(png, at, f, s.warnings, total, o.max_bytes)) continue;
    s.frames.push_back(std::move(f));
  }
  s.poses = std::move(poses);
  std::vector<std::int64_t> ft;
  for (const SequenceFrame& f : s.frames) ft.push_back(f.t_ns);
  warn_gaps(ft, o.max_gap_s, depth_txt + ": depth frames", s.warnings);
  std::vector<std::int64_t> pt;
  for (const SequencePose& p : s.poses)
    if (p.t_ns >= 0 && p.t_ns <= (s.frames.empty() ? 0 : s.frames.back().t_ns))
      pt.push_back(p.t_ns);
  warn_gaps(pt, o.max_gap_s, gt_txt + ": poses", s.warnings);
  check_usable(s);
  return s;
}

RecordedSequence load_7scenes(const SequenceOptions& o) {
  RecordedSequence s;
  s.layout = SequenceLayout::kSevenScenes;
  s.path = o.path;
  s.poses_are_camera = true;
  if (!(o.frame_rate_hz > 0 && o.frame_rate_hz <= 10000))
    throw ConfigError("frame_rate_hz: must be in (0, 10000] (got " + num(o.frame_rate_hz) + ")");
  std::optional<SequenceCamera> camera = o.camera;
  const fs::path intr = fs::path(o.path) / "camera-intrinsics.txt";
  if (!camera && fs::exists(intr)) {
    std::ifstream in(intr);
    double k[9];
    for (double& v : k)
      if (!(in >> v)) throw ConfigError(intr.string() + ": expected a 3x3 matrix (9 numbers)");
    SequenceCamera c;
    c.fx_px = k[0], c.cx_px = k[2], c.fy_px = k[4], c.cy_px = k[5];
    if (!(c.fx_px > 0 && c.fy_px > 0))
      throw ConfigError(intr.string() + ": fx, fy: must be > 0 (got " + num(c.fx_px) + ", " +
                        num(c.fy_px) + ")");
    camera = c;
  }
  if (!camera)
    throw ConfigError(o.path +
                      ": no camera-intrinsics.txt: give the intrinsics "
                      "(kestrel replay --intrinsics FX,FY,CX,CY)");
  // Frame indices present, in order; a missing index is a gap.
  std::vector<int> indices;
  for (const auto& e : fs::directory_iterator(o.path)) {
    const std::string n = e.path().filename().string();
    int i = -1;
    char tail[32] = {0};
    if (std::sscanf(n.c_str(), "frame-%6d.%31s", &i, tail) == 2 &&
        std::strcmp(tail, "pose.txt") == 0)
      indices.push_back(i);
  }
  std::sort(indices.begin(), indices.end());
  if (indices.empty()) throw ConfigError(o.path + ": no frame-XXXXXX.pose.txt");
  const double period_ns = 1e9 / o.frame_rate_hz;
  const int first = indices.front();
  double total = 0;
  for (int i : indices) {
    char name[64];
    std::snprintf(name, sizeof name, "frame-%06d", i);
    const std::string pose_file = (fs::path(o.path) / (std::string(name) + ".pose.txt")).string();
    std::ifstream in(pose_file);
    Eigen::Matrix4d m;
    bool ok = static_cast<bool>(in);
    for (int r = 0; r < 4 && ok; ++r)
      for (int c = 0; c < 4 && ok; ++c) ok = static_cast<bool>(in >> m(r, c));
    SequencePose p;
    p.t_ns = static_cast<std::int64_t>(std::llround((i - first) * period_ns));
    if (ok) {
      p.position_m = m.block<3, 1>(0, 3);
      const Eigen::Matrix3d r = m.block<3, 3>(0, 0);
      ok = r.allFinite() && p.position_m.allFinite() &&
           (r * r.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-3;
      if (ok) p.orientation = Eigen::Quaterniond(r).normalized();
    }
    if (!ok) {
      s.warnings.push_back(warning(pose_file + ":1", "pose",
                                   "not a 4x4 rigid transform (16 finite numbers), frame skipped",
                                   ""));
      continue;
    }
    s.poses.push_back(p);
    SequenceFrame f;
    f.t_ns = p.t_ns;
    f.pose = p;
    f.camera = *camera;
    f.camera.width_px = f.camera.height_px = 0;  // from the image
    f.f32 = false;
    f.scale_m = 1e-3;  // millimetres
    const std::string png = (fs::path(o.path) / (std::string(name) + ".depth.png")).string();
    if (!load_depth_png(png, png, f, s.warnings, total, o.max_bytes)) continue;
    // 7-Scenes' invalid 65535 is perception's invalid too (messages.hpp): kept as recorded.
    s.frames.push_back(std::move(f));
  }
  if (s.poses.size() >= 2) set_velocities_by_differences(s.poses);
  for (SequenceFrame& f : s.frames)
    for (const SequencePose& p : s.poses)
      if (p.t_ns == f.t_ns) f.pose.velocity_mps = p.velocity_mps;
  std::vector<std::int64_t> ft;
  for (const SequenceFrame& f : s.frames) ft.push_back(f.t_ns);
  warn_gaps(ft, o.max_gap_s, o.path + ": depth frames", s.warnings);
  s.origin_s = 0.0;
  check_usable(s);
  return s;
}

RecordedSequence load_run_folder(const SequenceOptions& o) {
  RecordedSequence s;
  s.layout = SequenceLayout::kRunFolder;
  s.path = o.path;
  s.poses_are_camera = false;
  const std::string file = (fs::path(o.path) / "trajectory.csv").string();
  const Trajectory t = load_trajectory(file, TrajectoryFormat::kKestrel);
  if (t.samples.size() < 2) throw ConfigError(file + ": fewer than two samples");
  // The thrust columns (ax, ay, az) are not part of Trajectory: read them from the file.
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);  // header
  std::vector<Eigen::Vector3d> thrust;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) f.push_back(c);
    double a[3] = {0, 0, 9.81};
    if (f.size() >= 14) parse_doubles(f, 11, 3, a);
    thrust.emplace_back(a[0], a[1], a[2]);
  }
  const std::int64_t origin = t.samples.front().t_ns;
  s.origin_s = 1e-9 * static_cast<double>(origin);
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const TrajectorySample& x = t.samples[i];
    SequencePose p;
    p.t_ns = x.t_ns - origin;
    p.position_m = x.position_m;
    p.orientation = x.orientation;
    p.velocity_mps = x.velocity_mps;
    if (i < thrust.size() && thrust[i].allFinite()) p.thrust_accel_mps2 = thrust[i];
    s.poses.push_back(p);
  }
  if (!t.has_velocity) set_velocities_by_differences(s.poses);
  for (const std::string& n : t.notes) s.warnings.push_back("kestrel: " + file + ": " + n);
  std::vector<std::int64_t> pt;
  for (const SequencePose& p : s.poses) pt.push_back(p.t_ns);
  warn_gaps(pt, o.max_gap_s, file + ": states", s.warnings);
  check_usable(s);
  return s;
}

}  // namespace

std::int64_t RecordedSequence::end_ns() const {
  if (!frames.empty()) return frames.back().t_ns;
  return poses.empty() ? 0 : poses.back().t_ns;
}

const char* sequence_layout_name(SequenceLayout layout) {
  switch (layout) {
    case SequenceLayout::kAuto: return "auto";
    case SequenceLayout::kTum: return "tum";
    case SequenceLayout::kSevenScenes: return "7scenes";
    case SequenceLayout::kRunFolder: return "run";
    case SequenceLayout::kBag: return "bag";
  }
  return "unknown";
}

SequenceLayout sequence_layout_from_name(const std::string& name) {
  for (SequenceLayout l :
       {SequenceLayout::kAuto, SequenceLayout::kTum, SequenceLayout::kSevenScenes,
        SequenceLayout::kRunFolder, SequenceLayout::kBag})
    if (name == sequence_layout_name(l)) return l;
  throw ConfigError("layout: must be auto, tum, 7scenes, run or bag (got \"" + name + "\")");
}

SequenceLayout detect_sequence_layout(const std::string& path) {
  const fs::path p(path);
  if (!fs::exists(p)) throw ConfigError(path + ": no such file or folder");
  if (fs::is_regular_file(p)) {
    if (p.extension() == ".bag") return SequenceLayout::kBag;
    throw ConfigError(path +
                      ": a file that is not a .bag; a sequence is a folder (TUM RGB-D, "
                      "7-Scenes, a run folder) or a ROS bag");
  }
  if (fs::exists(p / "depth.txt") && fs::exists(p / "groundtruth.txt")) return SequenceLayout::kTum;
  if (fs::exists(p / "frame-000000.depth.png") || fs::exists(p / "frame-000000.pose.txt"))
    return SequenceLayout::kSevenScenes;
  if (fs::exists(p / "trajectory.csv") && fs::exists(p / "summary.json"))
    return SequenceLayout::kRunFolder;
  if (const std::string why = not_tum_reason(p); !why.empty()) throw ConfigError(why);
  throw ConfigError(path +
                    ": not a sequence: looked for depth.txt + groundtruth.txt (TUM RGB-D), "
                    "frame-000000.depth.png (7-Scenes), trajectory.csv + summary.json (a run "
                    "folder)");
}

void register_sequence_loader(SequenceLayout layout, SequenceLoader loader) {
  loaders()[layout] = loader;
}

RecordedSequence load_sequence(const SequenceOptions& options) {
  SequenceOptions o = options;
  if (o.layout == SequenceLayout::kAuto) o.layout = detect_sequence_layout(o.path);
  if (!fs::exists(o.path)) throw ConfigError(o.path + ": no such file or folder");
  if (o.camera && !(o.camera->fx_px > 0 && o.camera->fy_px > 0))
    throw ConfigError("intrinsics: fx, fy must be > 0 (got " + num(o.camera->fx_px) + ", " +
                      num(o.camera->fy_px) + ")");
  if (!(o.max_difference_s > 0))
    throw ConfigError("max_difference_s: must be > 0 (got " + num(o.max_difference_s) + ")");
  switch (o.layout) {
    case SequenceLayout::kTum: return load_tum(o);
    case SequenceLayout::kSevenScenes: return load_7scenes(o);
    case SequenceLayout::kRunFolder: return load_run_folder(o);
    case SequenceLayout::kBag: {
      const auto it = loaders().find(SequenceLayout::kBag);
      if (it == loaders().end())
        throw ConfigError(o.path + ": ROS bags need Kestrel built with ROS 1 (docs/ros.md)");
      return it->second(o);
    }
    case SequenceLayout::kAuto: break;
  }
  throw ConfigError(o.path + ": unknown layout");
}

std::vector<std::pair<std::size_t, std::size_t>> associate_by_time(const std::vector<double>& a,
                                                                   const std::vector<double>& b,
                                                                   double max_difference) {
  struct Candidate {
    double diff;
    std::size_t i, j;
  };
  std::vector<Candidate> c;
  for (std::size_t i = 0; i < a.size(); ++i) {
    auto lo = std::lower_bound(b.begin(), b.end(), a[i] - max_difference);
    for (auto it = lo; it != b.end() && *it < a[i] + max_difference; ++it) {
      const double d = std::abs(a[i] - *it);
      if (d < max_difference) c.push_back({d, i, static_cast<std::size_t>(it - b.begin())});
    }
  }
  // associate.py sorts (diff, a, b) tuples: ties by a, then b.
  std::sort(c.begin(), c.end(), [](const Candidate& x, const Candidate& y) {
    if (x.diff != y.diff) return x.diff < y.diff;
    if (x.i != y.i) return x.i < y.i;
    return x.j < y.j;
  });
  std::vector<bool> used_a(a.size()), used_b(b.size());
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (const Candidate& k : c) {
    if (used_a[k.i] || used_b[k.j]) continue;
    used_a[k.i] = used_b[k.j] = true;
    out.emplace_back(k.i, k.j);
  }
  std::sort(out.begin(), out.end());
  return out;
}

void set_velocities_by_differences(std::vector<SequencePose>& poses) {
  if (poses.size() < 2) return;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const SequencePose& a = poses[i == 0 ? 0 : i - 1];
    const SequencePose& b = poses[std::min(i + 1, poses.size() - 1)];
    const double dt = 1e-9 * static_cast<double>(b.t_ns - a.t_ns);
    poses[i].velocity_mps = (b.position_m - a.position_m) / std::max(dt, 1e-6);
  }
}

void warn_gaps(const std::vector<std::int64_t>& t_ns, double max_gap_s, const std::string& what,
               std::vector<std::string>& warnings) {
  for (std::size_t i = 1; i < t_ns.size(); ++i) {
    const double gap = 1e-9 * static_cast<double>(t_ns[i] - t_ns[i - 1]);
    if (gap > max_gap_s)
      warnings.push_back("kestrel: " + what + ": gap: " + num(gap) +
                         " s from t = " + num(1e-9 * static_cast<double>(t_ns[i - 1])) +
                         " s, longer than max_gap_s " + num(max_gap_s) +
                         " s (the planner brakes on stale inputs there)");
  }
}

std::string read_png_u16(const std::string& path, int& width, int& height,
                         std::vector<std::uint8_t>& bytes) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return "cannot open";
  unsigned char sig[8];
  if (std::fread(sig, 1, 8, f) != 8 || png_sig_cmp(sig, 0, 8) != 0) {
    std::fclose(f);
    return "not a PNG file";
  }
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (png == nullptr || info == nullptr) {
    png_destroy_read_struct(&png, &info, nullptr);
    std::fclose(f);
    return "out of memory";
  }
  std::string error;
  std::vector<png_bytep> rows;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    std::fclose(f);
    return "corrupt or truncated PNG";
  }
  png_init_io(png, f);
  png_set_sig_bytes(png, 8);
  png_read_info(png, info);
  const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
  const int depth = png_get_bit_depth(png, info), type = png_get_color_type(png, info);
  if (depth != 16 || type != PNG_COLOR_TYPE_GRAY) {
    error = "not a 16-bit single-channel depth PNG (bit depth " + std::to_string(depth) +
            ", colour type " + std::to_string(type) + ")";
  } else if (w == 0 || h == 0 || w > 16384 || h > 16384) {
    error = "image size out of range";
  } else {
    png_set_swap(png);  // PNG stores 16-bit samples big-endian
    png_set_interlace_handling(png);
    png_read_update_info(png, info);
    bytes.assign(static_cast<std::size_t>(w) * h * 2, 0);
    rows.resize(h);
    for (png_uint_32 y = 0; y < h; ++y)
      rows[y] = bytes.data() + static_cast<std::size_t>(y) * w * 2;
    png_read_image(png, rows.data());
    png_read_end(png, nullptr);
    width = static_cast<int>(w);
    height = static_cast<int>(h);
  }
  png_destroy_read_struct(&png, &info, nullptr);
  std::fclose(f);
  return error;
}

}  // namespace kestrel::models
