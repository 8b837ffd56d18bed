// The ROS bag loader of models/sequence (`kestrel replay FLIGHT.bag --depth T --pose T`,
// docs/ros.md "Bags"), read through librosbag_storage. Registered at start-up, so the
// `sequence` player plays bags without including anything of ROS.
//
//   depth   sensor_msgs/Image on depth_topic: 16UC1 / mono16 millimetres or 32FC1 metres
//           (REP-118), little-endian, rows of `step` bytes; header.stamp is the capture time
//   camera  sensor_msgs/CameraInfo on camera_info_topic: K of the newest one stamped at or
//           before the image (else the first one), its size equal to the image's
//   pose    geometry_msgs/PoseStamped, nav_msgs/Odometry or geometry_msgs/TransformStamped on
//           pose_topic (models/rosbag_trajectory, the reader `kestrel verify` uses): the body
//           pose; a depth frame takes the pose associated with it by the TUM rule
//           (models::associate_by_time, max_difference_s)
// Times: nanoseconds from the first depth image's stamp. An image of another encoding or
// size, without a CameraInfo or a pose, is skipped with a warning naming the bag, the topic
// and the message index; no usable image at all is a ConfigError.
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <cstring>
#include <set>

#include "executive/base/error.hpp"
#include "models/rosbag_trajectory/rosbag_trajectory.hpp"
#include "models/sequence/sequence.hpp"

