// kestrel_tum_to_bag: writes a recorded RGB-D sequence as a ROS bag, through librosbag_storage,
// the way a vehicle would record it: sensor_msgs/Image (depth) + sensor_msgs/CameraInfo on the
// camera topics, nav_msgs/Odometry (the ground-truth body pose, MAVROS-style) on the odometry
// topic. The loopback tests play the bag with the real `rosbag play`.
//
//   kestrel_tum_to_bag --tum DIR     --out FILE.bag [--encoding 16UC1|32FC1]
//   kestrel_tum_to_bag --7scenes DIR --out FILE.bag [--encoding 16UC1|32FC1]
//
// TUM RGB-D (rgbd_assoc_subset.txt, depth/*.png at 1/5000 m, groundtruth.txt at 100 Hz;
// Freiburg1 intrinsics) or 7-Scenes (frame-*.depth.png in mm, frame-*.pose.txt 4x4
// camera-to-world, 30 Hz, fx = fy = 585, cx = 320, cy = 240). Both give the pose of the
// camera's optical frame; the body pose written is that pose with the camera mount undone
// (the default mount: the optical axis along body x), so perception's default mount puts the
// camera back where the dataset had it. Depth: 16UC1 millimetres or 32FC1 metres (REP-118;
// invalid pixels 0, and NaN in 32FC1 for the 7-Scenes 65535 code).
#include <geometry_msgs/Quaternion.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Pose {
  double t_s = 0.0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  // camera (optical) -> world
};

struct DepthFile {
  double t_s = 0.0;
  std::string path;
};

struct Sequence {
  std::vector<DepthFile> depth;
  std::vector<Pose> poses;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double units_per_m = 1000.0;  // PNG value per metre
};

[[noreturn]] void die(const std::string& what) {
  std::fprintf(stderr, "kestrel_tum_to_bag: %s\n", what.c_str());
  std::exit(2);
}

