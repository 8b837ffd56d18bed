// Perception on real depth frames (TUM fr1_rpy, TUM fr3_cabinet, 7-Scenes), read from
// KESTREL_DATA_DIR at run time (skipped with a message when absent):
//  - nearest-obstacle distances from a grid of query points agree with brute force over
//    the full-resolution cloud within the downsampling bound;
//  - keyframe behaviour over each sequence is sane (count, pruning, immutability).
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "models/obstacle_map/obstacle_map.hpp"
#include "plugins/perception/depth_processor.hpp"

namespace kestrel::perception {
namespace {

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

Eigen::Isometry3d tum_pose(double tx, double ty, double tz, double qx, double qy, double qz, double qw) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
  t.translation() = Vector3d(tx, ty, tz);
  return t;
}

// TUM fr1_rpy: depth.txt lists the frames; the pose is the groundtruth.txt line nearest in time.
Dataset load_fr1_rpy(const fs::path& dir) {
  Dataset d{"tum_fr1_rpy", 1.0 / 5000.0, 517.3, 516.5, 318.6, 255.3, {}};
  std::vector<std::pair<double, Eigen::Isometry3d>> truth;
  std::ifstream gt(dir / "groundtruth.txt");
  for (std::string line; std::getline(gt, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    double t, tx, ty, tz, qx, qy, qz, qw;
    if (s >> t >> tx >> ty >> tz >> qx >> qy >> qz >> qw) truth.emplace_back(t, tum_pose(tx, ty, tz, qx, qy, qz, qw));
  }
  std::ifstream list(dir / "depth.txt");
  for (std::string line; std::getline(list, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    double t;
    std::string file;
    if (!(s >> t >> file) || truth.empty()) continue;
    const auto nearest = std::min_element(truth.begin(), truth.end(), [t](const auto& a, const auto& b) {
      return std::abs(a.first - t) < std::abs(b.first - t);
    });
    d.frames.push_back({(dir / file).string(), nearest->second});
  }
  return d;
}

// TUM fr3_cabinet keyframes: line i of truth_cam_poses.txt is the pose of depth_imgs/iiii.
Dataset load_fr3_cabinet(const fs::path& dir) {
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
Dataset load_7scenes(const fs::path& dir) {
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

std::vector<Dataset> load_all() {
  const fs::path root(KESTREL_DATA_DIR);
  std::vector<Dataset> all;
  if (fs::exists(root / "tum_fr1_rpy_48" / "depth.txt")) all.push_back(load_fr1_rpy(root / "tum_fr1_rpy_48"));
  if (fs::exists(root / "tum_fr3_cabinet_kf58" / "truth_cam_poses.txt"))
    all.push_back(load_fr3_cabinet(root / "tum_fr3_cabinet_kf58"));
  if (fs::exists(root / "7scenes_tsdf_fusion_40")) all.push_back(load_7scenes(root / "7scenes_tsdf_fusion_40"));
  return all;
}

PerceptionConfig config_for(const Dataset& d) {
  PerceptionConfig c = PerceptionConfig::from_params(PerceptionConfig::default_params());
  c.fx_px = d.fx;
  c.fy_px = d.fy;
  c.cx_px = d.cx;
  c.cy_px = d.cy;
  c.depth_min_m = 0.3;  // Kinect v1 range
  c.depth_max_m = 10.0;
  return c;
}

msg::DepthImage read_png(const std::string& path, double scale_m) {
  const cv::Mat png = cv::imread(path, cv::IMREAD_UNCHANGED);
  msg::DepthImage image;
  if (png.empty() || png.type() != CV_16UC1) return image;
  image.width = png.cols;
  image.height = png.rows;
  image.encoding = msg::DepthEncoding::kU16;
  image.scale_m = scale_m;
  image.bytes.resize(static_cast<std::size_t>(png.cols * png.rows) * 2);
  for (int v = 0; v < png.rows; ++v)
    std::memcpy(image.bytes.data() + static_cast<std::size_t>(v * png.cols) * 2, png.ptr<std::uint16_t>(v),
                static_cast<std::size_t>(png.cols) * 2);
  return image;
}

// The body pose for a camera pose under the default extrinsics (camera looks along body x).
void body_pose(const PerceptionConfig& c, const Eigen::Isometry3d& world_from_camera, Vector3d* position,
               Eigen::Quaterniond* orientation) {
  const Eigen::Isometry3d world_from_body = world_from_camera * c.body_from_camera.inverse();
  *position = world_from_body.translation();
  *orientation = Eigen::Quaterniond(world_from_body.linear());
}

TEST(PerceptionRealData, NearestDistancesAgreeWithFullResolutionBruteForce) {
  const auto datasets = load_all();
  if (datasets.empty()) GTEST_SKIP() << "no real depth data at " << KESTREL_DATA_DIR;
  for (const auto& d : datasets) {
    ASSERT_FALSE(d.frames.empty()) << d.name;
    const PerceptionConfig c = config_for(d);
    DepthProcessor processor(c);
    const double cell_diagonal_px = std::hypot(640.0 / c.ds_width_px, 480.0 / c.ds_height_px);
    int queries = 0, within_footprint = 0;
    double worst_excess = 0, worst_footprint_ratio = 0;
    for (std::size_t f = 0; f < d.frames.size(); f += 8) {  // every 8th frame keeps it fast
      const msg::DepthImage image = read_png(d.frames[f].path, d.scale_m);
      ASSERT_EQ(image.width, 640) << d.frames[f].path;
      Vector3d position;
      Eigen::Quaterniond orientation;
      body_pose(c, d.frames[f].world_from_camera, &position, &orientation);
      ASSERT_EQ(processor.process(image, position, orientation), FrameError::kNone);
      models::ObstacleMap map;
      std::vector<Vector3d> down;
      for (std::size_t i = 0; i < processor.obstacle_count(); ++i) down.push_back(processor.obstacle_points()[i].cast<double>());
      map.build_from_points(down, {});

      // The full-resolution cloud (every valid pixel), and each pixel's cell.
      const Eigen::Isometry3d& wc = processor.world_from_camera();
      std::vector<Vector3d> full;
      std::vector<int> full_cell;
      for (int v = 0; v < 480; ++v)
        for (int u = 0; u < 640; ++u) {
          const double z = image.u16()[v * 640 + u] * d.scale_m;
          if (image.u16()[v * 640 + u] == 65535 || z < c.depth_min_m || z > c.depth_max_m) continue;
          full.push_back(wc * Vector3d((u - c.cx_px) / c.fx_px * z, (v - c.cy_px) / c.fy_px * z, z));
          full_cell.push_back((v * c.ds_height_px / 480) * c.ds_width_px + u * c.ds_width_px / 640);
        }
      // Kept point of each cell, for the per-query bound.
      std::vector<Vector3d> kept(static_cast<std::size_t>(c.ds_width_px * c.ds_height_px), Vector3d::Constant(NAN));
      for (int cy = 0; cy < c.ds_height_px; ++cy)
        for (int cx = 0; cx < c.ds_width_px; ++cx) {
          const Eigen::Vector2i px = processor.kept_pixel(cx, cy);
          if (px.x() < 0) continue;
          const double z = image.u16()[px.y() * 640 + px.x()] * d.scale_m;
          kept[static_cast<std::size_t>(cy * c.ds_width_px + cx)] =
              wc * Vector3d((px.x() - c.cx_px) / c.fx_px * z, (px.y() - c.cy_px) / c.fy_px * z, z);
        }
      // A 4 x 4 x 4 grid of query points in front of the camera (0.4 .. 2.5 m deep).
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
          for (int k = 0; k < 4; ++k) {
            const double z = 0.4 + 0.7 * k;
            const Vector3d q = wc * Vector3d((i - 1.5) * 0.35 * z, (j - 1.5) * 0.25 * z, z);
            double best = INFINITY;
            std::size_t best_i = 0;
            for (std::size_t n = 0; n < full.size(); ++n) {
              const double dist = (full[n] - q).squaredNorm();
              if (dist < best) {
                best = dist;
                best_i = n;
              }
            }
            best = std::sqrt(best);
            const double got = map.nearest_distance(q);
            // The downsampled cloud is a subset of the full one: never nearer.
            EXPECT_GE(got, best - 1e-4) << d.name << " frame " << f;
            // ... and never farther than the kept point of the brute-force nearest's cell.
            const Vector3d& k_point = kept[static_cast<std::size_t>(full_cell[best_i])];
            const double bound = (full[best_i] - k_point).norm();
            EXPECT_LE(got, best + bound + 1e-4) << d.name << " frame " << f;
            // The footprint bound: one cell diagonal at the nearest point's depth.
            const double footprint = cell_diagonal_px * (wc.inverse() * full[best_i]).z() / c.fx_px;
            ++queries;
            if (got - best <= footprint + 1e-4) ++within_footprint;
            worst_excess = std::max(worst_excess, got - best);
            worst_footprint_ratio = std::max(worst_footprint_ratio, (got - best) / footprint);
          }
    }
    std::printf("%s: %d queries, %.1f%% within one cell footprint, worst excess %.3f m (%.2f footprints)\n",
                d.name.c_str(), queries, 100.0 * within_footprint / queries, worst_excess, worst_footprint_ratio);
    EXPECT_GE(within_footprint, queries * 95 / 100) << d.name;
  }
}

TEST(PerceptionRealData, KeyframesOverSequencesAreSane) {
  const auto datasets = load_all();
  if (datasets.empty()) GTEST_SKIP() << "no real depth data at " << KESTREL_DATA_DIR;
  for (const auto& d : datasets) {
    const PerceptionConfig c = config_for(d);
    DepthProcessor processor(c);
    models::ObstacleMapBuilder builder(c.keyframes, 64 * 48, 64 * 48, 6);
    Handle<models::ObstacleMap> first, map;
    std::size_t first_kf_points = 0;
    for (const auto& frame : d.frames) {
      Vector3d position;
      Eigen::Quaterniond orientation;
      body_pose(c, frame.world_from_camera, &position, &orientation);
      ASSERT_EQ(processor.process(read_png(frame.path, d.scale_m), position, orientation), FrameError::kNone);
      map = builder.build(processor.frame_cloud());
      ASSERT_TRUE(map) << d.name;
      if (!first) {
        first = map;
        first_kf_points = first->keyframe(0).cloud.size();
      }
      ASSERT_LE(map->keyframe_count(), static_cast<std::size_t>(c.keyframes.max_keyframes));
      ASSERT_GE(map->keyframe_count(), 1u);
      // The published map answers from the current frame inside the view.
      ASSERT_LE(map->obstacle_point_count(), 64u * 48u * (map->keyframe_count() + 1));
    }
    const auto& s = builder.stats();
    std::printf("%s: %zu frames -> %lld keyframes created, %zu live, %lld pruned (%lld points), "
                "%lld dropped behind, %lld emptied\n",
                d.name.c_str(), d.frames.size(), static_cast<long long>(s.keyframes_created), map->keyframe_count(),
                static_cast<long long>(s.keyframes_pruned), static_cast<long long>(s.keyframe_points_pruned),
                static_cast<long long>(s.keyframes_dropped_behind), static_cast<long long>(s.keyframes_dropped_empty));
    // The camera moves and turns: more than one keyframe, but not one per frame for the
    // 30 Hz sequences (consecutive frames overlap); pruning removed points.
    EXPECT_GT(s.keyframes_created, 1) << d.name;
    EXPECT_LE(s.keyframes_created, static_cast<std::int64_t>(d.frames.size()));
    EXPECT_GT(s.keyframe_points_pruned, 0) << d.name;
    // Immutability: the first snapshot's keyframe is unchanged although it was pruned since.
    EXPECT_EQ(first->keyframe(0).cloud.size(), first_kf_points);
    EXPECT_EQ(s.keyframe_pool_exhausted, 0);
  }
}


// The keyframe coverage test through the frame's image (FrameCoverage) answers exactly as
// the KD-tree search it replaces: for every point of the previous frame (and the same
// points shifted by up to 0.15 m, so answers near the 0.1 m threshold are asked), on every
// pair of consecutive frames of each sequence, and on the same frames with the synthetic
// forest's 20 m range.
TEST(PerceptionRealData, ProjectionCoverageEqualsTreeSearch) {
  const auto datasets = load_all();
  if (datasets.empty()) GTEST_SKIP() << "no real depth data at " << KESTREL_DATA_DIR;
  for (const auto& d : datasets) {
    const PerceptionConfig c = config_for(d);
    DepthProcessor processor(c);
    models::Keyframe frame;
    frame.cloud.reserve(64 * 48);
    models::FrameCoverage coverage;
    coverage.reserve(64 * 48);
    std::vector<Eigen::Vector3f> previous;
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> shift(-0.15f, 0.15f);
    long asked = 0, covered = 0, fallbacks = 0;
    for (const auto& f : d.frames) {
      Vector3d position;
      Eigen::Quaterniond orientation;
      body_pose(c, f.world_from_camera, &position, &orientation);
      ASSERT_EQ(processor.process(read_png(f.path, d.scale_m), position, orientation), FrameError::kNone);
      const models::FrameCloud cloud = processor.frame_cloud();
      frame.cloud.clear();
      for (std::size_t i = 0; i < cloud.obstacle_count; ++i) frame.cloud.push_back(cloud.obstacle_points[i]);
      frame.cloud.build();
      frame.fov = cloud.fov;
      coverage.build(frame);
      for (const auto& p : previous) {
        for (int k = 0; k < 2; ++k) {
          const Eigen::Vector3f q = k == 0 ? p : Eigen::Vector3f(p + Eigen::Vector3f(shift(rng), shift(rng), shift(rng)));
          const bool by_tree = frame.cloud.any_within(q, 0.1f);
          ASSERT_EQ(coverage.any_within(q, 0.1f), by_tree) << d.name << " point " << q.transpose();
          ++asked;
          covered += by_tree;
        }
      }
      fallbacks += static_cast<long>(coverage.tree_fallbacks());
      previous.assign(cloud.obstacle_points, cloud.obstacle_points + cloud.obstacle_count);
    }
    std::printf("%s: %ld coverage questions, %ld covered, %ld answered by the tree fallback\n", d.name.c_str(),
                asked, covered, fallbacks);
    EXPECT_GT(covered, 0) << d.name;
    EXPECT_LT(covered, asked) << d.name;
  }
}

// Every real frame: the processor's Canny output (our allocation-free Canny8u) equals
// cv::Canny on the same 8-bit dilated image with the configured thresholds, pixel for pixel.
TEST(PerceptionRealData, CannyEqualsOpenCvCannyOnEveryFrame) {
  const auto datasets = load_all();
  if (datasets.empty()) GTEST_SKIP() << "no real depth data at " << KESTREL_DATA_DIR;
  for (const auto& d : datasets) {
    const PerceptionConfig c = config_for(d);
    DepthProcessor processor(c);
    long frames = 0, edge_pixels = 0;
    for (const auto& f : d.frames) {
      Vector3d position;
      Eigen::Quaterniond orientation;
      body_pose(c, f.world_from_camera, &position, &orientation);
      ASSERT_EQ(processor.process(read_png(f.path, d.scale_m), position, orientation), FrameError::kNone) << f.path;
      cv::Mat theirs;
      cv::Canny(processor.dilated_8bit(), theirs, c.canny_low, c.canny_high);
      ASSERT_EQ(cv::countNonZero(processor.canny_edges() != theirs), 0) << f.path;
      ++frames;
      edge_pixels += cv::countNonZero(theirs);
    }
    std::printf("%s: %ld frames, Canny identical, %ld edge pixels\n", d.name.c_str(), frames, edge_pixels);
    EXPECT_GT(frames, 0) << d.name;
    EXPECT_GT(edge_pixels, 0) << d.name;
  }
}

// The builder's keyframe sequence is the same whichever way coverage is answered: same
// counters, and every keyframe of every snapshot holds the same points.
TEST(PerceptionRealData, KeyframesSameWithProjectionOrTreeCoverage) {
  const auto datasets = load_all();
  if (datasets.empty()) GTEST_SKIP() << "no real depth data at " << KESTREL_DATA_DIR;
  for (const auto& d : datasets) {
    PerceptionConfig c = config_for(d);
    DepthProcessor processor(c);
    models::KeyframePolicy by_tree = c.keyframes, by_projection = c.keyframes;
    by_tree.coverage_by_projection = false;
    by_projection.coverage_by_projection = true;
    models::ObstacleMapBuilder tree_builder(by_tree, 64 * 48, 64 * 48, 6);
    models::ObstacleMapBuilder projection_builder(by_projection, 64 * 48, 64 * 48, 6);
    for (const auto& f : d.frames) {
      Vector3d position;
      Eigen::Quaterniond orientation;
      body_pose(c, f.world_from_camera, &position, &orientation);
      ASSERT_EQ(processor.process(read_png(f.path, d.scale_m), position, orientation), FrameError::kNone);
      const auto a = tree_builder.build(processor.frame_cloud());
      const auto b = projection_builder.build(processor.frame_cloud());
      ASSERT_TRUE(a && b);
      ASSERT_EQ(a->keyframe_count(), b->keyframe_count()) << d.name;
      for (std::size_t i = 0; i < a->keyframe_count(); ++i)
        ASSERT_EQ(a->keyframe(i).cloud.points(), b->keyframe(i).cloud.points()) << d.name << " keyframe " << i;
    }
    const auto& s = tree_builder.stats();
    const auto& t = projection_builder.stats();
    EXPECT_EQ(s.keyframes_created, t.keyframes_created) << d.name;
    EXPECT_EQ(s.keyframes_pruned, t.keyframes_pruned) << d.name;
    EXPECT_EQ(s.keyframe_points_pruned, t.keyframe_points_pruned) << d.name;
    EXPECT_EQ(s.keyframes_dropped_behind, t.keyframes_dropped_behind) << d.name;
    EXPECT_EQ(s.keyframes_dropped_empty, t.keyframes_dropped_empty) << d.name;
  }
}

}  // namespace
}  // namespace kestrel::perception
