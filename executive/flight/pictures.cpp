#include "executive/flight/pictures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "executive/base/error.hpp"
#include "executive/flight/png_writer.hpp"

namespace kestrel::flight {
namespace {

using Vec2 = Eigen::Vector2d;
using Project = std::function<Vec2(const Eigen::Vector3d&)>;

const cv::Scalar kBackground(255, 255, 255);
const cv::Scalar kGrid(232, 232, 232);
const cv::Scalar kObstacleFill(150, 150, 150);
const cv::Scalar kObstacleEdge(90, 90, 90);
const cv::Scalar kHorizon(200, 60, 200);
const cv::Scalar kStart(40, 160, 40);
const cv::Scalar kGoal(40, 40, 220);
const cv::Scalar kContact(0, 0, 255);
const cv::Scalar kText(30, 30, 30);

// Points on the surface of a convex primitive; their projected convex hull is its
// silhouette in any parallel view.
std::vector<Eigen::Vector3d> silhouette_points(const models::Shape& shape) {
  std::vector<Eigen::Vector3d> pts;
  const auto ring = [&](const Eigen::Vector3d& c, const Eigen::Vector3d& axis, double r) {
    Eigen::Vector3d u = axis.unitOrthogonal(), w = axis.cross(u).normalized();
    for (int i = 0; i < 24; ++i) {
      const double a = 2 * M_PI * i / 24;
      pts.push_back(c + r * (std::cos(a) * u + std::sin(a) * w));
    }
  };
  const auto ball = [&](const Eigen::Vector3d& c, double r) {
    ring(c, Eigen::Vector3d::UnitZ(), r);
    ring(c, Eigen::Vector3d::UnitX(), r);
    ring(c, Eigen::Vector3d::UnitY(), r);
  };
  if (const auto* c = std::get_if<models::Cylinder>(&shape)) {
    const Eigen::Vector3d axis = c->axis.normalized();
    ring(c->center - 0.5 * c->height_m * axis, axis, c->radius_m);
    ring(c->center + 0.5 * c->height_m * axis, axis, c->radius_m);
  } else if (const auto* b = std::get_if<models::Box>(&shape)) {
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d corner(i & 1 ? 0.5 : -0.5, i & 2 ? 0.5 : -0.5, i & 4 ? 0.5 : -0.5);
      pts.push_back(b->center + b->orientation * corner.cwiseProduct(b->size_m));
    }
  } else if (const auto* s = std::get_if<models::Sphere>(&shape)) {
    ball(s->center, s->radius_m);
  } else if (const auto* k = std::get_if<models::Capsule>(&shape)) {
    ball(k->a, k->radius_m);
    ball(k->b, k->radius_m);
  }
  return pts;
}

// A picture frame: world rectangle [lo, hi] (view coordinates, metres) onto pixels,
// with the view's vertical axis pointing up in the image.
struct Canvas {
  cv::Mat image;
  Vec2 lo, hi;
  double px_per_m = 1.0;
  int top = 40;  // room for the title
  cv::Point to_px(const Vec2& v) const {
    return cv::Point(static_cast<int>(std::lround((v.x() - lo.x()) * px_per_m)),
                     top + static_cast<int>(std::lround((hi.y() - v.y()) * px_per_m)));
  }
  double plot_height_px() const { return (hi.y() - lo.y()) * px_per_m; }
};

Canvas make_canvas(Vec2 lo, Vec2 hi, int long_side_px, double max_px_per_m,
                   int min_plot_height_px) {
  Canvas c;
  const Vec2 extent = (hi - lo).cwiseMax(Vec2(1, 1));
  c.px_per_m = std::min(max_px_per_m, long_side_px / std::max(extent.x(), extent.y()));
  // Short plots (a side view of a flat flight) get room above and below.
  const double min_height_m = min_plot_height_px / c.px_per_m;
  if (extent.y() < min_height_m) {
    const double pad = 0.5 * (min_height_m - extent.y());
    lo.y() -= pad;
    hi.y() += pad;
  }
  c.lo = lo;
  c.hi = hi;
  const int width = static_cast<int>(std::ceil((hi.x() - lo.x()) * c.px_per_m));
  const int height = static_cast<int>(std::ceil((hi.y() - lo.y()) * c.px_per_m)) + c.top + 70;
  c.image = cv::Mat(height, std::max(width, 420), CV_8UC3, kBackground);
  return c;
}

void draw_grid(Canvas& c, const char* x_label, const char* y_label, bool lines) {
  const auto step_for = [](double span) {
    return span > 120 ? 20.0 : span > 40 ? 10.0 : span > 15 ? 5.0 : 1.0;
  };
  const double step = step_for(c.hi.x() - c.lo.x());
  const double y_step = step_for(c.hi.y() - c.lo.y());
  const int bottom = c.top + static_cast<int>(c.plot_height_px());
  for (double x = std::ceil(c.lo.x() / step) * step; x <= c.hi.x(); x += step) {
    const int u = c.to_px(Vec2(x, 0)).x;
    if (lines) {
      cv::line(c.image, {u, c.top}, {u, bottom}, kGrid, 1);
      continue;
    }
    char label[32];
    std::snprintf(label, sizeof label, "%g", x + 0.0);  // no "-0"
    cv::putText(c.image, label, {u + 2, bottom + 14}, cv::FONT_HERSHEY_SIMPLEX, 0.4, kText, 1,
                cv::LINE_AA);
  }
  for (double y = std::ceil(c.lo.y() / y_step) * y_step; y <= c.hi.y(); y += y_step) {
    const int v = c.to_px(Vec2(0, y)).y;
    if (lines) {
      cv::line(c.image, {0, v}, {c.image.cols, v}, kGrid, 1);
      continue;
    }
    char label[32];
    std::snprintf(label, sizeof label, "%g", y + 0.0);
    cv::putText(c.image, label, {2, v - 2}, cv::FONT_HERSHEY_SIMPLEX, 0.4, kText, 1, cv::LINE_AA);
  }
  if (lines) return;
  char axes[96];
  std::snprintf(axes, sizeof axes, "%s / %s [m], grid %g / %g m", x_label, y_label, step, y_step);
  cv::putText(c.image, axes, {c.image.cols - 330, bottom + 30}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              kText, 1, cv::LINE_AA);
}

void draw_obstacles(Canvas& c, const models::Scene& scene, const Project& project,
                    const std::function<bool(const models::Shape&)>& keep) {
  for (const auto& obstacle : scene.obstacles) {
    if (!keep(obstacle.shape)) continue;
    if (const auto* mesh = std::get_if<models::TriangleMesh>(&obstacle.shape)) {
      for (const auto& tri : mesh->triangles) {
        std::vector<cv::Point> poly;
        for (int i = 0; i < 3; ++i)
          poly.push_back(c.to_px(project(mesh->vertices[static_cast<std::size_t>(tri[i])])));
        cv::fillConvexPoly(c.image, poly, kObstacleFill, cv::LINE_AA);
      }
      continue;
    }
    std::vector<cv::Point> pts, hull;
    for (const auto& p : silhouette_points(obstacle.shape)) pts.push_back(c.to_px(project(p)));
    if (pts.empty()) continue;
    cv::convexHull(pts, hull);
    cv::fillConvexPoly(c.image, hull, kObstacleFill, cv::LINE_AA);
    cv::polylines(c.image, hull, true, kObstacleEdge, 1, cv::LINE_AA);
  }
}

cv::Scalar speed_colour(double speed, double max_speed) {
  static const cv::Mat lut = [] {
    cv::Mat ramp(1, 256, CV_8UC1);
    for (int i = 0; i < 256; ++i) ramp.at<std::uint8_t>(0, i) = static_cast<std::uint8_t>(i);
    cv::Mat coloured;
    cv::applyColorMap(ramp, coloured, cv::COLORMAP_JET);
    return coloured;
  }();
  const int i = std::clamp(static_cast<int>(std::lround(255.0 * speed / max_speed)), 0, 255);
  const auto bgr = lut.at<cv::Vec3b>(0, i);
  return cv::Scalar(bgr[0], bgr[1], bgr[2]);
}

void draw_flight(Canvas& c, const std::vector<TrajectorySample>& trajectory,
                 const std::vector<HorizonPath>& horizons, const models::Scene& scene,
                 const FlightPictureMarks& marks, const Project& project, double max_speed,
                 bool goal_ring) {
  for (const auto& h : horizons) {
    std::vector<cv::Point> line;
    for (const auto& p : h.position_m) line.push_back(c.to_px(project(p)));
    cv::polylines(c.image, line, false, kHorizon, 1, cv::LINE_AA);
  }
  for (std::size_t i = 1; i < trajectory.size(); ++i) {
    const double speed = trajectory[i].velocity_mps.norm();
    cv::line(c.image, c.to_px(project(trajectory[i - 1].position_m)),
             c.to_px(project(trajectory[i].position_m)), speed_colour(speed, max_speed), 2,
             cv::LINE_AA);
  }
  cv::circle(c.image, c.to_px(project(scene.start)), 6, kStart, cv::FILLED, cv::LINE_AA);
  cv::circle(c.image, c.to_px(project(scene.goal)), 6, kGoal, cv::FILLED, cv::LINE_AA);
  if (goal_ring)
    cv::circle(c.image, c.to_px(project(scene.goal)),
               static_cast<int>(marks.success_radius_m * c.px_per_m), kGoal, 1, cv::LINE_AA);
  if (marks.contact_m) {
    const cv::Point p = c.to_px(project(*marks.contact_m));
    cv::drawMarker(c.image, p, kContact, cv::MARKER_TILTED_CROSS, 18, 3, cv::LINE_AA);
    cv::circle(c.image, p, 12, kContact, 2, cv::LINE_AA);
  }
}

// Clears the title band and the legend band (obstacles outside the plot spill there).
void clear_bands(Canvas& c) {
  const int bottom = c.top + static_cast<int>(std::ceil(c.plot_height_px()));
  cv::rectangle(c.image, cv::Rect(0, 0, c.image.cols, c.top), kBackground, cv::FILLED);
  cv::rectangle(c.image, cv::Rect(0, bottom + 1, c.image.cols, c.image.rows - bottom - 1),
                kBackground, cv::FILLED);
  cv::line(c.image, {0, bottom}, {c.image.cols, bottom}, cv::Scalar(120, 120, 120), 1);
}

void draw_legend(Canvas& c, double max_speed, bool has_contact) {
  const int y = c.image.rows - 28;
  const int x0 = 10, width = 200;
  for (int i = 0; i < width; ++i)
    cv::line(c.image, {x0 + i, y}, {x0 + i, y + 12},
             speed_colour(max_speed * i / (width - 1), max_speed), 1);
  char label[64];
  std::snprintf(label, sizeof label, "speed 0 .. %.1f m/s", max_speed);
  cv::putText(c.image, label, {x0, y - 4}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kText, 1, cv::LINE_AA);
  int x = x0 + width + 20;
  cv::circle(c.image, {x, y + 6}, 5, kStart, cv::FILLED, cv::LINE_AA);
  cv::putText(c.image, "start", {x + 9, y + 11}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kText, 1,
              cv::LINE_AA);
  x += 60;
  cv::circle(c.image, {x, y + 6}, 5, kGoal, cv::FILLED, cv::LINE_AA);
  cv::putText(c.image, "goal", {x + 9, y + 11}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kText, 1,
              cv::LINE_AA);
  x += 55;
  cv::line(c.image, {x - 6, y + 6}, {x + 8, y + 6}, kHorizon, 1, cv::LINE_AA);
  cv::putText(c.image, "predicted horizon", {x + 12, y + 11}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kText,
              1, cv::LINE_AA);
  if (has_contact) {
    x += 150;
    cv::drawMarker(c.image, {x, y + 6}, kContact, cv::MARKER_TILTED_CROSS, 10, 2);
    cv::putText(c.image, "contact", {x + 9, y + 11}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kText, 1,
                cv::LINE_AA);
  }
}

}  // namespace

