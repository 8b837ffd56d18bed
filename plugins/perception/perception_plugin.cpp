// The `perception` plugin: DepthFrame in (port `depth`), ObstacleSnapshot out (port
// `obstacles`, a Handle<ObstacleMap> from the pool this plugin's builder owns).
//
// Per job: take the newest depth frame (each frame once), process it with the camera the
// frame carries (its intrinsics and mount; perception keeps no copy), build the snapshot
// (ObstacleMapBuilder) and publish it. A bad frame (bad intrinsics or mount, wrong size or
// encoding, short buffer, NaN pose) is not back-projected: it publishes a BLIND snapshot
// (the MPC brakes), is counted by reason (report: perception.bad_frames.<reason>) and
// warned about, rate-limited; an all-invalid image is blind by itself. step() does no I/O, no
// locking and no allocation beyond nanoflann's node pools (see depth_processor.hpp and
// docs/perception.md, "Allocation on the frame path").
#include <array>
#include <memory>
#include <string>

#include "executive/plugin.hpp"
#include "plugins/messages/messages.hpp"
#include "plugins/perception/depth_processor.hpp"

extern const char kestrel_perception_yaml[];  // the embedded plugins/perception/perception.yaml

namespace kestrel::perception {
namespace {

// A short name for the report's per-reason counters.
const char* reason_key(FrameError error) {
  switch (error) {
    case FrameError::kNoImage: return "no_image";
    case FrameError::kBadIntrinsics: return "bad_intrinsics";
    case FrameError::kBadMount: return "bad_mount";
    case FrameError::kWrongSize: return "wrong_size";
    case FrameError::kWrongEncoding: return "wrong_encoding";
    case FrameError::kShortBuffer: return "short_buffer";
    case FrameError::kBadScale: return "bad_scale";
    case FrameError::kBadPose: return "bad_pose";
    case FrameError::kNone:
    case FrameError::kCount: break;
  }
  return "unknown";
}

class PerceptionPlugin final : public Plugin {
 public:
  void configure(PluginContext& ctx) override {
    const Params defaults = PerceptionConfig::default_params();
    const Params params =
        Params::overlay(Params::overlay_known(defaults, ctx.shared_params()), ctx.params());
    config_ = PerceptionConfig::from_params(params);
    processor_ = std::make_unique<DepthProcessor>(config_);
    const std::size_t cells = static_cast<std::size_t>(config_.ds_width_px) *
                              static_cast<std::size_t>(config_.ds_height_px);
    builder_ = std::make_unique<models::ObstacleMapBuilder>(
        config_.keyframes, cells, cells, static_cast<std::size_t>(config_.map_pool_size),
        static_cast<std::size_t>(config_.kd_tree_leaf_size));
    depth_ = &ctx.input<msg::DepthFrame>("depth");
    obstacles_ = &ctx.output<msg::ObstacleSnapshot>("obstacles");
  }

  void step(const StepContext& ctx) override {
    const msg::DepthFrame* frame = depth_->latest();
    if (frame == nullptr) return;
    if (have_last_ && frame->capture_ns == last_capture_ns_ &&
        frame->image.slot_index() == last_slot_)
      return;
    have_last_ = true;
    last_capture_ns_ = frame->capture_ns;
    last_slot_ = frame->image.slot_index();
    ++frames_;

    FrameError error = FrameError::kNoImage;
    if (frame->image) {
      error = processor_->process(*frame->image, frame->intrinsics, frame->mount, frame->position_m,
                                  frame->orientation);
    } else {
      static const msg::DepthImage kEmpty;
      processor_->process(kEmpty, frame->intrinsics, frame->mount, frame->position_m,
                          frame->orientation);  // -> blind result
    }
    if (error != FrameError::kNone) {
      ++bad_frames_;
      ++bad_frames_by_reason_[static_cast<std::size_t>(error)];
      ctx.warn("perception.bad_frame", to_string(error));
    }
    if (processor_->blind()) ++blind_frames_;

    Handle<models::ObstacleMap> map = builder_->build(processor_->frame_cloud());
    if (!map) {
      ctx.warn("perception.pool", "every obstacle map is still held by readers; frame skipped");
      return;
    }
    obstacles_->publish(msg::ObstacleSnapshot{frame->capture_ns, std::move(map)});
  }

  void report(Report& report) const override {
    const auto& s = builder_->stats();
    report.add("perception.frames", frames_);
    report.add("perception.bad_frames", bad_frames_);
    for (std::size_t e = 1; e < bad_frames_by_reason_.size(); ++e)  // 0 is kNone
      if (bad_frames_by_reason_[e] > 0)
        report.add(std::string("perception.bad_frames.") + reason_key(static_cast<FrameError>(e)),
                   bad_frames_by_reason_[e]);
    report.add("perception.blind_frames", blind_frames_);
    // Of the last good frame's camera (0 before the first).
    report.add("perception.camera_fx_px", processor_->camera().fx_px);
    report.add("perception.dilation_kernel_px", static_cast<std::int64_t>(processor_->kernel_px()));
    report.add("perception.keyframes_created", s.keyframes_created);
    report.add("perception.keyframes_dropped_behind", s.keyframes_dropped_behind);
    report.add("perception.keyframes_dropped_oldest", s.keyframes_dropped_oldest);
    report.add("perception.keyframe_points_pruned", s.keyframe_points_pruned);
    report.add("perception.keyframe_pool_exhausted", s.keyframe_pool_exhausted);
    report.add("perception.map_pool_exhausted", s.map_pool_exhausted);
  }

 private:
  PerceptionConfig config_;
  std::unique_ptr<DepthProcessor> processor_;
  std::unique_ptr<models::ObstacleMapBuilder> builder_;
  InputPort<msg::DepthFrame>* depth_ = nullptr;
  OutputPort<msg::ObstacleSnapshot>* obstacles_ = nullptr;
  bool have_last_ = false;
  Nanoseconds last_capture_ns_ = 0;
  std::size_t last_slot_ = 0;
  std::int64_t frames_ = 0, bad_frames_ = 0, blind_frames_ = 0;
  std::array<std::int64_t, static_cast<std::size_t>(FrameError::kCount)> bad_frames_by_reason_{};
};

}  // namespace

KESTREL_REGISTER_PLUGIN("perception", PerceptionPlugin);
KESTREL_REGISTER_PLUGIN_DEFAULTS("perception", kestrel_perception_yaml,
                                 "plugins/perception/perception.yaml");

}  // namespace kestrel::perception
