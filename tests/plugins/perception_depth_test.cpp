// Depth processing on synthetic images whose world geometry is known exactly: points lie
// on the surfaces, thin poles survive the downsampling, edge points lie just outside the
// dilated obstacles, blind and bad frames are reported, never crash.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "perception_synthetic.hpp"
#include "plugins/perception/canny.hpp"
#include "plugins/perception/depth_processor.hpp"

namespace {
std::atomic<long> g_allocations{0};  // operator new calls (the frame path must make none)
}
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
// GCC 12 sees the free() of a replaced operator new's malloc() once inlined: it is the pair.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace kestrel::perception {
namespace {

using Eigen::Vector3d;
using synthetic::Scene;

// The camera every frame below is taken with, unless a test says otherwise.
const msg::CameraIntrinsics kCamera = synthetic::paper_camera();
const msg::CameraMount kMount = synthetic::forward_mount();

PerceptionConfig default_config() {
  return PerceptionConfig::from_params(PerceptionConfig::default_params());
}

struct Rendered {
  PerceptionConfig config;
  std::vector<float> depth;
  msg::DepthImage image;
};

Rendered render_f32(const Scene& scene, const PerceptionConfig& c = default_config()) {
  Rendered r{
      c, synthetic::render(scene, kCamera, synthetic::camera_at(kMount, Vector3d::Zero())), {}};
  r.image = synthetic::to_f32_image(r.depth, kCamera.width_px, kCamera.height_px);
  return r;
}

const Eigen::Quaterniond kLevel = Eigen::Quaterniond::Identity();

TEST(PerceptionConfig, DefaultsAreThePapersValues) {
  const PerceptionConfig c = default_config();
  EXPECT_EQ(c.ds_width_px, 64);
  EXPECT_EQ(c.ds_height_px, 48);
  EXPECT_DOUBLE_EQ(c.downsampled_focal_px(kCamera), 32.0);  // the paper's camera
  EXPECT_DOUBLE_EQ(c.keyframes.th_dist_m, 0.1);
  EXPECT_EQ(c.keyframes.th_count, 10);
  EXPECT_EQ(c.keyframes.max_keyframes, 100);
  EXPECT_EQ(c.kd_tree_leaf_size, 48);
}

TEST(PerceptionConfig, DilationKernelFollowsEquationOne) {
  PerceptionConfig c = default_config();
  c.dilation_kernel_max_px = 999;
  struct Case {
    double ds, v;
    int r;
  };
  // r = 2 floor(0.5 * ds / (v * 0.033) * 32) + 1
  for (const Case k : {Case{0.2, 12, 17}, Case{0.2, 10, 19}, Case{0.15, 10, 15}, Case{0.2, 2, 97},
                       Case{0.15, 12, 13}}) {
    c.safe_distance_m = k.ds;
    c.speed_mps = k.v;
    EXPECT_EQ(c.dilation_kernel_px(kCamera), k.r) << "d_s " << k.ds << " v " << k.v;
  }
  c.dilation_kernel_max_px = 15;
  c.safe_distance_m = 0.2;
  c.speed_mps = 2;
  EXPECT_EQ(c.dilation_kernel_unclamped_px(kCamera), 97);
  EXPECT_EQ(c.dilation_kernel_px(kCamera), 15);
  c.dilation_kernel_max_px = 10;  // even clamp -> the odd size below
  EXPECT_EQ(c.dilation_kernel_px(kCamera), 9);
}

TEST(PerceptionConfig, BadParametersAreClearErrors) {
  auto expect_error = [](const std::string& yaml, const std::string& key) {
    const Params overrides = Params::from_text(yaml, "test.yaml", "perception");
    try {
      PerceptionConfig::from_params(Params::overlay(PerceptionConfig::default_params(), overrides));
      ADD_FAILURE() << "no error for " << yaml;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  expect_error("depth_max_m: 0.05", "depth_max_m");
  expect_error("downsample_width_px: 5000", "downsample_width_px");
  // The camera is the frame's: perception has no setting for it.
  expect_error("camera: {fx_px: 400}", "camera");
  expect_error("keyframe_th_count: 0", "keyframe_th_count");
  expect_error("map_pool_size: 1", "map_pool_size");
  expect_error("kd_tree_leaf_size: 0", "kd_tree_leaf_size");
  expect_error("no_such_key: 1", "no_such_key");
}

TEST(DepthProcessor, WallPointsLieOnTheWall) {
  Scene scene;
  scene.planes.push_back({Vector3d::UnitX(), 5.0});
  const Rendered r = render_f32(scene);
  DepthProcessor processor(r.config);
  ASSERT_EQ(processor.process(r.image, kCamera, kMount, Vector3d::Zero(), kLevel),
            FrameError::kNone);
  EXPECT_FALSE(processor.blind());
  ASSERT_EQ(processor.obstacle_count(), 64u * 48u);
  double worst = 0;
  for (std::size_t i = 0; i < processor.obstacle_count(); ++i)
    worst = std::max(worst, scene.surface_distance(processor.obstacle_points()[i].cast<double>()));
  std::printf("wall: worst point-to-surface distance %.2e m\n", worst);
  EXPECT_LT(worst, 1e-5 * 5.0 * 4);       // float rounding only: points are exact surface samples
  EXPECT_EQ(processor.edge_count(), 0u);  // a plain wall has no depth step
}

TEST(DepthProcessor, ThinPolesOneToFivePixelsWideSurvive) {
  const PerceptionConfig c = default_config();
  for (int width_px = 1; width_px <= 5; ++width_px) {
    for (const double depth : {3.0, 8.0, 15.0}) {
      // A pole `width_px` pixels wide at `depth`, centred on column 203 (not a cell centre).
      const double u = 203;
      const double lateral = -(u - kCamera.cx_px) / kCamera.fx_px * depth;  // body y of that column
      Scene scene;
      scene.poles.push_back({depth, lateral, 0.5 * width_px * depth / kCamera.fx_px * 0.95});
      scene.planes.push_back({Vector3d::UnitX(), 19.0});  // far wall behind
      const Rendered r = render_f32(scene, c);
      DepthProcessor processor(c);
      ASSERT_EQ(processor.process(r.image, kCamera, kMount, Vector3d::Zero(), kLevel),
                FrameError::kNone);
      int on_pole = 0;
      for (std::size_t i = 0; i < processor.obstacle_count(); ++i) {
        const Vector3d p = processor.obstacle_points()[i].cast<double>();
        if (std::abs(std::hypot(p.x() - depth, p.y() - lateral) - scene.poles[0].radius) < 1e-3)
          ++on_pole;
      }
      // The pole spans every cell row of its cell column(s): 48 cells at least.
      EXPECT_GE(on_pole, 48) << "pole " << width_px << " px at " << depth << " m";
    }
  }
}

TEST(DepthProcessor, BoxAndWallPointsLieOnTheirSurfacesAndCoverEveryPixel) {
  Scene scene;
  scene.boxes.push_back({Vector3d(4, -1, -0.5), Vector3d(5, 0.5, 0.7)});
  scene.poles.push_back({6.0, 1.2, 0.02});  // 1 px at 6 m
  scene.planes.push_back({Vector3d::UnitX(), 12.0});
  const Rendered r = render_f32(scene);
  DepthProcessor processor(r.config);
  ASSERT_EQ(processor.process(r.image, kCamera, kMount, Vector3d::Zero(), kLevel),
            FrameError::kNone);
  for (std::size_t i = 0; i < processor.obstacle_count(); ++i)
    ASSERT_LT(scene.surface_distance(processor.obstacle_points()[i].cast<double>()), 1e-4);
  // Coverage bound: each valid pixel's cell kept a depth no farther than the pixel's.
  const auto& xs = processor.cell_x_begin();
  const auto& ys = processor.cell_y_begin();
  for (int cy = 0; cy < 48; ++cy)
    for (int cx = 0; cx < 64; ++cx) {
      float nearest = std::numeric_limits<float>::infinity();
      for (int v = ys[cy]; v < ys[cy + 1]; ++v)
        for (int u = xs[cx]; u < xs[cx + 1]; ++u)
          nearest = std::min(nearest, r.depth[static_cast<std::size_t>(v * 640 + u)]);
      ASSERT_FLOAT_EQ(processor.downsampled_depth().at<float>(cy, cx), nearest) << cx << "," << cy;
      const Eigen::Vector2i kept = processor.kept_pixel(cx, cy);
      ASSERT_FLOAT_EQ(r.depth[static_cast<std::size_t>(kept.y() * 640 + kept.x())], nearest);
    }
}

TEST(DepthProcessor, EdgePointsLieOutsideTheDilatedPoleAndNearItsBorder) {
  const PerceptionConfig c = default_config();
  const int h = (c.dilation_kernel_px(kCamera) - 1) / 2;  // cells the pole grows by on each side
  const double cell = 10.0;                               // full-resolution pixels per cell
  for (const double depth : {3.0, 6.0}) {
    Scene scene;
    const double radius = 0.1;
    scene.poles.push_back({depth, 0.0, radius});
    scene.planes.push_back({Vector3d::UnitX(), 18.0});
    const Rendered r = render_f32(scene, c);
    DepthProcessor processor(c);
    ASSERT_EQ(processor.process(r.image, kCamera, kMount, Vector3d::Zero(), kLevel),
              FrameError::kNone);
    ASSERT_GT(processor.edge_count(), 0u);
    int beside_pole = 0;
    for (std::size_t i = 0; i < processor.edge_count(); ++i) {
      const Vector3d e = processor.edge_points()[i].cast<double>();
      // Never inside an obstacle.
      EXPECT_GT(std::hypot(e.x() - depth, e.y()), radius);
      EXPECT_LT(e.x(), 18.0);
      // At the pole's front depth, beside it: outside the dilated silhouette (more than h
      // cells from the pole's image edge) and near it (within h + 2 cells).
      const double pole_half_px = std::asin(radius / depth) * kCamera.fx_px;
      const double gap_px = std::abs(e.y()) / e.x() * kCamera.fx_px - pole_half_px;
      // Depth: the nearest pole depth within the kernel (between its front and its axis).
      EXPECT_GE(e.x(), depth - radius - 1e-4);
      EXPECT_LE(e.x(), depth);
      EXPECT_GT(gap_px, h * cell) << "edge point inside the dilated pole";
      EXPECT_LT(gap_px, (h + 2) * cell) << "edge point far from the dilated border";
      ++beside_pole;
    }
    std::printf("pole at %.0f m: %zu edge points, kernel %d px\n", depth, processor.edge_count(),
                c.dilation_kernel_px(kCamera));
    EXPECT_GE(beside_pole, 2 * 48 - 4);  // both sides, every cell row (bar the borders)
  }
}

TEST(DepthProcessor, U16WithScaleGivesTheSamePointsAsF32) {
  Scene scene;
  scene.poles.push_back({4.0, 0.5, 0.2});
  scene.planes.push_back({Vector3d::UnitX(), 9.0});
  const PerceptionConfig c = default_config();
  const auto world_from_camera = synthetic::camera_at(kMount, Vector3d::Zero());
  auto depth = synthetic::render(scene, kCamera, world_from_camera);
  for (auto& d : depth)
    d = static_cast<float>(std::round(d * 5000.0) / 5000.0);  // TUM quantisation
  DepthProcessor a(c), b(c);
  a.process(synthetic::to_f32_image(depth, 640, 480), kCamera, kMount, Vector3d::Zero(), kLevel);
  b.process(synthetic::to_u16_image(depth, 640, 480, 1.0 / 5000.0), kCamera, kMount,
            Vector3d::Zero(), kLevel);
  ASSERT_EQ(a.obstacle_count(), b.obstacle_count());
  for (std::size_t i = 0; i < a.obstacle_count(); ++i)
    EXPECT_LT((a.obstacle_points()[i] - b.obstacle_points()[i]).norm(), 1e-4f);
}

TEST(DepthProcessor, InvalidPixelsAreIgnored) {
  const PerceptionConfig c = default_config();
  Scene scene;
  scene.planes.push_back({Vector3d::UnitX(), 5.0});
  auto depth = synthetic::render(scene, kCamera, synthetic::camera_at(kMount, Vector3d::Zero()));
  // Poison one pixel per cell with each kind of invalid value: none of them may be kept.
  const float poison[] = {0.0f,  std::nanf(""), -1.0f,
                          0.05f, 25.0f,         std::numeric_limits<float>::infinity()};
  for (int v = 0; v < 480; v += 10)
    for (int u = 0; u < 640; u += 10)
      depth[static_cast<std::size_t>(v * 640 + u)] = poison[(u / 10 + v / 10) % 6];
  DepthProcessor processor(c);
  processor.process(synthetic::to_f32_image(depth, 640, 480), kCamera, kMount, Vector3d::Zero(),
                    kLevel);
  ASSERT_EQ(processor.obstacle_count(), 64u * 48u);
  for (std::size_t i = 0; i < processor.obstacle_count(); ++i)
    EXPECT_NEAR(processor.obstacle_points()[i].x(), 5.0, 1e-4);
  // u16: 0 and 65535 are invalid too.
  auto image = synthetic::to_u16_image(
      synthetic::render(scene, kCamera, synthetic::camera_at(kMount, Vector3d::Zero())), 640, 480,
      0.001);
  for (std::size_t i = 0; i < 640 * 480; i += 7) image.u16()[i] = (i % 2) ? 0 : 65535;
  processor.process(image, kCamera, kMount, Vector3d::Zero(), kLevel);
  ASSERT_EQ(processor.obstacle_count(), 64u * 48u);
  for (std::size_t i = 0; i < processor.obstacle_count(); ++i)
    EXPECT_NEAR(processor.obstacle_points()[i].x(), 5.0, 2e-3);
}

// The conservative downsample against a brute-force scan of every cell: per cell the
// nearest valid pixel — the first column holding it, then the first row of that column —,
// its depth, and (through the centre's unseen count) which cells saw only space beyond
// depth_max. Random images mix every kind of pixel, with few distinct depths so that equal
// minima (the tie rule) are common; u16 also at a scale where 65534 is a valid depth (no
// pixel can be "beyond") and with a range no raw value fits (nothing valid, larger values
// beyond).
enum class PixelKind { kValid, kFar, kUnseen };
struct BruteCell {
  int u = -1, v = -1;  // kept pixel, -1 when none
  double depth_m = 0;
  bool far = false;
};

template <typename Classify>
std::vector<BruteCell> brute_force_downsample(const PerceptionConfig& c, Classify classify) {
  std::vector<BruteCell> cells(static_cast<std::size_t>(c.ds_width_px * c.ds_height_px));
  for (int cy = 0; cy < c.ds_height_px; ++cy)
    for (int cx = 0; cx < c.ds_width_px; ++cx) {
      BruteCell& cell = cells[static_cast<std::size_t>(cy * c.ds_width_px + cx)];
      for (int u = cx * kCamera.width_px / c.ds_width_px;
           u < (cx + 1) * kCamera.width_px / c.ds_width_px; ++u)
        for (int v = cy * kCamera.height_px / c.ds_height_px;
             v < (cy + 1) * kCamera.height_px / c.ds_height_px; ++v) {
          double depth_m = 0;
          const PixelKind kind = classify(u, v, &depth_m);
          if (kind == PixelKind::kFar) cell.far = true;
          if (kind == PixelKind::kValid && (cell.u < 0 || depth_m < cell.depth_m)) {
            cell.u = u;
            cell.v = v;
            cell.depth_m = depth_m;
          }
        }
    }
  return cells;
}

void expect_downsample_equals(const DepthProcessor& processor, const std::vector<BruteCell>& cells,
                              const char* what) {
  const PerceptionConfig& c = processor.config();
  const int x0 =
      static_cast<int>(std::floor(c.ds_width_px * 0.5 * (1.0 - c.blind_center_fraction)));
  const int x1 = static_cast<int>(std::ceil(c.ds_width_px * 0.5 * (1.0 + c.blind_center_fraction)));
  const int y0 =
      static_cast<int>(std::floor(c.ds_height_px * 0.5 * (1.0 - c.blind_center_fraction)));
  const int y1 =
      static_cast<int>(std::ceil(c.ds_height_px * 0.5 * (1.0 + c.blind_center_fraction)));
  int unseen = 0, mismatches = 0;
  for (int cy = 0; cy < c.ds_height_px; ++cy)
    for (int cx = 0; cx < c.ds_width_px; ++cx) {
      const BruteCell& want = cells[static_cast<std::size_t>(cy * c.ds_width_px + cx)];
      const Eigen::Vector2i got = processor.kept_pixel(cx, cy);
      const float depth = processor.downsampled_depth().at<float>(cy, cx);
      const bool ok = got == Eigen::Vector2i(want.u, want.v) &&
                      (want.u < 0 ? depth == processor.far_value_m()
                                  : depth == static_cast<float>(want.depth_m));
      if (!ok && ++mismatches <= 5)
        ADD_FAILURE() << what << ": cell (" << cx << ", " << cy << ") kept (" << got.x() << ", "
                      << got.y() << ") depth " << depth << ", brute force (" << want.u << ", "
                      << want.v << ") depth " << want.depth_m;
      if (cx >= x0 && cx < x1 && cy >= y0 && cy < y1 && want.u < 0 && !want.far) ++unseen;
    }
  EXPECT_EQ(mismatches, 0) << what;
  EXPECT_EQ(processor.center_unseen_cells(), unseen) << what;
}

// Which mix of pixels a cell gets in the test below: 0, 1 or 2, by cell and trial.
int cell_mix(const PerceptionConfig& c, std::size_t pixel, int trial) {
  const int u = static_cast<int>(pixel % static_cast<std::size_t>(kCamera.width_px));
  const int v = static_cast<int>(pixel / static_cast<std::size_t>(kCamera.width_px));
  const int cx = u * c.ds_width_px / kCamera.width_px, cy = v * c.ds_height_px / kCamera.height_px;
  return (cx * 7 + cy * 3 + trial) % 3;
}

TEST(DepthProcessor, DownsampleEqualsABruteForceScanOfEveryCell) {
  std::mt19937 rng(20261214);
  for (int trial = 0; trial < 4; ++trial) {
    // f32: valid depths from a few values (ties), beyond depth_max and +inf (far), and
    // every "nothing seen" kind: 0, -0, negatives, too near, denormals, NaN of both signs.
    const PerceptionConfig c = default_config();
    const float levels[] = {0.1f, 0.5f, 0.5000001f, 3.25f, 20.0f};
    const float unseen[] = {
        0.0f,   -0.0f,         -2.0f,          0.0999999f,
        1e-40f, std::nanf(""), -std::nanf(""), -std::numeric_limits<float>::infinity()};
    const float far[] = {20.000002f, 1e30f, std::numeric_limits<float>::infinity()};
    std::vector<float> depth(static_cast<std::size_t>(kCamera.width_px * kCamera.height_px));
    for (std::size_t i = 0; i < depth.size(); ++i) {
      const int r = static_cast<int>(rng() % 100);
      // Cells of three mixes (by cell, so that whole cells see nothing or only far space):
      // nothing seen only, nothing seen and far, and all kinds (few valid in later trials).
      const int mix = cell_mix(c, i, trial);
      const int valid_percent = mix < 2 ? 0 : (trial == 0 ? 60 : 2);
      if (r < valid_percent)
        depth[i] = levels[rng() % 5];
      else if (mix > 0 && r < valid_percent + (100 - valid_percent) / 2)
        depth[i] = far[rng() % 3];
      else
        depth[i] = unseen[rng() % 8];
    }
    DepthProcessor processor(c);
    ASSERT_EQ(processor.process(synthetic::to_f32_image(depth, kCamera.width_px, kCamera.height_px),
                                kCamera, kMount, Vector3d::Zero(), kLevel),
              FrameError::kNone);
    const auto lo = static_cast<float>(c.depth_min_m), hi = static_cast<float>(c.depth_max_m);
    expect_downsample_equals(
        processor,
        brute_force_downsample(c,
                               [&](int u, int v, double* metres) {
                                 const float d =
                                     depth[static_cast<std::size_t>(v * kCamera.width_px + u)];
                                 *metres = d;
                                 return d >= lo && d <= hi
                                            ? PixelKind::kValid
                                            : (d > hi ? PixelKind::kFar : PixelKind::kUnseen);
                               }),
        "f32");
  }
  struct U16Case {
    const char* what;
    double scale_m, depth_min_m, depth_max_m;
  };
  const U16Case cases[] = {{"u16 mm", 0.001, 0.1, 20.0},
                           {"u16 0.1 mm: 65534 valid, nothing beyond", 1e-4, 0.1, 20.0},
                           {"u16 no valid value", 0.001, 0.10001, 0.10002}};
  for (const U16Case& k : cases) {
    for (int trial = 0; trial < 2; ++trial) {
      PerceptionConfig c = default_config();
      c.depth_min_m = k.depth_min_m;
      c.depth_max_m = k.depth_max_m;
      // The documented valid raw range: [ceil(min / scale), floor(max / scale)], never 0 or 65535.
      const double raw_lo = std::max(1.0, std::ceil(c.depth_min_m / k.scale_m));
      const double raw_hi = std::min(65534.0, std::floor(c.depth_max_m / k.scale_m));
      const std::uint16_t special[] = {0,
                                       1,
                                       65535,
                                       65534,
                                       65533,
                                       static_cast<std::uint16_t>(std::min(raw_lo, 65535.0)),
                                       static_cast<std::uint16_t>(std::max(raw_lo - 1, 0.0)),
                                       static_cast<std::uint16_t>(std::min(raw_hi, 65535.0)),
                                       static_cast<std::uint16_t>(std::min(raw_hi + 1, 65535.0))};
      // Nothing seen: 0, 65535 and below the range (raw_lo - 1 may be 0 or, with no valid
      // value, a value beyond); anything: every special value, ties, any raw value.
      const std::uint16_t unseen[] = {
          0, 65535, static_cast<std::uint16_t>(raw_lo > raw_hi ? 0 : std::max(raw_lo - 1, 0.0))};
      msg::DepthImage image =
          synthetic::to_u16_image(std::vector<float>(640 * 480, 0.0f), 640, 480, k.scale_m);
      for (std::size_t i = 0; i < 640 * 480; ++i) {
        const int r = static_cast<int>(rng() % 100);
        std::uint16_t& raw = image.u16()[i];
        if (cell_mix(c, i, trial) == 0)
          raw = unseen[rng() % 3];
        else if (r < (trial == 0 ? 50 : 3))
          raw = static_cast<std::uint16_t>(100 + 37 * (rng() % 6));  // ties
        else if (r < 70)
          raw = special[rng() % 9];
        else
          raw = static_cast<std::uint16_t>(rng() % 65536);
      }
      DepthProcessor processor(c);
      ASSERT_EQ(processor.process(image, kCamera, kMount, Vector3d::Zero(), kLevel),
                FrameError::kNone);
      expect_downsample_equals(
          processor,
          brute_force_downsample(c,
                                 [&](int u, int v, double* metres) {
                                   const std::uint16_t raw =
                                       image.u16()[static_cast<std::size_t>(v * 640 + u)];
                                   *metres = raw * k.scale_m;
                                   if (raw == 0 || raw == 65535) return PixelKind::kUnseen;
                                   if (raw >= raw_lo && raw <= raw_hi) return PixelKind::kValid;
                                   return raw > raw_hi ? PixelKind::kFar : PixelKind::kUnseen;
                                 }),
          k.what);
    }
  }
}

TEST(DepthProcessor, BlindWhenTheCentreSeesNothingButNotWhenItSeesFarSpace) {
  const PerceptionConfig c = default_config();
  DepthProcessor processor(c);
  const std::size_t n = 640 * 480;
  // All zero (covered lens / no return), all NaN, all too close: blind, no points.
  std::vector<float> zeros(n, 0.0f), nans(n, std::nanf("")), close(n, 0.05f),
      sky(n, std::numeric_limits<float>::infinity());
  for (const auto* depth : {&zeros, &nans, &close}) {
    EXPECT_EQ(processor.process(synthetic::to_f32_image(*depth, 640, 480), kCamera, kMount,
                                Vector3d::Zero(), kLevel),
              FrameError::kNone);
    EXPECT_TRUE(processor.blind());
    EXPECT_EQ(processor.obstacle_count(), 0u);
  }
  msg::DepthImage u16_zero = synthetic::to_u16_image(zeros, 640, 480, 0.001);
  processor.process(u16_zero, kCamera, kMount, Vector3d::Zero(), kLevel);
  EXPECT_TRUE(processor.blind());
  // Open sky (beyond depth_max) is seen free space: not blind.
  processor.process(synthetic::to_f32_image(sky, 640, 480), kCamera, kMount, Vector3d::Zero(),
                    kLevel);
  EXPECT_FALSE(processor.blind());
  // A wall with the centre covered: blind although the border sees the wall.
  Scene scene;
  scene.planes.push_back({Vector3d::UnitX(), 5.0});
  auto depth = synthetic::render(scene, kCamera, synthetic::camera_at(kMount, Vector3d::Zero()));
  for (int v = 100; v < 380; ++v)
    for (int u = 140; u < 500; ++u) depth[static_cast<std::size_t>(v * 640 + u)] = 0.0f;
  processor.process(synthetic::to_f32_image(depth, 640, 480), kCamera, kMount, Vector3d::Zero(),
                    kLevel);
  EXPECT_TRUE(processor.blind());
  EXPECT_GT(processor.obstacle_count(), 0u);
}

TEST(DepthProcessor, BadFramesAreReportedAndBlind) {
  const PerceptionConfig c = default_config();
  DepthProcessor processor(c);
  std::vector<float> wall(640 * 480, 5.0f);
  const msg::DepthImage good = synthetic::to_f32_image(wall, 640, 480);
  ASSERT_EQ(processor.process(good, kCamera, kMount, Vector3d::Zero(), kLevel), FrameError::kNone);

  msg::DepthImage small = synthetic::to_f32_image(std::vector<float>(320 * 240, 5.0f), 320, 240);
  EXPECT_EQ(processor.process(small, kCamera, kMount, Vector3d::Zero(), kLevel),
            FrameError::kWrongSize);
  EXPECT_TRUE(processor.blind());
  EXPECT_EQ(processor.obstacle_count(), 0u);

  msg::DepthImage odd = good;
  odd.encoding = static_cast<msg::DepthEncoding>(7);
  EXPECT_EQ(processor.process(odd, kCamera, kMount, Vector3d::Zero(), kLevel),
            FrameError::kWrongEncoding);
  msg::DepthImage as_u16 = good;  // f32 bytes claimed u16 with no scale
  as_u16.encoding = msg::DepthEncoding::kU16;
  as_u16.scale_m = 0.0;
  EXPECT_EQ(processor.process(as_u16, kCamera, kMount, Vector3d::Zero(), kLevel),
            FrameError::kBadScale);
  msg::DepthImage truncated = good;
  truncated.bytes.resize(1000);
  EXPECT_EQ(processor.process(truncated, kCamera, kMount, Vector3d::Zero(), kLevel),
            FrameError::kShortBuffer);
  EXPECT_EQ(processor.process(msg::DepthImage{}, kCamera, kMount, Vector3d::Zero(), kLevel),
            FrameError::kWrongSize);
  EXPECT_EQ(processor.process(good, kCamera, kMount, Vector3d(std::nan(""), 0, 0), kLevel),
            FrameError::kBadPose);
  EXPECT_EQ(
      processor.process(good, kCamera, kMount, Vector3d::Zero(), Eigen::Quaterniond(0, 0, 0, 0)),
      FrameError::kBadPose);
  EXPECT_TRUE(processor.blind());
  EXPECT_EQ(processor.frame_cloud().obstacle_count, 0u);
  // And it recovers on the next good frame.
  EXPECT_EQ(processor.process(good, kCamera, kMount, Vector3d::Zero(), kLevel), FrameError::kNone);
  EXPECT_FALSE(processor.blind());
}

TEST(DepthProcessor, BadIntrinsicsOrMountAreSkippedAsBlindFrames) {
  DepthProcessor processor(default_config());
  const msg::DepthImage good =
      synthetic::to_f32_image(std::vector<float>(640 * 480, 5.0f), 640, 480);
  auto with = [&](auto change) {
    msg::CameraIntrinsics k = kCamera;
    msg::CameraMount m = kMount;
    change(k, m);
    return processor.process(good, k, m, Vector3d::Zero(), kLevel);
  };
  using K = msg::CameraIntrinsics;
  using M = msg::CameraMount;
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(with([](K& k, M&) { k.fx_px = 0; }), FrameError::kBadIntrinsics);
  EXPECT_EQ(with([](K& k, M&) { k.fy_px = -320; }), FrameError::kBadIntrinsics);
  EXPECT_EQ(with([&](K& k, M&) { k.fx_px = nan; }), FrameError::kBadIntrinsics);
  EXPECT_EQ(with([&](K& k, M&) { k.fy_px = inf; }), FrameError::kBadIntrinsics);
  EXPECT_EQ(with([&](K& k, M&) { k.cx_px = nan; }), FrameError::kBadIntrinsics);
  EXPECT_EQ(with([&](K& k, M&) { k.cy_px = -inf; }), FrameError::kBadIntrinsics);
  EXPECT_EQ(with([](K& k, M&) { k = K{}; }), FrameError::kBadIntrinsics);          // no camera set
  EXPECT_EQ(with([](K& k, M&) { k.width_px = 63; }), FrameError::kBadIntrinsics);  // < 64 cells
  EXPECT_EQ(with([](K& k, M&) { k.width_px = 4097; }), FrameError::kBadIntrinsics);
  EXPECT_EQ(with([](K& k, M&) { k.height_px = 320; }), FrameError::kWrongSize);  // not the image's
  EXPECT_EQ(with([&](K&, M& m) { m.translation_body_from_camera_m.x() = nan; }),
            FrameError::kBadMount);
  EXPECT_EQ(with([&](K&, M& m) { m.rotation_body_from_camera(0, 0) = nan; }),
            FrameError::kBadMount);
  EXPECT_EQ(with([](K&, M& m) { m.rotation_body_from_camera *= 2; }), FrameError::kBadMount);
  EXPECT_EQ(with([](K&, M& m) { m.rotation_body_from_camera.col(0) *= -1; }),  // a reflection
            FrameError::kBadMount);
  EXPECT_TRUE(processor.blind());
  EXPECT_EQ(processor.frame_cloud().obstacle_count, 0u);
  EXPECT_EQ(processor.process(good, kCamera, kMount, Vector3d::Zero(), kLevel), FrameError::kNone);
  EXPECT_FALSE(processor.blind());
}

// The intrinsics come from each frame: an image rendered with fx = fy = 400 and an
// off-centre principal point, processed with that camera, gives points on the surfaces
// (and the dilation kernel fx = 400 implies); the same image processed as if taken by the
// paper's camera does not. A frame of another size (320 x 240) is taken as it comes.
TEST(DepthProcessor, BackProjectionUsesTheFramesIntrinsics) {
  Scene scene;
  scene.planes.push_back({Vector3d::UnitX(), 8.0});
  scene.poles.push_back({4.0, 1.5, 0.2});
  PerceptionConfig c = default_config();
  c.dilation_kernel_max_px = 99;
  c.speed_mps = 12;
  DepthProcessor processor(c);
  auto worst_distance = [&] {
    double worst = 0;
    for (std::size_t i = 0; i < processor.obstacle_count(); ++i)
      worst =
          std::max(worst, scene.surface_distance(processor.obstacle_points()[i].cast<double>()));
    return worst;
  };
  const msg::CameraIntrinsics long_lens{640, 480, 400.0, 400.0, 300.0, 250.0};
  const auto depth =
      synthetic::render(scene, long_lens, synthetic::camera_at(kMount, Vector3d::Zero()));
  const msg::DepthImage image = synthetic::to_f32_image(depth, 640, 480);

  ASSERT_EQ(processor.process(image, long_lens, kMount, Vector3d::Zero(), kLevel),
            FrameError::kNone);
  ASSERT_EQ(processor.obstacle_count(), 64u * 48u);
  EXPECT_LT(worst_distance(), 2e-4);
  // A corner cell's kept pixel back-projects along ((u - cx) / fx, (v - cy) / fy, 1).
  const Eigen::Vector2i px = processor.kept_pixel(0, 0);
  const Vector3d corner = processor.obstacle_points()[0].cast<double>();  // cell (0, 0) first
  EXPECT_NEAR(corner.y(), -(px.x() - 300.0) / 400.0 * corner.x(), 1e-4);  // body y = -camera x
  EXPECT_NEAR(corner.z(), -(px.y() - 250.0) / 400.0 * corner.x(), 1e-4);  // body z = -camera y
  // Eq. (1): 2 floor(0.5 * 0.2 / (12 * 0.033) * 400 * 64 / 640) + 1 = 21 (17 at fx = 320).
  EXPECT_EQ(processor.kernel_px(), 21);
  EXPECT_EQ(c.dilation_kernel_px(kCamera), 17);

  ASSERT_EQ(processor.process(image, kCamera, kMount, Vector3d::Zero(), kLevel), FrameError::kNone);
  EXPECT_GT(worst_distance(), 0.3) << "the wrong intrinsics misplace the pole's points";
  EXPECT_EQ(processor.kernel_px(), 17);

  const msg::CameraIntrinsics small{320, 240, 160.0, 160.0, 160.0, 120.0};
  const auto small_depth =
      synthetic::render(scene, small, synthetic::camera_at(kMount, Vector3d::Zero()));
  ASSERT_EQ(processor.process(synthetic::to_f32_image(small_depth, 320, 240), small, kMount,
                              Vector3d::Zero(), kLevel),
            FrameError::kNone);
  ASSERT_EQ(processor.obstacle_count(), 64u * 48u);
  EXPECT_LT(worst_distance(), 2e-4);
  EXPECT_EQ(processor.cell_x_begin().back(), 320);
  EXPECT_EQ(processor.cell_y_begin().back(), 240);
}

// The mount comes from each frame: a camera 0.5 m ahead of the body centre sees a wall at
// world x = 6 from a body at the origin; the points lie on it only with that mount.
TEST(DepthProcessor, TheFramesMountPlacesTheCamera) {
  Scene scene;
  scene.planes.push_back({Vector3d::UnitX(), 6.0});
  msg::CameraMount ahead = kMount;
  ahead.translation_body_from_camera_m = Vector3d(0.5, 0, 0);
  const auto depth =
      synthetic::render(scene, kCamera, synthetic::camera_at(ahead, Vector3d::Zero()));
  DepthProcessor processor(default_config());
  ASSERT_EQ(processor.process(synthetic::to_f32_image(depth, 640, 480), kCamera, ahead,
                              Vector3d::Zero(), kLevel),
            FrameError::kNone);
  ASSERT_GT(processor.obstacle_count(), 0u);
  for (std::size_t i = 0; i < processor.obstacle_count(); ++i)
    ASSERT_NEAR(processor.obstacle_points()[i].x(), 6.0, 1e-4);
  EXPECT_TRUE(processor.world_from_camera().translation().isApprox(Vector3d(0.5, 0, 0)));
}

// Frames whose camera changes (focal length, size) and bad frames between them cost no
// allocation: every buffer is sized at construction (rows for max_image_width_px).
TEST(DepthProcessor, FramesOfChangingCamerasAllocateNothing) {
  Scene scene;
  scene.planes.push_back({Vector3d::UnitX(), 8.0});
  scene.poles.push_back({4.0, 0.5, 0.2});
  const msg::CameraIntrinsics long_lens{640, 480, 400.0, 400.0, 300.0, 250.0};
  const msg::CameraIntrinsics small{320, 240, 160.0, 160.0, 160.0, 120.0};
  msg::CameraIntrinsics bad = kCamera;
  bad.fx_px = std::nan("");
  const auto at_origin = synthetic::camera_at(kMount, Vector3d::Zero());
  const msg::DepthImage paper =
      synthetic::to_f32_image(synthetic::render(scene, kCamera, at_origin), 640, 480);
  const msg::DepthImage longer =
      synthetic::to_u16_image(synthetic::render(scene, long_lens, at_origin), 640, 480, 0.001);
  const msg::DepthImage smaller =
      synthetic::to_f32_image(synthetic::render(scene, small, at_origin), 320, 240);
  DepthProcessor processor(default_config());
  const long before = g_allocations.load();
  for (int round = 0; round < 3; ++round) {
    EXPECT_EQ(processor.process(paper, kCamera, kMount, Vector3d::Zero(), kLevel),
              FrameError::kNone);
    EXPECT_EQ(processor.process(longer, long_lens, kMount, Vector3d::Zero(), kLevel),
              FrameError::kNone);
    EXPECT_EQ(processor.process(paper, bad, kMount, Vector3d::Zero(), kLevel),
              FrameError::kBadIntrinsics);
    EXPECT_EQ(processor.process(smaller, small, kMount, Vector3d::Zero(), kLevel),
              FrameError::kNone);
    EXPECT_EQ(processor.process(smaller, kCamera, kMount, Vector3d::Zero(), kLevel),
              FrameError::kWrongSize);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
}

TEST(DepthProcessor, PoseAndExtrinsicsPlaceThePointsInTheWorld) {
  const PerceptionConfig c = default_config();
  // A sphere-free check: a wall at world y = 7 seen by a body at (1, 2, 3) yawed +90 deg
  // (body x = world y): every point has world y = 7.
  Scene scene;
  scene.planes.push_back({Vector3d::UnitY(), 7.0});
  const Eigen::Quaterniond yaw(Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ()));
  Eigen::Isometry3d world_from_body = Eigen::Isometry3d::Identity();
  world_from_body.linear() = yaw.toRotationMatrix();
  world_from_body.translation() = Vector3d(1, 2, 3);
  const auto depth = synthetic::render(scene, kCamera, world_from_body * body_from_camera(kMount));
  DepthProcessor processor(c);
  ASSERT_EQ(processor.process(synthetic::to_f32_image(depth, 640, 480), kCamera, kMount,
                              Vector3d(1, 2, 3), yaw),
            FrameError::kNone);
  ASSERT_EQ(processor.obstacle_count(), 64u * 48u);
  for (std::size_t i = 0; i < processor.obstacle_count(); ++i)
    EXPECT_NEAR(processor.obstacle_points()[i].y(), 7.0, 1e-4);
  EXPECT_TRUE(processor.field_of_view().contains(Vector3d(1, 6, 3)));
  EXPECT_FALSE(processor.field_of_view().contains(Vector3d(1, -1, 3)));
}

}  // namespace
}  // namespace kestrel::perception

namespace kestrel::perception {
namespace {

// Our allocation-free min-filter equals cv::erode (rectangular kernel, replicated border)
// bit for bit, on random depth images with "nothing seen" cells, for kernels from 1 px to
// wider than the image (every doubling depth), from a filter sized for each case and from
// one sized for the largest; an image or kernel beyond the configured sizes is an error.
TEST(MinFilter, EqualsOpenCvErode) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> depth(0.1f, 20.0f), coin(0.0f, 1.0f);
  SquareMinFilter shared(64, 48, 99);
  for (const cv::Size size : {cv::Size(64, 48), cv::Size(7, 5), cv::Size(1, 1), cv::Size(33, 2)}) {
    for (const int k : {1, 3, 5, 7, 9, 15, 17, 33, 99}) {
      cv::Mat src(size, CV_32F), ours(size, CV_32F), theirs;
      for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x)
          src.at<float>(y, x) = coin(rng) < 0.2f ? 180.0f : depth(rng);
      SquareMinFilter filter(size.width, size.height, k);
      filter.apply(src, k, ours);
      cv::erode(src, theirs, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(k, k)),
                cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
      EXPECT_EQ(cv::countNonZero(ours != theirs), 0) << size << " k " << k;
      // One filter sized for the largest image and kernel serves every smaller one.
      cv::Mat shared_out(size, CV_32F);
      shared.apply(src, k, shared_out);
      EXPECT_EQ(cv::countNonZero(shared_out != theirs), 0)
          << size << " k " << k << " (shared filter)";
    }
  }
  // Larger than configured: an error, never a write past the buffers.
  cv::Mat big(49, 64, CV_32F, cv::Scalar(1.0f)), big_out(49, 64, CV_32F);
  EXPECT_THROW(shared.apply(big, 3, big_out), std::invalid_argument);
  cv::Mat small(48, 64, CV_32F, cv::Scalar(1.0f)), small_out(48, 64, CV_32F);
  EXPECT_THROW(shared.apply(small, 101, small_out), std::invalid_argument);
}

// Our Canny against cv::Canny (the reference it replaced: aperture 3, L1 magnitude) on
// images that exercise every branch: noise (all four NMS sectors, ties), blocky steps like
// the dilated depth, smooth ramps (magnitudes at the thresholds), saturated regions, tiny
// and odd sizes (borders everywhere), swapped and fractional thresholds.
cv::Mat test_image(int kind, cv::Size size, std::mt19937& rng) {
  cv::Mat img(size, CV_8U);
  std::uniform_int_distribution<int> byte(0, 255), coin(0, 9);
  const int levels[] = {0, 8, 13, 40, 41, 120, 254, 255};
  const int block = 1 + static_cast<int>(rng() % 6);
  const int base_level = levels[rng() % 8];
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      int v = 0;
      switch (kind) {
        case 0: v = byte(rng); break;                                                      // noise
        case 1: v = levels[((x / block) * 7 + (y / block) * 3 + (rng() % 2)) % 8]; break;  // blocks
        case 2: v = (x * 3 + y * 5 + static_cast<int>(rng() % 3)) % 256; break;            // ramps
        case 3: v = coin(rng) == 0 ? byte(rng) : base_level; break;  // sparse spikes
        default:
          v = ((x - size.width / 2) * (x - size.width / 2) +
               (y - size.height / 2) * (y - size.height / 2)) %
              256;
      }
      img.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(v);
    }
  return img;
}

