#pragma once
// The simulated depth camera (plugin "camera", 30 Hz in the default schedule).
//
// Ports:   input  `state`: msg::VehicleState (the TRUE state; latest)
//          output `depth`: msg::DepthFrame (image handle, the body pose at capture, and
//                  this camera's intrinsics and mount: the one source of them downstream)
// Params:  plugins/camera/camera.yaml (compiled in); shared: scene_file, seed, noise.
//
// configure() loads the scene, tessellates it and builds Embree's BVH once, and
// preallocates pool_size images. step() renders the latest state's pose into a pool
// image (depth = z along the optical axis, f32 metres; see depth_renderer.hpp for +inf
// and 0), applies the noise model and publishes it — no allocation, locking or I/O.
// A step without a state yet, or with every pool image still held downstream, publishes
// nothing and counts it (rate-limited warning).
#include <memory>

#include "executive/plugin.hpp"
#include "plugins/camera/depth_noise.hpp"
#include "plugins/camera/depth_renderer.hpp"
#include "plugins/messages/messages.hpp"

namespace kestrel::camera {

class CameraPlugin final : public Plugin {
 public:
  void configure(PluginContext& ctx) override;
  void step(const StepContext& ctx) override;
  void report(Report& report) const override;

  const Intrinsics& intrinsics() const { return intrinsics_; }
  const Mount& mount() const { return mount_; }
  const DepthRenderer& renderer() const { return *renderer_; }

 private:
  InputPort<msg::VehicleState>* state_in_ = nullptr;
  OutputPort<msg::DepthFrame>* depth_out_ = nullptr;
  Intrinsics intrinsics_;
  Mount mount_;
  msg::CameraIntrinsics frame_intrinsics_;  // intrinsics_ and mount_ as every frame carries them
  msg::CameraMount frame_mount_;
  std::unique_ptr<DepthRenderer> renderer_;
  std::unique_ptr<DepthNoise> noise_;
  std::unique_ptr<Pool<msg::DepthImage>> pool_;
  std::int64_t frames_ = 0, skipped_no_state_ = 0, skipped_pool_ = 0;
};

}  // namespace kestrel::camera
