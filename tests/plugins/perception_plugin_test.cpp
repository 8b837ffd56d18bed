// The `perception` plugin alone, its ports fed by hand: a depth frame in gives an obstacle
// snapshot out; bad frames give blind snapshots and a warning; each frame is used once;
// parameters (keyframes_enabled, shared speed_mps) take effect; snapshots stay valid while
// held, and the pool is sized so an MPC holding one and a channel holding two never starve.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "executive/testing.hpp"
#include "models/obstacle_map/obstacle_map.hpp"
#include "perception_synthetic.hpp"
#include "plugins/messages/messages.hpp"

namespace kestrel::perception {
namespace {

using Eigen::Vector3d;

class RecordingDiagnostics final : public Diagnostics {
 public:
  void warn(std::string_view topic, std::string_view message) override {
    topics.emplace_back(topic);
    messages.emplace_back(message);
  }
  std::vector<std::string> topics, messages;
};

struct Harness {
  explicit Harness(const std::string& params_yaml = "{}", const std::string& shared_yaml = "{}")
      : ctx("perception", Params::from_text(params_yaml, "schedule.yaml", "perception"), 33'333'333,
            "", Params::from_text(shared_yaml, "schedule.yaml")),
        images(4, [](msg::DepthImage& image) { image.bytes.reserve(640 * 480 * 4); }) {
    plugin = PluginRegistry::instance().create("perception");
    plugin->configure(ctx);
    ctx.find_input<msg::DepthFrame>("depth")->bind(&depth);
  }
  // Publishes a frame of `depth_m` (f32) captured at `t_ns` by a level body at `position`
  // with `camera` (the paper's unless given), mounted looking forward.
  void push(const std::vector<float>& depth_m, Nanoseconds t_ns,
            const Vector3d& position = Vector3d::Zero(), int width = 640, int height = 480,
            const msg::CameraIntrinsics& camera = synthetic::paper_camera()) {
    msg::DepthFrame older;  // the plugin reads latest(): drop the hand feed's backlog
    while (depth.pop(older)) {}
    auto slot = images.acquire();
    ASSERT_TRUE(slot);
    *slot.value = synthetic::to_f32_image(depth_m, width, height);
    msg::DepthFrame frame;
    frame.capture_ns = t_ns;
    frame.position_m = position;
    frame.intrinsics = camera;
    frame.mount = synthetic::forward_mount();
    frame.image = slot.handle;
    depth.push(frame);
  }
  std::vector<msg::ObstacleSnapshot> step(Nanoseconds t_ns) {
    auto* out = ctx.find_output<msg::ObstacleSnapshot>("obstacles");
    out->clear_staged();
    StepContext step = testing::step_at(t_ns);
    step.diagnostics = &diagnostics;
    plugin->step(step);
    return out->staged();
  }
  PluginContext ctx;
  Pool<msg::DepthImage> images;
  testing::Feed<msg::DepthFrame> depth;
  RecordingDiagnostics diagnostics;
  std::unique_ptr<Plugin> plugin;
};

// A wall at x = distance_m and a pole halfway, 0.3 m left, radius 0.1.
synthetic::Scene wall_scene(double distance_m) {
  synthetic::Scene scene;
  scene.planes.push_back({Vector3d::UnitX(), distance_m});
  scene.poles.push_back({distance_m / 2, 0.3, 0.1});
  return scene;
}

std::vector<float> wall_depth(double distance_m,
                              const msg::CameraIntrinsics& camera = synthetic::paper_camera()) {
  return synthetic::render(wall_scene(distance_m), camera,
                           synthetic::camera_at(synthetic::forward_mount(), Vector3d::Zero()));
}

// The report's value of `key` ("" when absent).
std::string report_value(const Plugin& plugin, const std::string& key) {
  Report report;
  plugin.report(report);
  for (const auto& [k, value] : report.fields())
    if (k == key) return value;
  return "";
}

TEST(PerceptionPlugin, DepthFrameInObstacleSnapshotOut) {
  Harness h;
  EXPECT_TRUE(h.step(0).empty());  // nothing to process yet
  h.push(wall_depth(6.0), 100);
  auto out = h.step(3'000'000);
  ASSERT_EQ(out.size(), 1u);
  ASSERT_TRUE(out[0].map);
  EXPECT_EQ(out[0].capture_ns, 100);
  const models::ObstacleMap& map = *out[0].map;
  EXPECT_FALSE(map.blind());
  EXPECT_EQ(map.current_frame().cloud.size(), 64u * 48u);
  EXPECT_GT(map.edge_point_count(), 0u);
  EXPECT_EQ(map.keyframe_count(), 1u);
  // The pole at 3 m, 0.3 m left, radius 0.1: the nearest obstacle to a point just before it.
  EXPECT_NEAR(map.nearest_distance(Vector3d(2.0, 0.3, 0.0)), 0.9, 0.02);
  EXPECT_TRUE(h.diagnostics.topics.empty());
  // The same frame is not processed twice.
  EXPECT_TRUE(h.step(36'000'000).empty());
}

TEST(PerceptionPlugin, BadFramesGiveBlindSnapshotsAndAWarning) {
  Harness h;
  // A 320 x 240 image in a frame whose intrinsics say 640 x 480.
  h.push(std::vector<float>(320 * 240, 5.0f), 1, Vector3d::Zero(), 320, 240);
  auto out = h.step(0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(out[0].map->blind());
  EXPECT_TRUE(std::isinf(out[0].map->nearest_distance(Vector3d::Zero())));
  ASSERT_EQ(h.diagnostics.topics.size(), 1u);
  EXPECT_EQ(h.diagnostics.topics[0], "perception.bad_frame");
  EXPECT_NE(h.diagnostics.messages[0].find("size"), std::string::npos);

  h.push(wall_depth(6.0), 2, Vector3d(NAN, 0, 0));  // NaN pose
  out = h.step(33'333'333);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(out[0].map->blind());
  EXPECT_NE(h.diagnostics.messages.back().find("pose"), std::string::npos);

  h.push(std::vector<float>(640 * 480, 0.0f), 3);  // all invalid: blind, no warning needed
  out = h.step(66'666'666);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(out[0].map->blind());

  msg::DepthFrame no_image;  // a frame without an image handle
  no_image.capture_ns = 4;
  h.depth.push(no_image);
  out = h.step(100'000'000);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(out[0].map->blind());

  msg::CameraIntrinsics no_focal = synthetic::paper_camera();
  no_focal.fx_px = std::nan("");
  h.push(wall_depth(6.0), 5, Vector3d::Zero(), 640, 480, no_focal);  // bad intrinsics
  out = h.step(133'333'333);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(out[0].map->blind());
  EXPECT_NE(h.diagnostics.messages.back().find("intrinsics"), std::string::npos);

  h.push(wall_depth(6.0), 6);  // and a good frame afterwards is fine
  out = h.step(166'666'666);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_FALSE(out[0].map->blind());

  // Each skipped frame counted by its reason (the image-less frame names no camera).
  EXPECT_EQ(report_value(*h.plugin, "perception.frames"), "6");
  EXPECT_EQ(report_value(*h.plugin, "perception.bad_frames"), "4");
  EXPECT_EQ(report_value(*h.plugin, "perception.bad_frames.wrong_size"), "1");
  EXPECT_EQ(report_value(*h.plugin, "perception.bad_frames.bad_pose"), "1");
  EXPECT_EQ(report_value(*h.plugin, "perception.bad_frames.no_image"), "1");
  EXPECT_EQ(report_value(*h.plugin, "perception.bad_frames.bad_intrinsics"), "1");
}

// The camera is the frame's: a frame taken with fx = fy = 400 (what `--set camera.fx_px=400`
// makes the simulated camera send) is back-projected with 400, so every point of the
// snapshot lies on the wall or the pole; the same image labelled with the paper's 320
// puts the pole's points up to a quarter farther out (the check can fail).
TEST(PerceptionPlugin, UsesTheIntrinsicsTheFrameCarries) {
  const synthetic::Scene scene = wall_scene(6.0);
  auto worst_distance = [&](const msg::ObstacleSnapshot& snapshot) {
    double worst = 0;
    for (const auto& p : snapshot.map->current_frame().cloud.points())
      worst = std::max(worst, scene.surface_distance(p.cast<double>()));
    return worst;
  };
  Harness h;
  const msg::CameraIntrinsics long_lens{640, 480, 400.0, 400.0, 320.0, 240.0};
  h.push(wall_depth(6.0, long_lens), 1, Vector3d::Zero(), 640, 480, long_lens);
  auto out = h.step(0);
  ASSERT_EQ(out.size(), 1u);
  ASSERT_FALSE(out[0].map->blind());
  EXPECT_LT(worst_distance(out[0]), 1e-3);

  h.push(wall_depth(6.0, long_lens), 2, Vector3d::Zero(), 640, 480, synthetic::paper_camera());
  out = h.step(33'333'333);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_GT(worst_distance(out[0]), 0.03);
  EXPECT_EQ(report_value(*h.plugin, "perception.bad_frames"), "0");
}

TEST(PerceptionPlugin, KeyframesCanBeSwitchedOff) {
  Harness h("keyframes_enabled: false");
  h.push(wall_depth(6.0), 1);
  auto out = h.step(0);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].map->keyframe_count(), 0u);
}

TEST(PerceptionPlugin, UnknownParameterIsAConfigError) {
  EXPECT_THROW(Harness h("keyframes_enable: false"), ConfigError);
}

TEST(PerceptionPlugin, SharedSpeedSetsTheDilationKernel) {
  // 12 m/s: eq. (1) gives 17 px; with the clamp raised it is used as is.
  // The kernel is the last frame's (its focal length enters eq. (1)): 0 before any.
  Harness fast("dilation_kernel_max_px: 99", "speed_mps: 12");
  EXPECT_EQ(report_value(*fast.plugin, "perception.dilation_kernel_px"), "0");
  fast.push(wall_depth(6.0), 1);
  fast.step(0);
  EXPECT_EQ(report_value(*fast.plugin, "perception.dilation_kernel_px"), "17");
  // fx = 400 at 640 px: 40 downsampled pixels, 2 floor(0.1 / 0.396 * 40) + 1 = 21.
  const msg::CameraIntrinsics long_lens{640, 480, 400.0, 400.0, 320.0, 240.0};
  fast.push(wall_depth(6.0, long_lens), 2, Vector3d::Zero(), 640, 480, long_lens);
  fast.step(33'333'333);
  EXPECT_EQ(report_value(*fast.plugin, "perception.dilation_kernel_px"), "21");
}

TEST(PerceptionPlugin, PoolNeverRunsDryWhileTheMpcAndTheChannelHoldSnapshots) {
  Harness h;
  std::vector<msg::ObstacleSnapshot> held;  // the MPC holds 1, the channel 2
  for (int k = 0; k < 40; ++k) {
    h.push(wall_depth(6.0 + 0.05 * k), k + 1, Vector3d(0.05 * k, 0, 0));
    auto out = h.step(k * 33'333'333LL);
    ASSERT_EQ(out.size(), 1u) << "frame " << k;
    held.push_back(out[0]);
    if (held.size() > 3) held.erase(held.begin());
  }
  // An old snapshot still answers as when it was published (immutable).
  const double before = held.front().map->nearest_distance(Vector3d::Zero());
  for (int k = 40; k < 45; ++k) {
    h.push(wall_depth(3.0), k + 1, Vector3d(0.05 * k, 0, 0));
    h.step(k * 33'333'333LL);
  }
  EXPECT_EQ(held.front().map->nearest_distance(Vector3d::Zero()), before);
  for (const auto& topic : h.diagnostics.topics) EXPECT_NE(topic, "perception.pool");
}

}  // namespace
}  // namespace kestrel::perception