TEST(Canny8u, EqualsOpenCvCannyOnSyntheticImages) {
  std::mt19937 rng(11);
  const std::pair<double, double> thresholds[] = {{10, 30}, {30, 10},  {0, 0},     {10.5, 30.9},
                                                  {1, 2},   {50, 150}, {100, 100}, {0, 2040}};
  long images = 0, edge_pixels = 0;
  for (const cv::Size size : {cv::Size(64, 48), cv::Size(1, 1), cv::Size(2, 3), cv::Size(7, 5),
                              cv::Size(33, 2), cv::Size(1, 17), cv::Size(640, 480)}) {
    Canny8u canny(size.width, size.height);
    for (int kind = 0; kind < 5; ++kind)
      for (int repeat = 0; repeat < (size.area() > 10000 ? 1 : 20); ++repeat) {
        const cv::Mat src = test_image(kind, size, rng);
        for (const auto& [low, high] : thresholds) {
          cv::Mat ours(size, CV_8U, cv::Scalar(7)), theirs;
          canny.run(src, low, high, ours);
          cv::Canny(src, theirs, low, high, 3, false);
          ASSERT_EQ(cv::countNonZero(ours != theirs), 0)
              << size << " kind " << kind << " repeat " << repeat << " thresholds " << low << ", "
              << high;
          ++images;
          edge_pixels += cv::countNonZero(theirs);
        }
      }
  }
  EXPECT_GT(edge_pixels, images);  // the comparison saw edges, not only empty images
}