namespace kestrel::ros {
namespace {

std::int64_t to_ns(const ::ros::Time& t) {
  return static_cast<std::int64_t>(t.sec) * 1'000'000'000LL + static_cast<std::int64_t>(t.nsec);
}

struct Info {
  std::int64_t t_ns;
  models::SequenceCamera camera;
};

std::string topics_of(rosbag::Bag& bag) {
  rosbag::View all(bag);
  std::set<std::string> topics;
  for (const rosbag::ConnectionInfo* c : all.getConnections())
    topics.insert(c->topic + " (" + c->datatype + ")");
  std::string list;
  for (const std::string& s : topics) list += (list.empty() ? "" : ", ") + s;
  return list.empty() ? std::string("nothing") : list;
}

models::RecordedSequence load_bag_sequence(const models::SequenceOptions& o) {
  models::RecordedSequence s;
  s.layout = models::SequenceLayout::kBag;
  s.path = o.path;
  s.poses_are_camera = false;  // a vehicle's pose topic: the body
  const models::Trajectory track = models::load_rosbag_trajectory(o.path, o.pose_topic);
  std::vector<Info> infos;
  struct Image {
    std::int64_t t_ns;
    std::size_t index;
    sensor_msgs::Image::ConstPtr msg;
  };
  std::vector<Image> images;
  try {
    rosbag::Bag bag(o.path, rosbag::bagmode::Read);
    rosbag::View depth_view(bag, rosbag::TopicQuery(o.depth_topic));
    if (depth_view.size() == 0)
      throw ConfigError(o.path + ": no messages on the depth topic '" + o.depth_topic +
                        "' (the bag has: " + topics_of(bag) + ")");
    std::size_t index = 0;
    for (const rosbag::MessageInstance& m : depth_view) {
      const auto image = m.instantiate<sensor_msgs::Image>();
      if (!image)
        throw ConfigError(o.path + ": topic '" + o.depth_topic + "' is " + m.getDataType() +
                          ", not sensor_msgs/Image");
      images.push_back({to_ns(image->header.stamp), index++, image});
    }
    rosbag::View info_view(bag, rosbag::TopicQuery(o.camera_info_topic));
    for (const rosbag::MessageInstance& m : info_view) {
      const auto c = m.instantiate<sensor_msgs::CameraInfo>();
      if (!c)
        throw ConfigError(o.path + ": topic '" + o.camera_info_topic + "' is " + m.getDataType() +
                          ", not sensor_msgs/CameraInfo");
      Info i;
      i.t_ns = to_ns(c->header.stamp);
      i.camera.width_px = static_cast<int>(c->width);
      i.camera.height_px = static_cast<int>(c->height);
      i.camera.fx_px = c->K[0], i.camera.cx_px = c->K[2];
      i.camera.fy_px = c->K[4], i.camera.cy_px = c->K[5];
      infos.push_back(i);
    }
    if (infos.empty() && !o.camera)
      throw ConfigError(
          o.path + ": no sensor_msgs/CameraInfo on '" + o.camera_info_topic +
          "' (give --camera-info TOPIC or --intrinsics; the bag has: " + topics_of(bag) + ")");
  } catch (const rosbag::BagException& e) {
    throw ConfigError(o.path + ": not a readable ROS bag (" + e.what() + ")");
  }

  auto at = [&](std::size_t index) {
    return o.path + ": topic '" + o.depth_topic + "' message " + std::to_string(index);
  };
  auto warn = [&](std::size_t index, const std::string& what) {
    s.warnings.push_back("kestrel: " + at(index) + ": " + what + ", frame skipped");
  };
  // Stamps must increase, as in any other sequence.
  std::vector<Image> sorted;
  for (const Image& i : images) {
    if (!sorted.empty() && i.t_ns <= sorted.back().t_ns) {
      warn(i.index, "header.stamp: not after the previous image's");
      continue;
    }
    sorted.push_back(i);
  }
  if (sorted.empty()) throw ConfigError(o.path + ": no usable depth image");
  const std::int64_t origin = sorted.front().t_ns;
  s.origin_s = 1e-9 * static_cast<double>(origin);
  for (const models::TrajectorySample& x : track.samples) {
    models::SequencePose p;
    p.t_ns = x.t_ns - origin;
    p.position_m = x.position_m;
    p.orientation = x.orientation;
    p.velocity_mps = x.velocity_mps;
    s.poses.push_back(p);
  }
  if (!track.has_velocity) models::set_velocities_by_differences(s.poses);

  std::vector<double> image_s, pose_s;
  for (const Image& i : sorted) image_s.push_back(1e-9 * static_cast<double>(i.t_ns));
  for (const models::TrajectorySample& x : track.samples)
    pose_s.push_back(1e-9 * static_cast<double>(x.t_ns));
  std::vector<std::size_t> pose_of(sorted.size(), SIZE_MAX);
  for (const auto& [i, p] : models::associate_by_time(image_s, pose_s, o.max_difference_s))
    pose_of[i] = p;

  double total = 0;
  for (std::size_t k = 0; k < sorted.size(); ++k) {
    const Image& img = sorted[k];
    const sensor_msgs::Image& m = *img.msg;
    models::SequenceFrame f;
    f.t_ns = img.t_ns - origin;
    if (pose_of[k] == SIZE_MAX) {
      warn(img.index, "no pose on '" + o.pose_topic + "' within max_difference_s");
      continue;
    }
    f.pose = s.poses[pose_of[k]];
    if (o.camera) {
      f.camera = *o.camera;
    } else {
      const Info* info = &infos.front();
      for (const Info& i : infos)
        if (i.t_ns <= img.t_ns) info = &i;
      f.camera = info->camera;
    }
    const bool u16 = m.encoding == "16UC1" || m.encoding == "mono16";
    const bool f32 = m.encoding == "32FC1";
    if (!u16 && !f32) {
      warn(img.index, "encoding: not 16UC1, mono16 or 32FC1 (got " + m.encoding + ")");
      continue;
    }
    if (m.is_bigendian) {
      warn(img.index, "is_bigendian: big-endian images are not read");
      continue;
    }
    const std::size_t px = u16 ? 2 : 4;
    if (m.width == 0 || m.height == 0 || m.step < m.width * px ||
        m.data.size() < static_cast<std::size_t>(m.step) * m.height) {
      warn(img.index, "data: shorter than height x step");
      continue;
    }
    if (!o.camera && (static_cast<int>(m.width) != f.camera.width_px ||
                      static_cast<int>(m.height) != f.camera.height_px)) {
      warn(img.index, "size " + std::to_string(m.width) + "x" + std::to_string(m.height) +
                          " differs from its CameraInfo's");
      continue;
    }
    f.camera.width_px = static_cast<int>(m.width);
    f.camera.height_px = static_cast<int>(m.height);
    if (!(f.camera.fx_px > 0 && f.camera.fy_px > 0)) {
      warn(img.index, "CameraInfo K: fx, fy must be > 0");
      continue;
    }
    f.f32 = f32;
    f.scale_m = u16 ? 1e-3 : 1.0;
    f.bytes.resize(static_cast<std::size_t>(m.width) * m.height * px);
    for (std::uint32_t y = 0; y < m.height; ++y)
      std::memcpy(f.bytes.data() + static_cast<std::size_t>(y) * m.width * px,
                  m.data.data() + static_cast<std::size_t>(y) * m.step, m.width * px);
    total += static_cast<double>(f.bytes.size());
    if (total > o.max_bytes)
      throw ConfigError(at(img.index) +
                        ": the depth images exceed the memory limit "
                        "(max_sequence_mb); replay a shorter bag");
    f.source = at(img.index);
    s.frames.push_back(std::move(f));
  }
  std::vector<std::int64_t> ft;
  for (const models::SequenceFrame& f : s.frames) ft.push_back(f.t_ns);
  models::warn_gaps(ft, o.max_gap_s, o.path + ": depth frames", s.warnings);
  if (s.frames.empty())
    throw ConfigError(o.path + ": no usable depth image (" + std::to_string(s.warnings.size()) +
                      " skipped" + (s.warnings.empty() ? "" : ", first: " + s.warnings.front()) +
                      ")");
  return s;
}

const bool registered = [] {
  models::register_sequence_loader(models::SequenceLayout::kBag, &load_bag_sequence);
  return true;
}();

}  // namespace
}  // namespace kestrel::ros
