#pragma once
// The real depth sequences in KESTREL_DATA_DIR (../shared/data; each has a README), as the
// real-data tests and the perception benchmark read them at run time: TUM fr1_rpy (camera
// pose = the groundtruth.txt line nearest in time), TUM fr3_cabinet, 7-Scenes; their
// intrinsics and scales. Loaders return an empty dataset when the files are absent.
#include <opencv2/imgcodecs.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "perception_synthetic.hpp"
#include "plugins/messages/messages.hpp"
#include "plugins/perception/depth_processor.hpp"

namespace kestrel::perception::real_data {

namespace fs = std::filesystem;
using Eigen::Vector3d;

struct RealFrame {
  std::string path;
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
};

struct Dataset {
  std::string name;
  double scale_m = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::vector<RealFrame> frames;
};

inline Eigen::Isometry3d tum_pose(double tx, double ty, double tz, double qx, double qy, double qz,
                                  double qw) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
  t.translation() = Vector3d(tx, ty, tz);
  return t;
}

// TUM fr1_rpy: depth.txt lists the frames; the pose is the groundtruth.txt line nearest in time.
inline Dataset load_fr1_rpy(const fs::path& dir) {
  Dataset d{"tum_fr1_rpy", 1.0 / 5000.0, 517.3, 516.5, 318.6, 255.3, {}};
  std::vector<std::pair<double, Eigen::Isometry3d>> truth;
  std::ifstream gt(dir / "groundtruth.txt");
  for (std::string line; std::getline(gt, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    double t, tx, ty, tz, qx, qy, qz, qw;
    if (s >> t >> tx >> ty >> tz >> qx >> qy >> qz >> qw)
      truth.emplace_back(t, tum_pose(tx, ty, tz, qx, qy, qz, qw));
  }
  std::ifstream list(dir / "depth.txt");
  for (std::string line; std::getline(list, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    double t;
    std::string file;
    if (!(s >> t >> file) || truth.empty()) continue;
    const auto nearest =
        std::min_element(truth.begin(), truth.end(), [t](const auto& a, const auto& b) {
          return std::abs(a.first - t) < std::abs(b.first - t);
        });
    d.frames.push_back({(dir / file).string(), nearest->second});
  }
  return d;
}

// TUM fr3_cabinet keyframes: line i of truth_cam_poses.txt is the pose of depth_imgs/iiii.
inline Dataset load_fr3_cabinet(const fs::path& dir) {
  Dataset d{"tum_fr3_cabinet", 1.0 / 5000.0, 535.4, 539.2, 320.1, 247.6, {}};
  std::ifstream poses(dir / "truth_cam_poses.txt");
  int i = 0;
  for (std::string line; std::getline(poses, line); ++i) {
    std::istringstream s(line);
    double t, tx, ty, tz, qx, qy, qz, qw;
    if (!(s >> t >> tx >> ty >> tz >> qx >> qy >> qz >> qw)) continue;
    char name[64];
    std::snprintf(name, sizeof name, "depth_imgs/%04d_depth_raw.png", i);
    d.frames.push_back({(dir / name).string(), tum_pose(tx, ty, tz, qx, qy, qz, qw)});
  }
  return d;
}

// 7-Scenes: frame-NNNNNN.depth.png (mm) + frame-NNNNNN.pose.txt (4x4 camera-to-world).
inline Dataset load_7scenes(const fs::path& dir) {
  Dataset d{"7scenes", 0.001, 585, 585, 320, 240, {}};
  for (int i = 0; i < 1000; ++i) {
    char stem[64];
    std::snprintf(stem, sizeof stem, "frame-%06d", i);
    const fs::path png = dir / (std::string(stem) + ".depth.png");
    std::ifstream pose(dir / (std::string(stem) + ".pose.txt"));
    if (!fs::exists(png) || !pose) break;
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) pose >> m(r, c);
    RealFrame f{png.string(), Eigen::Isometry3d::Identity()};
    f.world_from_camera.linear() = m.topLeftCorner<3, 3>();
    f.world_from_camera.translation() = m.topRightCorner<3, 1>();
    d.frames.push_back(f);
  }
  return d;
}

inline std::vector<Dataset> load_all() {
  const fs::path root(KESTREL_DATA_DIR);
  std::vector<Dataset> all;
  if (fs::exists(root / "tum_fr1_rpy_48" / "depth.txt"))
    all.push_back(load_fr1_rpy(root / "tum_fr1_rpy_48"));
  if (fs::exists(root / "tum_fr3_cabinet_kf58" / "truth_cam_poses.txt"))
    all.push_back(load_fr3_cabinet(root / "tum_fr3_cabinet_kf58"));
  if (fs::exists(root / "7scenes_tsdf_fusion_40"))
    all.push_back(load_7scenes(root / "7scenes_tsdf_fusion_40"));
  return all;
}

// The dataset's camera as its frames carry it (every image is 640 x 480), mounted looking
// along body +x.
inline msg::CameraIntrinsics camera_of(const Dataset& d) {
  return {640, 480, d.fx, d.fy, d.cx, d.cy};
}
inline const msg::CameraMount kMount = synthetic::forward_mount();

inline PerceptionConfig config_for(const Dataset&) {
  PerceptionConfig c = PerceptionConfig::from_params(PerceptionConfig::default_params());
  c.depth_min_m = 0.3;  // Kinect v1 range
  c.depth_max_m = 10.0;
  return c;
}

inline msg::DepthImage read_png(const std::string& path, double scale_m) {
  const cv::Mat png = cv::imread(path, cv::IMREAD_UNCHANGED);
  msg::DepthImage image;
  if (png.empty() || png.type() != CV_16UC1) return image;
  image.width = png.cols;
  image.height = png.rows;
  image.encoding = msg::DepthEncoding::kU16;
  image.scale_m = scale_m;
  image.bytes.resize(static_cast<std::size_t>(png.cols * png.rows) * 2);
  for (int v = 0; v < png.rows; ++v)
    std::memcpy(image.bytes.data() + static_cast<std::size_t>(v * png.cols) * 2,
                png.ptr<std::uint16_t>(v), static_cast<std::size_t>(png.cols) * 2);
  return image;
}

// The body pose for a camera pose under kMount (the camera looks along body x).
inline void body_pose(const Eigen::Isometry3d& world_from_camera, Vector3d* position,
                      Eigen::Quaterniond* orientation) {
  const Eigen::Isometry3d world_from_body = world_from_camera * body_from_camera(kMount).inverse();
  *position = world_from_body.translation();
  *orientation = Eigen::Quaterniond(world_from_body.linear());
}

}  // namespace kestrel::perception::real_data
