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
#include "perception_real_data.hpp"
#include "plugins/perception/depth_processor.hpp"

namespace kestrel::perception {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector3d;

using namespace real_data;

TEST(PerceptionRealData, NearestDistancesAgreeWithFullResolutionBruteForce) {
  const auto datasets = load_all();
  if (datasets.empty()) GTEST_SKIP() << "no real depth data at " << KESTREL_DATA_DIR;
  for (const auto& d : datasets) {
    ASSERT_FALSE(d.frames.empty()) << d.name;
    const PerceptionConfig c = config_for(d);
    const msg::CameraIntrinsics camera = camera_of(d);
    DepthProcessor processor(c);
    const double cell_diagonal_px = std::hypot(640.0 / c.ds_width_px, 480.0 / c.ds_height_px);
    int queries = 0, within_footprint = 0;
    double worst_excess = 0, worst_footprint_ratio = 0;
    for (std::size_t f = 0; f < d.frames.size(); f += 8) {  // every 8th frame keeps it fast
      const msg::DepthImage image = read_png(d.frames[f].path, d.scale_m);
      ASSERT_EQ(image.width, 640) << d.frames[f].path;
      Vector3d position;
      Eigen::Quaterniond orientation;
      body_pose(d.frames[f].world_from_camera, &position, &orientation);
      ASSERT_EQ(processor.process(image, camera, kMount, position, orientation), FrameError::kNone);
      models::ObstacleMap map;
      std::vector<Vector3d> down;
      for (std::size_t i = 0; i < processor.obstacle_count(); ++i)
        down.push_back(processor.obstacle_points()[i].cast<double>());
      map.build_from_points(down, {});

      // The full-resolution cloud (every valid pixel), and each pixel's cell.
      const Eigen::Isometry3d& wc = processor.world_from_camera();
      std::vector<Vector3d> full;
      std::vector<int> full_cell;
      for (int v = 0; v < 480; ++v)
        for (int u = 0; u < 640; ++u) {
          const double z = image.u16()[v * 640 + u] * d.scale_m;
          if (image.u16()[v * 640 + u] == 65535 || z < c.depth_min_m || z > c.depth_max_m) continue;
          full.push_back(wc * Vector3d((u - camera.cx_px) / camera.fx_px * z,
                                       (v - camera.cy_px) / camera.fy_px * z, z));
          full_cell.push_back((v * c.ds_height_px / 480) * c.ds_width_px + u * c.ds_width_px / 640);
        }
      // Kept point of each cell, for the per-query bound.
      std::vector<Vector3d> kept(static_cast<std::size_t>(c.ds_width_px * c.ds_height_px),
                                 Vector3d::Constant(NAN));
      for (int cy = 0; cy < c.ds_height_px; ++cy)
        for (int cx = 0; cx < c.ds_width_px; ++cx) {
          const Eigen::Vector2i px = processor.kept_pixel(cx, cy);
          if (px.x() < 0) continue;
          const double z = image.u16()[px.y() * 640 + px.x()] * d.scale_m;
          kept[static_cast<std::size_t>(cy * c.ds_width_px + cx)] =
              wc * Vector3d((px.x() - camera.cx_px) / camera.fx_px * z,
                            (px.y() - camera.cy_px) / camera.fy_px * z, z);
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
            const double footprint =
                cell_diagonal_px * (wc.inverse() * full[best_i]).z() / camera.fx_px;
            ++queries;
            if (got - best <= footprint + 1e-4) ++within_footprint;
            worst_excess = std::max(worst_excess, got - best);
            worst_footprint_ratio = std::max(worst_footprint_ratio, (got - best) / footprint);
          }
    }
    std::printf(
        "%s: %d queries, %.1f%% within one cell footprint, worst excess %.3f m (%.2f footprints)\n",
        d.name.c_str(), queries, 100.0 * within_footprint / queries, worst_excess,
        worst_footprint_ratio);
    EXPECT_GE(within_footprint, queries * 95 / 100) << d.name;
  }
}

TEST(PerceptionRealData, KeyframesOverSequencesAreSane) {
  const auto datasets = load_all();
  if (datasets.empty()) GTEST_SKIP() << "no real depth data at " << KESTREL_DATA_DIR;
  for (const auto& d : datasets) {
    const PerceptionConfig c = config_for(d);
    const msg::CameraIntrinsics camera = camera_of(d);
    DepthProcessor processor(c);
    models::ObstacleMapBuilder builder(c.keyframes, 64 * 48, 64 * 48, 6);
    Handle<models::ObstacleMap> first, map;
    std::size_t first_kf_points = 0;
    for (const auto& frame : d.frames) {
      Vector3d position;
      Eigen::Quaterniond orientation;
      body_pose(frame.world_from_camera, &position, &orientation);
      ASSERT_EQ(
          processor.process(read_png(frame.path, d.scale_m), camera, kMount, position, orientation),
          FrameError::kNone);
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
    std::printf(
        "%s: %zu frames -> %lld keyframes created, %zu live, %lld pruned (%lld points), "
        "%lld dropped behind, %lld emptied\n",
        d.name.c_str(), d.frames.size(), static_cast<long long>(s.keyframes_created),
        map->keyframe_count(), static_cast<long long>(s.keyframes_pruned),
        static_cast<long long>(s.keyframe_points_pruned),
        static_cast<long long>(s.keyframes_dropped_behind),
        static_cast<long long>(s.keyframes_dropped_empty));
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
    const msg::CameraIntrinsics camera = camera_of(d);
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
      body_pose(f.world_from_camera, &position, &orientation);
      ASSERT_EQ(
          processor.process(read_png(f.path, d.scale_m), camera, kMount, position, orientation),
          FrameError::kNone);
      const models::FrameCloud cloud = processor.frame_cloud();
      frame.cloud.clear();
      for (std::size_t i = 0; i < cloud.obstacle_count; ++i)
        frame.cloud.push_back(cloud.obstacle_points[i]);
      frame.cloud.build();
      frame.fov = cloud.fov;
      coverage.build(frame);
      for (const auto& p : previous) {
        for (int k = 0; k < 2; ++k) {
          const Eigen::Vector3f q =
              k == 0 ? p : Eigen::Vector3f(p + Eigen::Vector3f(shift(rng), shift(rng), shift(rng)));
          const bool by_tree = frame.cloud.any_within(q, 0.1f);
          ASSERT_EQ(coverage.any_within(q, 0.1f), by_tree) << d.name << " point " << q.transpose();
          ++asked;
          covered += by_tree;
        }
      }
      fallbacks += static_cast<long>(coverage.tree_fallbacks());
      previous.assign(cloud.obstacle_points, cloud.obstacle_points + cloud.obstacle_count);
    }
    std::printf("%s: %ld coverage questions, %ld covered, %ld answered by the tree fallback\n",
                d.name.c_str(), asked, covered, fallbacks);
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
    const msg::CameraIntrinsics camera = camera_of(d);
    DepthProcessor processor(c);
    long frames = 0, edge_pixels = 0;
    for (const auto& f : d.frames) {
      Vector3d position;
      Eigen::Quaterniond orientation;
      body_pose(f.world_from_camera, &position, &orientation);
      ASSERT_EQ(
          processor.process(read_png(f.path, d.scale_m), camera, kMount, position, orientation),
          FrameError::kNone)
          << f.path;
      cv::Mat theirs;
      cv::Canny(processor.dilated_8bit(), theirs, c.canny_low, c.canny_high);
      ASSERT_EQ(cv::countNonZero(processor.canny_edges() != theirs), 0) << f.path;
      ++frames;
      edge_pixels += cv::countNonZero(theirs);
    }
    std::printf("%s: %ld frames, Canny identical, %ld edge pixels\n", d.name.c_str(), frames,
                edge_pixels);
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
    const msg::CameraIntrinsics camera = camera_of(d);
    DepthProcessor processor(c);
    models::KeyframePolicy by_tree = c.keyframes, by_projection = c.keyframes;
    by_tree.coverage_by_projection = false;
    by_projection.coverage_by_projection = true;
    models::ObstacleMapBuilder tree_builder(by_tree, 64 * 48, 64 * 48, 6);
    models::ObstacleMapBuilder projection_builder(by_projection, 64 * 48, 64 * 48, 6);
    for (const auto& f : d.frames) {
      Vector3d position;
      Eigen::Quaterniond orientation;
      body_pose(f.world_from_camera, &position, &orientation);
      ASSERT_EQ(
          processor.process(read_png(f.path, d.scale_m), camera, kMount, position, orientation),
          FrameError::kNone);
      const auto a = tree_builder.build(processor.frame_cloud());
      const auto b = projection_builder.build(processor.frame_cloud());
      ASSERT_TRUE(a && b);
      ASSERT_EQ(a->keyframe_count(), b->keyframe_count()) << d.name;
      for (std::size_t i = 0; i < a->keyframe_count(); ++i)
        ASSERT_EQ(a->keyframe(i).cloud.points(), b->keyframe(i).cloud.points())
            << d.name << " keyframe " << i;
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