// The image the processor Cannys (the dilated depth in 8 bits) on synthetic scenes: its
// Canny output equals cv::Canny with the configured thresholds.
TEST(Canny8u, ProcessorEdgesEqualOpenCvCannyOnSyntheticScenes) {
  const PerceptionConfig c = default_config();
  DepthProcessor processor(c);
  long edge_pixels = 0;
  for (unsigned seed = 0; seed < 12; ++seed) {
    const Rendered r = render_f32(synthetic::forest(seed), c);
    ASSERT_EQ(processor.process(r.image, kCamera, kMount, Vector3d::Zero(), kLevel),
              FrameError::kNone);
    cv::Mat theirs;
    cv::Canny(processor.dilated_8bit(), theirs, c.canny_low, c.canny_high);
    ASSERT_EQ(cv::countNonZero(processor.canny_edges() != theirs), 0) << "forest seed " << seed;
    edge_pixels += cv::countNonZero(theirs);
  }
  EXPECT_GT(edge_pixels, 0);
}

}  // namespace
}  // namespace kestrel::perception

namespace kestrel::perception {
namespace {

// The benchmark's many-keyframe map (the camera turning on the spot in the synthetic
// forest, every heading a keyframe): nearest_obstacles with all its culls (bounding box,
// frustum, range shell) equals brute force over the current frame and the keyframes.
TEST(ObstacleMapQueries, ManyKeyframesEqualBruteForce) {
  PerceptionConfig c = PerceptionConfig::from_params(PerceptionConfig::default_params());
  c.keyframes.th_count = 1;
  DepthProcessor processor(c);
  models::ObstacleMapBuilder builder(c.keyframes, 64 * 48, 64 * 48, 6);
  const auto scene = synthetic::forest(2);
  Handle<models::ObstacleMap> map;
  for (int k = 0; k <= 40; ++k) {
    const Eigen::Quaterniond q(Eigen::AngleAxisd((k - 40) * 2.5 * M_PI / 180.0, Vector3d::UnitZ()));
    Eigen::Isometry3d world_from_body = Eigen::Isometry3d::Identity();
    world_from_body.linear() = q.toRotationMatrix();
    const auto depth =
        synthetic::render(scene, kCamera, world_from_body * body_from_camera(kMount));
    ASSERT_EQ(processor.process(synthetic::to_f32_image(depth, 640, 480), kCamera, kMount,
                                Vector3d::Zero(), q),
              FrameError::kNone);
    map = builder.build(processor.frame_cloud());
    ASSERT_TRUE(map);
  }
  ASSERT_GE(map->keyframe_count(), 30u);
  const auto& current = map->current_frame();
  std::vector<Vector3d> current_points, all_points;
  for (const auto& p : current.cloud.points())
    current_points.push_back(p.cast<float>().cast<double>());
  all_points = current_points;
  for (std::size_t i = 0; i < map->keyframe_count(); ++i)
    if (&map->keyframe(i) != &current)
      for (const auto& p : map->keyframe(i).cloud.points()) all_points.push_back(p.cast<double>());
  auto third_nearest = [](const std::vector<Vector3d>& cloud, const Vector3d& q, double* out) {
    std::vector<double> d;
    for (const auto& p : cloud) d.push_back((p - q).norm());
    std::partial_sort(d.begin(), d.begin() + 3, d.end());
    for (int i = 0; i < 3; ++i) out[i] = d[static_cast<std::size_t>(i)];
  };
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-6, 6), z(-1, 1);
  int keyframes_searched = 0;
  for (int i = 0; i < 300; ++i) {
    const Vector3d q(u(rng), u(rng), z(rng));
    double got[3], current_d[3], expected[3];
    ASSERT_EQ(map->nearest_obstacles(q, 3, nullptr, got), 3);
    third_nearest(current_points, q, current_d);
    const double margin = current.fov.inside_margin(q);
    const bool all = margin < 0 || current_d[2] > margin;
    keyframes_searched += all;
    if (all) third_nearest(all_points, q, expected);
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(got[j], all ? expected[j] : current_d[j], 1e-5) << q.transpose();
  }
  EXPECT_GT(keyframes_searched, 100);
}

}  // namespace
}  // namespace kestrel::perception