Sequence read_tum(const std::string& dir) {
  Sequence s;
  s.fx = 517.3, s.fy = 516.5, s.cx = 318.6, s.cy = 255.3;  // Freiburg1 (TUM docs)
  s.units_per_m = 5000.0;
  std::ifstream assoc(dir + "/rgbd_assoc_subset.txt");
  if (!assoc) die(dir + "/rgbd_assoc_subset.txt: cannot open");
  std::string line;
  while (std::getline(assoc, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string t_rgb, rgb, t_depth, depth;
    if (!(in >> t_rgb >> rgb >> t_depth >> depth)) die("rgbd_assoc_subset.txt: bad line: " + line);
    s.depth.push_back({std::stod(t_depth), dir + "/" + depth});
  }
  std::ifstream gt(dir + "/groundtruth.txt");
  if (!gt) die(dir + "/groundtruth.txt: cannot open");
  while (std::getline(gt, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    Pose p;
    double qx, qy, qz, qw;
    if (!(in >> p.t_s >> p.p.x() >> p.p.y() >> p.p.z() >> qx >> qy >> qz >> qw))
      die("groundtruth.txt: bad line: " + line);
    p.q = Eigen::Quaterniond(qw, qx, qy, qz).normalized();
    s.poses.push_back(p);
  }
  return s;
}

Sequence read_7scenes(const std::string& dir) {
  Sequence s;
  s.fx = s.fy = 585.0, s.cx = 320.0, s.cy = 240.0;  // camera-intrinsics.txt
  s.units_per_m = 1000.0;
  constexpr double kStart_s = 1.0, kRate_hz = 30.0;  // no timestamps: frame index / 30 Hz
  for (int i = 0;; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "/frame-%06d", i);
    std::ifstream pose_file(dir + name + ".pose.txt");
    if (!pose_file) break;
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        if (!(pose_file >> m(r, c))) die(dir + name + ".pose.txt: expected a 4x4 matrix");
    Pose p;
    p.t_s = kStart_s + i / kRate_hz;
    p.p = m.block<3, 1>(0, 3);
    p.q = Eigen::Quaterniond(Eigen::Matrix3d(m.block<3, 3>(0, 0))).normalized();
    s.poses.push_back(p);
    s.depth.push_back({p.t_s, dir + name + ".depth.png"});
  }
  if (s.depth.empty()) die(dir + ": no frame-000000.pose.txt");
  return s;
}

ros::Time ros_time(double t_s) {
  ros::Time t;
  t.fromSec(t_s);
  return t;
}

geometry_msgs::Quaternion to_msg(const Eigen::Quaterniond& q) {
  geometry_msgs::Quaternion m;
  m.w = q.w(), m.x = q.x(), m.y = q.y(), m.z = q.z();
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  std::string tum, seven, out, encoding = "16UC1";
  std::string depth_topic = "/camera/depth/image_rect_raw";
  std::string info_topic = "/camera/depth/camera_info";
  std::string odom_topic = "/mavros/local_position/odom";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) die(a + ": needs a value");
      return argv[++i];
    };
    if (a == "--tum")
      tum = value();
    else if (a == "--7scenes")
      seven = value();
    else if (a == "--out")
      out = value();
    else if (a == "--encoding")
      encoding = value();
    else
      die("unknown option " + a + " (see the file comment)");
  }
  if (out.empty() || tum.empty() == seven.empty())
    die("usage: --tum DIR | --7scenes DIR, --out FILE.bag [--encoding 16UC1|32FC1]");
  if (encoding != "16UC1" && encoding != "32FC1")
    die("--encoding: must be 16UC1 or 32FC1 (got " + encoding + ")");
  const Sequence seq = tum.empty() ? read_7scenes(seven) : read_tum(tum);

  // body <- camera: the optical axis (camera z) along body x, camera x = -body y, camera y =
  // -body z (plugins/perception/perception.yaml's default mount).
  Eigen::Matrix3d r_body_camera;
  r_body_camera << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const Eigen::Quaterniond q_camera_body(r_body_camera.transpose());

  const double t_begin = seq.depth.front().t_s - 0.2, t_end = seq.depth.back().t_s + 0.05;
  std::vector<Pose> poses;
  for (const Pose& p : seq.poses)
    if (p.t_s >= t_begin && p.t_s <= t_end) poses.push_back(p);
  if (poses.size() < 2) die("fewer than two poses over the depth frames");

  rosbag::Bag bag;
  bag.open(out, rosbag::bagmode::Write);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Pose& p = poses[i];
    const Pose& a = poses[i == 0 ? 0 : i - 1];
    const Pose& b = poses[std::min(i + 1, poses.size() - 1)];
    const Eigen::Vector3d v_world = (b.p - a.p) / std::max(b.t_s - a.t_s, 1e-6);
    const Eigen::Quaterniond q_body = (p.q * q_camera_body).normalized();
    nav_msgs::Odometry o;
    o.header.seq = static_cast<std::uint32_t>(i);
    o.header.stamp = ros_time(p.t_s);
    o.header.frame_id = "map";
    o.child_frame_id = "base_link";
    o.pose.pose.position.x = p.p.x(), o.pose.pose.position.y = p.p.y();
    o.pose.pose.position.z = p.p.z();
    o.pose.pose.orientation = to_msg(q_body);
    const Eigen::Vector3d v_body = q_body.conjugate() * v_world;  // REP-105: child frame
    o.twist.twist.linear.x = v_body.x(), o.twist.twist.linear.y = v_body.y();
    o.twist.twist.linear.z = v_body.z();
    bag.write(odom_topic, o.header.stamp, o);
  }

  const bool f32 = encoding == "32FC1";
  for (std::size_t i = 0; i < seq.depth.size(); ++i) {
    const cv::Mat png = cv::imread(seq.depth[i].path, cv::IMREAD_UNCHANGED);
    if (png.empty() || png.type() != CV_16UC1) die(seq.depth[i].path + ": not a 16-bit depth PNG");
    sensor_msgs::Image image;
    image.header.seq = static_cast<std::uint32_t>(i);
    image.header.stamp = ros_time(seq.depth[i].t_s);
    image.header.frame_id = "camera_depth_optical_frame";
    image.width = static_cast<std::uint32_t>(png.cols);
    image.height = static_cast<std::uint32_t>(png.rows);
    image.encoding = encoding;
    image.is_bigendian = 0;
    image.step = image.width * (f32 ? 4 : 2);
    image.data.resize(static_cast<std::size_t>(image.step) * image.height);
    for (int y = 0; y < png.rows; ++y)
      for (int x = 0; x < png.cols; ++x) {
        const std::uint16_t raw = png.at<std::uint16_t>(y, x);
        const std::size_t k = static_cast<std::size_t>(y) * png.cols + x;
        const bool invalid = raw == 0 || raw == 65535;
        const double metres = raw / seq.units_per_m;
        if (f32) {
          const float m = raw == 65535 ? std::numeric_limits<float>::quiet_NaN()
                                       : static_cast<float>(invalid ? 0.0 : metres);
          std::memcpy(&image.data[4 * k], &m, 4);
        } else {
          const std::uint16_t mm =
              invalid ? 0 : static_cast<std::uint16_t>(std::min(65534.0, std::round(metres * 1e3)));
          std::memcpy(&image.data[2 * k], &mm, 2);
        }
      }
    sensor_msgs::CameraInfo info;
    info.header = image.header;
    info.width = image.width;
    info.height = image.height;
    info.distortion_model = "plumb_bob";
    info.D = {0, 0, 0, 0, 0};
    info.K = {seq.fx, 0, seq.cx, 0, seq.fy, seq.cy, 0, 0, 1};
    info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    info.P = {seq.fx, 0, seq.cx, 0, 0, seq.fy, seq.cy, 0, 0, 0, 1, 0};
    bag.write(info_topic, info.header.stamp, info);
    bag.write(depth_topic, image.header.stamp, image);
  }
  bag.close();
  std::printf("kestrel_tum_to_bag: %s: %zu depth frames, %zu odometry messages (%.2f s)\n",
              out.c_str(), seq.depth.size(), poses.size(), t_end - t_begin);
  return 0;
}