FlightPicturePaths draw_flight_pictures(const models::Scene& scene,
                                        const std::vector<TrajectorySample>& trajectory,
                                        const std::vector<HorizonPath>& horizons,
                                        const FlightPictureMarks& marks,
                                        const std::string& out_dir) {
  double max_speed = 1.0;
  for (const auto& s : trajectory) max_speed = std::max(max_speed, s.velocity_mps.norm());

  // The region of interest: start, goal (with its ring), the flight and its horizons.
  Eigen::AlignedBox3d region(scene.start);
  region.extend(scene.goal);
  for (const auto& s : trajectory) region.extend(s.position_m);
  for (const auto& h : horizons)
    for (const auto& p : h.position_m) region.extend(p);
  // At least 10 m either side of the start -> goal line: the obstacles the flight saw.
  {
    Eigen::Vector3d side(-(scene.goal - scene.start).y(), (scene.goal - scene.start).x(), 0);
    side = side.norm() > 1e-9 ? side.normalized() : Eigen::Vector3d::UnitY();
    for (const Eigen::Vector3d& p : {scene.start, scene.goal})
      for (double s : {-10.0, 10.0}) region.extend(p + s * side);
  }

  // Along-track axis for the side view: horizontal start -> goal direction.
  Eigen::Vector3d along = scene.goal - scene.start;
  along.z() = 0;
  along = along.norm() > 1e-9 ? along.normalized() : Eigen::Vector3d::UnitX();
  const Project top_view = [](const Eigen::Vector3d& p) { return Vec2(p.x(), p.y()); };
  const Project side_view = [&](const Eigen::Vector3d& p) {
    return Vec2((p - scene.start).dot(along), p.z());
  };

  FlightPicturePaths paths{out_dir + "/topdown.png", out_dir + "/side.png"};
  {
    const double margin = marks.success_radius_m + 2.0;
    Canvas c =
        make_canvas(Vec2(region.min().x() - margin, region.min().y() - margin),
                    Vec2(region.max().x() + margin, region.max().y() + margin), 1400, 40.0, 300);
    draw_grid(c, "x", "y", true);
    draw_obstacles(c, scene, top_view, [](const models::Shape&) { return true; });
    draw_flight(c, trajectory, horizons, scene, marks, top_view, max_speed, true);
    clear_bands(c);
    draw_grid(c, "x", "y", false);
    cv::putText(c.image, marks.title + " (top view)", {10, 26}, cv::FONT_HERSHEY_SIMPLEX, 0.6,
                kText, 1, cv::LINE_AA);
    draw_legend(c, max_speed, marks.contact_m.has_value());
    write_png(c.image, paths.topdown);
  }
  {
    // Only obstacles near the flown path in the top view: the side view would otherwise
    // be a wall of every tree in the forest.
    const double band_m = 2.0;
    const auto near_path = [&](const models::Shape& shape) {
      const Eigen::AlignedBox3d box = models::bounding_box(shape);
      for (std::size_t i = 0; i < trajectory.size(); i += 10) {
        const Eigen::Vector3d& p = trajectory[i].position_m;
        const double dx = std::max({box.min().x() - p.x(), 0.0, p.x() - box.max().x()});
        const double dy = std::max({box.min().y() - p.y(), 0.0, p.y() - box.max().y()});
        if (std::hypot(dx, dy) < band_m) return true;
      }
      return false;
    };
    double lo_s = std::min(0.0, side_view(region.min()).x()),
           hi_s = (scene.goal - scene.start).dot(along);
    for (const auto& s : trajectory) {
      lo_s = std::min(lo_s, side_view(s.position_m).x());
      hi_s = std::max(hi_s, side_view(s.position_m).x());
    }
    const double z_lo =
        std::min(scene.ground_plane ? scene.ground_z_m : region.min().z(), region.min().z()) - 0.5;
    const double z_hi = std::max(region.max().z(), z_lo + 4.0) + 1.0;
    Canvas c = make_canvas(Vec2(lo_s - 3, z_lo), Vec2(hi_s + 3, z_hi), 1400, 40.0, 240);
    draw_grid(c, "along start->goal", "z", true);
    draw_obstacles(c, scene, side_view, near_path);
    if (scene.ground_plane) {
      const int v = c.to_px(Vec2(0, scene.ground_z_m)).y;
      cv::line(c.image, {0, v}, {c.image.cols, v}, cv::Scalar(60, 110, 60), 2);
    }
    draw_flight(c, trajectory, horizons, scene, marks, side_view, max_speed, false);
    clear_bands(c);
    draw_grid(c, "along start->goal", "z", false);
    cv::putText(c.image, marks.title + " (side view, obstacles within 2 m of the path)", {10, 26},
                cv::FONT_HERSHEY_SIMPLEX, 0.6, kText, 1, cv::LINE_AA);
    draw_legend(c, max_speed, marks.contact_m.has_value());
    write_png(c.image, paths.side);
  }
  return paths;
}

}  // namespace kestrel::flight
