#include "executive/flight/pictures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <opencv2/imgproc.hpp>

#include "executive/base/error.hpp"
#include "executive/base/json.hpp"
#include "executive/base/params.hpp"
#include "executive/flight/png_writer.hpp"
#include "executive/flight/viridis.hpp"

extern const char kestrel_flight_pictures_yaml[];

namespace kestrel::flight {
namespace {

using Vec2 = Eigen::Vector2d;
using Project = std::function<Vec2(const Eigen::Vector3d&)>;

const cv::Scalar kBackground(255, 255, 255);
const cv::Scalar kGrid(232, 232, 232);
const cv::Scalar kCorridor(250, 244, 238);  // the side view's corridor, in the top view
const cv::Scalar kObstacleFill(150, 150, 150);
const cv::Scalar kObstacleEdge(90, 90, 90);
const cv::Scalar kNamedObstacle(0, 90, 200);  // outline of an inset's obstacle
const cv::Scalar kHorizon(200, 60, 200);
const cv::Scalar kPathEdge(70, 70, 70);
const cv::Scalar kStart(40, 160, 40);
const cv::Scalar kGoal(40, 40, 220);
const cv::Scalar kContact(0, 0, 255);
const cv::Scalar kEscape(0, 140, 255);
const cv::Scalar kEscapeText(0, 90, 190);  // the escapes' reasons: darker, to read on white
const cv::Scalar kInsetFrame(40, 40, 40);
const cv::Scalar kText(30, 30, 30);
const cv::Scalar kGround(60, 110, 60);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

void text(cv::Mat& image, const std::string& s, cv::Point at, double scale = 0.45,
          const cv::Scalar& colour = kText) {
  cv::putText(image, s, at, kFont, scale, colour, 1, cv::LINE_AA);
}

std::string format(const char* f, double a) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a);
  return buf;
}

cv::Scalar speed_colour(double speed, double max_speed) {
  const auto rgb = viridis_rgb(speed / max_speed);
  return cv::Scalar(rgb[2], rgb[1], rgb[0]);
}

// A rectangle of the view (metres) drawn into `area` of an image, vertical axis up.
struct Frame {
  Vec2 lo, hi;
  double px_per_m = 1.0;
  cv::Rect area;
  // Pixel in the area's own coordinates (draw into image(area): OpenCV clips there).
  cv::Point local(const Vec2& v) const {
    return {static_cast<int>(std::lround((v.x() - lo.x()) * px_per_m)),
            static_cast<int>(std::lround((hi.y() - v.y()) * px_per_m))};
  }
  cv::Point global(const Vec2& v) const { return local(v) + area.tl(); }
};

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

// Top view: every obstacle's silhouette (mesh: its triangles); `named` outlined.
void draw_obstacles_top(cv::Mat& roi, const Frame& f, const models::Scene& scene,
                        const std::vector<int>& named) {
  const Project top = [](const Eigen::Vector3d& p) { return Vec2(p.x(), p.y()); };
  for (std::size_t i = 0; i < scene.obstacles.size(); ++i) {
    const auto& shape = scene.obstacles[i].shape;
    const bool is_named = std::find(named.begin(), named.end(), static_cast<int>(i)) != named.end();
    if (const auto* mesh = std::get_if<models::TriangleMesh>(&shape)) {
      for (const auto& tri : mesh->triangles) {
        std::vector<cv::Point> poly;
        for (int k = 0; k < 3; ++k)
          poly.push_back(f.local(top(mesh->vertices[static_cast<std::size_t>(tri[k])])));
        cv::fillConvexPoly(roi, poly, kObstacleFill, cv::LINE_AA);
        if (is_named) cv::polylines(roi, poly, true, kNamedObstacle, 1, cv::LINE_AA);
      }
      continue;
    }
    std::vector<cv::Point> pts, hull;
    for (const auto& p : silhouette_points(shape)) pts.push_back(f.local(top(p)));
    if (pts.empty()) continue;
    cv::convexHull(pts, hull);
    cv::fillConvexPoly(roi, hull, kObstacleFill, cv::LINE_AA);
    cv::polylines(roi, hull, true, is_named ? kNamedObstacle : kObstacleEdge, is_named ? 2 : 1,
                  cv::LINE_AA);
  }
}

// The horizontal distance of every place to the flown path, on a grid: what lies in the
// vehicle's corridor.
class Corridor {
 public:
  Corridor(const std::vector<TrajectorySample>& trajectory, double half_width_m)
      : half_width_m_(half_width_m) {
    if (trajectory.empty()) return;
    Eigen::Vector2d lo = trajectory[0].position_m.head<2>(), hi = lo;
    for (const auto& s : trajectory) {
      lo = lo.cwiseMin(s.position_m.head<2>());
      hi = hi.cwiseMax(s.position_m.head<2>());
    }
    const double pad = half_width_m + 0.5;
    lo -= Vec2(pad, pad);
    hi += Vec2(pad, pad);
    // 5 cm cells, coarser for a track too long to grid at that (at most 4000 cells a side).
    cell_m_ = std::max(0.05, std::max(hi.x() - lo.x(), hi.y() - lo.y()) / 4000.0);
    origin_ = lo;
    const int cols = static_cast<int>(std::ceil((hi.x() - lo.x()) / cell_m_)) + 1;
    const int rows = static_cast<int>(std::ceil((hi.y() - lo.y()) / cell_m_)) + 1;
    cv::Mat free(rows, cols, CV_8UC1, cv::Scalar(255));
    cv::Point last(-1, -1);
    for (const auto& s : trajectory) {
      const cv::Point c = cell(s.position_m.head<2>());
      if (last.x >= 0) cv::line(free, last, c, cv::Scalar(0), 1, cv::LINE_8);
      free.at<std::uint8_t>(c) = 0;
      last = c;
    }
    cv::distanceTransform(free, distance_cells_, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) {
        const double d = distance_cells_.at<float>(r, c) * cell_m_;
        if (d <= half_width_m_)
          cells_.push_back({origin_ + Vec2((c + 0.5) * cell_m_, (r + 0.5) * cell_m_), d});
      }
  }

  struct Cell {
    Vec2 centre;
    double distance_m;
  };
  const std::vector<Cell>& cells() const { return cells_; }
  double cell_m() const { return cell_m_; }
  double half_width_m() const { return half_width_m_; }
  // Horizontal distance to the path (+inf outside the grid).
  double distance(const Vec2& p) const {
    if (distance_cells_.empty()) return INFINITY;
    const cv::Point c = cell(p);
    if (c.x < 0 || c.y < 0 || c.x >= distance_cells_.cols || c.y >= distance_cells_.rows)
      return INFINITY;
    return distance_cells_.at<float>(c) * cell_m_;
  }

 private:
  cv::Point cell(const Vec2& p) const {
    return {static_cast<int>(std::floor((p.x() - origin_.x()) / cell_m_)),
            static_cast<int>(std::floor((p.y() - origin_.y()) / cell_m_))};
  }
  double half_width_m_;
  double cell_m_ = 0.05;
  Vec2 origin_ = Vec2::Zero();
  cv::Mat distance_cells_;  // CV_32F, in cells
  std::vector<Cell> cells_;
};

// Grey of an obstacle part at `distance_m` from the path: darker the nearer.
std::uint8_t corridor_grey(double distance_m, double half_width_m) {
  const double t = std::clamp(distance_m / std::max(half_width_m, 1e-9), 0.0, 1.0);
  return static_cast<std::uint8_t>(std::lround(95 + 115 * t));
}

void paint_min(cv::Mat& roi, int u, int v0, int v1, std::uint8_t grey) {
  if (u < 0 || u >= roi.cols) return;
  if (v0 > v1) std::swap(v0, v1);
  v0 = std::max(v0, 0);
  v1 = std::min(v1, roi.rows - 1);
  for (int v = v0; v <= v1; ++v) {
    auto& px = roi.at<cv::Vec3b>(v, u);
    for (int k = 0; k < 3; ++k) px[k] = std::min(px[k], grey);
  }
}

// Side view: the parts of the obstacles inside the corridor, seen along the horizontal
// normal of the axis. Each corridor cell (subdivided to the frame's pixel size) is a
// vertical line; the solid stretches of it are found by marching with the exact distance
// (a point at distance d > 0 has no solid within d), and painted.
void draw_obstacles_side(cv::Mat& roi, const Frame& f, const models::Scene& scene,
                         const Corridor& corridor, const SideAxis& axis) {
  const Vec2 origin = axis.origin.head<2>(), along = axis.along.head<2>();
  const double step_m = 0.7 / f.px_per_m;
  const int sub = std::max(1, static_cast<int>(std::ceil(corridor.cell_m() / step_m)));
  const double sub_m = corridor.cell_m() / sub;
  for (const auto& obstacle : scene.obstacles) {
    const Eigen::AlignedBox3d box = models::bounding_box(obstacle.shape);
    const double z0 = std::max(box.min().z(), f.lo.y()), z1 = std::min(box.max().z(), f.hi.y());
    if (z0 > z1) continue;
    if (const auto* mesh = std::get_if<models::TriangleMesh>(&obstacle.shape)) {
      // A mesh is a surface: its points in the corridor.
      for (const auto& tri : mesh->triangles) {
        const Eigen::Vector3d& a = mesh->vertices[static_cast<std::size_t>(tri[0])];
        const Eigen::Vector3d& b = mesh->vertices[static_cast<std::size_t>(tri[1])];
        const Eigen::Vector3d& c = mesh->vertices[static_cast<std::size_t>(tri[2])];
        const double edge = std::max({(b - a).norm(), (c - a).norm(), (c - b).norm()});
        const int n = std::clamp(static_cast<int>(std::ceil(edge / step_m)), 1, 400);
        for (int i = 0; i <= n; ++i)
          for (int j = 0; i + j <= n; ++j) {
            const Eigen::Vector3d p = a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n);
            const double d = corridor.distance(p.head<2>());
            if (d > corridor.half_width_m()) continue;
            const cv::Point px = f.local(Vec2((p.head<2>() - origin).dot(along), p.z()));
            paint_min(roi, px.x, px.y, px.y, corridor_grey(d, corridor.half_width_m()));
          }
      }
      continue;
    }
    const double half = 0.5 * corridor.cell_m();
    for (const auto& cell : corridor.cells()) {
      if (cell.centre.x() + half < box.min().x() || cell.centre.x() - half > box.max().x() ||
          cell.centre.y() + half < box.min().y() || cell.centre.y() - half > box.max().y())
        continue;
      const std::uint8_t grey = corridor_grey(cell.distance_m, corridor.half_width_m());
      for (int i = 0; i < sub; ++i)
        for (int j = 0; j < sub; ++j) {
          const Vec2 q =
              cell.centre - Vec2(half, half) + Vec2((i + 0.5) * sub_m, (j + 0.5) * sub_m);
          const double s = (q - origin).dot(along);
          const int u = f.local(Vec2(s, 0)).x;
          if (u < 0 || u >= roi.cols) continue;
          for (double z = z0; z <= z1;) {
            const double d =
                models::distance_to_shape(obstacle.shape, Eigen::Vector3d(q.x(), q.y(), z));
            if (d < 0) {
              const double top = std::min(z - d, z1);
              paint_min(roi, u, f.local(Vec2(s, z)).y, f.local(Vec2(s, top)).y, grey);
              z = std::max(top, z + step_m);
            } else {
              z += std::max(d, step_m);
            }
          }
        }
    }
  }
}

void draw_grid_lines(cv::Mat& roi, const Frame& f, double step_x, double step_y) {
  for (double x = std::ceil(f.lo.x() / step_x) * step_x; x <= f.hi.x(); x += step_x) {
    const int u = f.local(Vec2(x, 0)).x;
    cv::line(roi, {u, 0}, {u, roi.rows}, kGrid, 1);
  }
  for (double y = std::ceil(f.lo.y() / step_y) * step_y; y <= f.hi.y(); y += step_y) {
    const int v = f.local(Vec2(0, y)).y;
    cv::line(roi, {0, v}, {roi.cols, v}, kGrid, 1);
  }
}

double grid_step(double span) {
  return span > 120 ? 20.0 : span > 40 ? 10.0 : span > 15 ? 5.0 : 1.0;
}

// Tick labels below the plot (x) and inside its left edge (y), and the axes' names.
void draw_ticks(cv::Mat& image, const Frame& f, const std::string& x_label,
                const std::string& y_label) {
  const double sx = grid_step(f.hi.x() - f.lo.x()), sy = grid_step(f.hi.y() - f.lo.y());
  const int bottom = f.area.y + f.area.height;
  for (double x = std::ceil(f.lo.x() / sx) * sx; x <= f.hi.x(); x += sx)
    text(image, format("%g", x + 0.0), {f.global(Vec2(x, 0)).x + 2, bottom + 14}, 0.4);
  for (double y = std::ceil(f.lo.y() / sy) * sy; y <= f.hi.y(); y += sy) {
    const int v = f.global(Vec2(0, y)).y;
    if (v > f.area.y + 12) text(image, format("%g", y + 0.0), {f.area.x + 2, v - 2}, 0.4);
  }
  char axes[160];
  std::snprintf(axes, sizeof axes, "%s / %s [m], grid %g / %g m", x_label.c_str(), y_label.c_str(),
                sx, sy);
  int base = 0;
  const int w = cv::getTextSize(axes, kFont, 0.45, 1, &base).width;
  text(image, axes, {f.area.x + f.area.width - w - 4, bottom + 30});
  cv::rectangle(image, f.area, cv::Scalar(120, 120, 120), 1);
}

std::size_t sample_at(const std::vector<TrajectorySample>& t, double t_s) {
  const auto it = std::lower_bound(t.begin(), t.end(), t_s,
                                   [](const TrajectorySample& s, double v) { return s.t_s < v; });
  return it == t.end() ? t.size() - 1 : static_cast<std::size_t>(it - t.begin());
}

// The escapes' back-off paths: a wide band under the flown path.
void draw_escape_paths(cv::Mat& roi, const Frame& f, const FlightPictureMarks& marks,
                       const std::vector<TrajectorySample>& t, const Project& project) {
  if (t.empty()) return;
  for (std::size_t e = 0; e < marks.escapes.size(); ++e) {
    if (marks.escapes[e].phase != "back_off") continue;
    const double end_s = e + 1 < marks.escapes.size() ? marks.escapes[e + 1].t_s : t.back().t_s;
    std::vector<cv::Point> line;
    for (std::size_t i = sample_at(t, marks.escapes[e].t_s); i < t.size() && t[i].t_s <= end_s; ++i)
      line.push_back(f.local(project(t[i].position_m)));
    cv::polylines(roi, line, false, kEscape, 7, cv::LINE_AA);
  }
}

void draw_escape_marks(cv::Mat& roi, const Frame& f, const FlightPictureMarks& marks,
                       const std::vector<TrajectorySample>& t, const Project& project) {
  if (t.empty()) return;
  for (std::size_t e = 0; e < marks.escapes.size(); ++e) {
    const cv::Point p = f.local(project(t[sample_at(t, marks.escapes[e].t_s)].position_m));
    if (marks.escapes[e].phase == "no_passage")
      cv::drawMarker(roi, p, kEscape, cv::MARKER_TILTED_CROSS, 14, 3, cv::LINE_AA);
    else
      cv::drawMarker(roi, p, kEscape, cv::MARKER_DIAMOND, 12, 2, cv::LINE_AA);
    text(roi, "E" + std::to_string(e + 1), p + cv::Point(7, -6), 0.45, kEscape);
  }
}

double max_speed_of(const std::vector<TrajectorySample>& t) {
  double m = 1.0;
  for (const auto& s : t) m = std::max(m, s.velocity_mps.norm());
  return m;
}

void draw_path(cv::Mat& roi, const Frame& f, const std::vector<TrajectorySample>& trajectory,
               const std::vector<HorizonPath>& horizons, const Project& project, double max_speed,
               int width) {
  for (const auto& h : horizons) {
    std::vector<cv::Point> line;
    for (const auto& p : h.position_m) line.push_back(f.local(project(p)));
    cv::polylines(roi, line, false, kHorizon, 1, cv::LINE_AA);
  }
  // A dark edge keeps the light end of the map (yellow) readable on white.
  std::vector<cv::Point> edge;
  for (const auto& s : trajectory) edge.push_back(f.local(project(s.position_m)));
  cv::polylines(roi, edge, false, kPathEdge, width + 2, cv::LINE_AA);
  for (std::size_t i = 1; i < trajectory.size(); ++i)
    cv::line(roi, f.local(project(trajectory[i - 1].position_m)),
             f.local(project(trajectory[i].position_m)),
             speed_colour(trajectory[i].velocity_mps.norm(), max_speed), width, cv::LINE_AA);
}

void draw_course(cv::Mat& roi, const Frame& f, const models::Scene& scene,
                 const FlightPictureMarks& marks, const Project& project, bool goal_ring) {
  if (!marks.course) return;
  cv::circle(roi, f.local(project(scene.start)), 6, kStart, cv::FILLED, cv::LINE_AA);
  cv::circle(roi, f.local(project(scene.goal)), 6, kGoal, cv::FILLED, cv::LINE_AA);
  if (goal_ring)
    cv::circle(roi, f.local(project(scene.goal)),
               static_cast<int>(marks.success_radius_m * f.px_per_m), kGoal, 1, cv::LINE_AA);
}

void draw_contacts(cv::Mat& roi, const Frame& f, const FlightPictureMarks& marks,
                   const Project& project) {
  for (const auto& focus : marks.focus) {
    if (focus.kind != PictureFocus::Kind::kContact) continue;
    const cv::Point p = f.local(project(focus.position_m));
    cv::drawMarker(roi, p, kContact, cv::MARKER_TILTED_CROSS, 18, 3, cv::LINE_AA);
    cv::circle(roi, p, 12, kContact, 2, cv::LINE_AA);
  }
}

// The speed colour bar with its range and unit, and the markers' legend.
cv::Rect draw_legend(cv::Mat& image, int y, double max_speed, const FlightPictureMarks& marks) {
  const cv::Rect bar(10, y + 18, 300, 14);
  for (int i = 0; i < bar.width; ++i)
    cv::line(image, {bar.x + i, bar.y}, {bar.x + i, bar.y + bar.height - 1},
             speed_colour(max_speed * i / (bar.width - 1), max_speed), 1);
  text(image, "speed [m/s] (viridis), 0 .. " + format("%.1f", max_speed), {bar.x, y + 12});
  const double tick = max_speed > 10 ? 5.0 : max_speed > 4 ? 2.0 : 1.0;
  for (double v = 0; v <= max_speed + 1e-9; v += tick) {
    const int u = bar.x + static_cast<int>(std::lround(v / max_speed * (bar.width - 1)));
    cv::line(image, {u, bar.y + bar.height}, {u, bar.y + bar.height + 4}, kText, 1);
    text(image, format("%g", v), {u - 4, bar.y + bar.height + 16}, 0.4);
  }
  int x = bar.x + bar.width + 30;
  const int cy = bar.y + 7;
  const auto entry = [&](const std::string& label, const std::function<void(cv::Point)>& icon) {
    icon({x, cy});
    text(image, label, {x + 10, cy + 5});
    int base = 0;
    x += 22 + cv::getTextSize(label, kFont, 0.45, 1, &base).width;
  };
  if (marks.course) {
    entry("start", [&](cv::Point p) { cv::circle(image, p, 5, kStart, cv::FILLED, cv::LINE_AA); });
    entry("goal", [&](cv::Point p) { cv::circle(image, p, 5, kGoal, cv::FILLED, cv::LINE_AA); });
    entry("predicted horizon", [&](cv::Point p) {
      cv::line(image, p - cv::Point(6, 0), p + cv::Point(6, 0), kHorizon, 1, cv::LINE_AA);
    });
  }
  if (!marks.escapes.empty())
    entry("escape (band: back-off)", [&](cv::Point p) {
      cv::drawMarker(image, p, kEscape, cv::MARKER_DIAMOND, 10, 2, cv::LINE_AA);
    });
  for (const auto& focus : marks.focus)
    if (focus.kind == PictureFocus::Kind::kContact) {
      entry("contact", [&](cv::Point p) {
        cv::drawMarker(image, p, kContact, cv::MARKER_TILTED_CROSS, 10, 2);
      });
      break;
    }
  if (!marks.focus.empty())
    entry("inset", [&](cv::Point p) {
      cv::rectangle(image, p - cv::Point(5, 5), p + cv::Point(5, 5), kInsetFrame, 1);
    });
  return bar;
}

std::vector<std::string> inset_caption(const PictureFocus& focus, int number, double span_m) {
  const bool contact = focus.kind == PictureFocus::Kind::kContact;
  return {std::to_string(number) + (contact ? " contact" : " closest approach") +
              format(" (inset %g m wide)", span_m),
          focus.obstacle,
          std::string(contact ? "depth " : "clearance ") + format("%+.3f m", focus.clearance_m) +
              format(", t = %.3f s", focus.t_s)};
}

// The layout shared by both views: title, plot, tick band, legend, escapes, insets.
struct ViewLayout {
  int width = 0, height = 0;
  cv::Rect plot;
  int legend_y = 0, escapes_y = 0, insets_y = 0;
  std::vector<cv::Rect> insets;
};

constexpr int kCaptionPx = 60;  // three caption lines under an inset

ViewLayout layout_view(int plot_w, int plot_h, const FlightPictureMarks& marks,
                       const PictureSettings& s) {
  ViewLayout l;
  const int pad = 10;
  const int inset_step = s.inset_size_px + 20;
  const int n = static_cast<int>(marks.focus.size());
  l.width = std::max({plot_w + 2 * pad, 900, n > 0 ? inset_step + 2 * pad : 0});
  l.plot = cv::Rect(pad, 40, plot_w, plot_h);
  l.legend_y = l.plot.y + plot_h + 36;
  l.escapes_y = l.legend_y + 58;
  l.insets_y = l.escapes_y + 18 * static_cast<int>(marks.escapes.size()) + 8;
  const int per_row = std::max(1, (l.width - 2 * pad + 20) / inset_step);
  for (int i = 0; i < n; ++i)
    l.insets.emplace_back(pad + (i % per_row) * inset_step,
                          l.insets_y + (i / per_row) * (s.inset_size_px + kCaptionPx),
                          s.inset_size_px, s.inset_size_px);
  const int rows = (n + per_row - 1) / per_row;
  l.height =
      l.insets_y + rows * (s.inset_size_px + kCaptionPx) + (marks.contacts_not_shown ? 20 : 0) + 6;
  return l;
}

Frame plot_frame(Vec2 lo, Vec2 hi, const PictureSettings& s, int min_plot_height_px) {
  Frame f;
  const Vec2 extent = (hi - lo).cwiseMax(Vec2(1, 1));
  f.px_per_m = std::min(s.max_px_per_m, s.long_side_px / std::max(extent.x(), extent.y()));
  const double min_height_m = min_plot_height_px / f.px_per_m;
  if (extent.y() < min_height_m) {  // a flat flight's side view: room above and below
    const double pad = 0.5 * (min_height_m - extent.y());
    lo.y() -= pad;
    hi.y() += pad;
  }
  f.lo = lo;
  f.hi = hi;
  f.area = cv::Rect(0, 0, static_cast<int>(std::ceil((hi.x() - lo.x()) * f.px_per_m)),
                    static_cast<int>(std::ceil((hi.y() - lo.y()) * f.px_per_m)));
  return f;
}

// One whole view: `draw_scene(roi, frame)` draws the obstacles (and ground) of a frame.
FlightView draw_view(const std::string& title, const std::string& subtitle, Frame main,
                     const std::string& x_label, const std::string& y_label,
                     const models::Scene& scene, const std::vector<TrajectorySample>& trajectory,
                     const std::vector<HorizonPath>& horizons, const FlightPictureMarks& marks,
                     const Project& project, bool goal_ring,
                     const std::function<void(cv::Mat&, const Frame&)>& draw_scene,
                     const std::function<void(cv::Mat&, const Frame&)>& draw_underlay,
                     const PictureSettings& s) {
  const ViewLayout l = layout_view(main.area.width, main.area.height, marks, s);
  FlightView view;
  view.image = cv::Mat(l.height, l.width, CV_8UC3, kBackground);
  main.area = l.plot;
  view.plot = l.plot;
  view.lo = main.lo;
  view.hi = main.hi;
  view.px_per_m = main.px_per_m;
  view.max_speed_mps = max_speed_of(trajectory);

  const auto draw_content = [&](cv::Mat& roi, const Frame& f, int path_width, bool with_horizons) {
    const double sx = f.area.width < 400 ? 1.0 : grid_step(f.hi.x() - f.lo.x());
    const double sy = f.area.width < 400 ? 1.0 : grid_step(f.hi.y() - f.lo.y());
    draw_grid_lines(roi, f, sx, sy);
    if (draw_underlay) draw_underlay(roi, f);
    draw_scene(roi, f);
    draw_escape_paths(roi, f, marks, trajectory, project);
    draw_path(roi, f, trajectory, with_horizons ? horizons : std::vector<HorizonPath>{}, project,
              view.max_speed_mps, path_width);
    draw_course(roi, f, scene, marks, project, goal_ring);
    draw_escape_marks(roi, f, marks, trajectory, project);
  };

  cv::Mat roi = view.image(main.area);
  draw_content(roi, main, 2, true);
  draw_contacts(roi, main, marks, project);

  // The insets and their frames on the plot.
  std::vector<cv::Point> frame_labels;
  for (std::size_t k = 0; k < marks.focus.size(); ++k) {
    const PictureFocus& focus = marks.focus[k];
    const Vec2 c = project(focus.position_m);
    Frame inset;
    inset.px_per_m = s.inset_size_px / s.inset_span_m;
    inset.lo = c - Vec2(0.5 * s.inset_span_m, 0.5 * s.inset_span_m);
    inset.hi = c + Vec2(0.5 * s.inset_span_m, 0.5 * s.inset_span_m);
    inset.area = l.insets[k];
    cv::Mat iroi = view.image(inset.area);
    draw_content(iroi, inset, 3, false);
    // The body at the instant and the clearance to the obstacle's nearest point.
    const cv::Point body = inset.local(c);
    const bool contact = focus.kind == PictureFocus::Kind::kContact;
    cv::line(iroi, body, inset.local(project(focus.obstacle_point_m)), contact ? kContact : kText,
             1, cv::LINE_AA);
    cv::circle(iroi, body,
               std::max(2, static_cast<int>(std::lround(marks.vehicle_radius_m * inset.px_per_m))),
               contact ? kContact : kText, 2, cv::LINE_AA);
    cv::rectangle(view.image, inset.area, kInsetFrame, 2);
    const std::string number = std::to_string(k + 1);
    cv::rectangle(view.image, cv::Rect(inset.area.x, inset.area.y, 18, 18), kInsetFrame,
                  cv::FILLED);
    text(view.image, number, inset.area.tl() + cv::Point(4, 14), 0.45, kBackground);
    const auto caption = inset_caption(focus, static_cast<int>(k + 1), s.inset_span_m);
    for (std::size_t line = 0; line < caption.size(); ++line)
      text(view.image, caption[line],
           {inset.area.x, inset.area.y + inset.area.height + 16 + 15 * static_cast<int>(line)},
           0.4);
    view.insets.push_back(inset.area);
    // Its frame on the plot, numbered.
    const cv::Rect frame(main.global(Vec2(inset.lo.x(), inset.hi.y())),
                         main.global(Vec2(inset.hi.x(), inset.lo.y())));
    cv::Mat plot_roi = view.image(main.area);
    cv::rectangle(plot_roi, frame - main.area.tl(), kInsetFrame, 1);
    // Frames of nearby insets coincide: their numbers go side by side.
    cv::Point label = frame.tl() - main.area.tl() + cv::Point(2, -3);
    for (bool moved = true; moved;) {
      moved = false;
      for (const cv::Point& other : frame_labels)
        if (std::abs(other.x - label.x) < 12 && std::abs(other.y - label.y) < 12) {
          label.x = other.x + 12;
          moved = true;
        }
    }
    frame_labels.push_back(label);
    text(plot_roi, number, label, 0.45, kInsetFrame);
    view.inset_frames.push_back(frame);
  }
  if (marks.contacts_not_shown > 0)
    text(view.image,
         "and " + std::to_string(marks.contacts_not_shown) +
             " more contacts (max_insets, executive/flight/pictures.yaml)",
         {10, l.height - 10});

  text(view.image, title, {10, 18}, 0.55);
  text(view.image, subtitle, {10, 34}, 0.42);
  draw_ticks(view.image, main, x_label, y_label);
  view.colour_bar = draw_legend(view.image, l.legend_y, view.max_speed_mps, marks);
  for (std::size_t e = 0; e < marks.escapes.size(); ++e) {
    const auto& m = marks.escapes[e];
    text(view.image,
         "E" + std::to_string(e + 1) + format(" t = %.2f s ", m.t_s) + m.phase + ": " + m.reason,
         {10, l.escapes_y + 18 * static_cast<int>(e)}, 0.4, kEscapeText);
  }
  return view;
}

Eigen::Vector3d nearest_point(const models::Scene& scene, int index, const Eigen::Vector3d& p) {
  if (index < 0) return Eigen::Vector3d(p.x(), p.y(), scene.ground_z_m);
  const auto& shape = scene.obstacles[static_cast<std::size_t>(index)].shape;
  // p minus its distance along the distance's gradient (central differences).
  const double h = 1e-5;
  Eigen::Vector3d g;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e[k] = h;
    g[k] = (models::distance_to_shape(shape, p + e) - models::distance_to_shape(shape, p - e)) /
           (2 * h);
  }
  if (!(g.norm() > 1e-9)) return p;
  return p - models::distance_to_shape(shape, p) * g.normalized();
}

std::string obstacle_name(const models::Scene& scene, const models::CollisionWorld& world,
                          int body) {
  const int index = world.body_scene_index(body);
  if (index == models::kGroundSceneIndex) return "ground";
  std::string s = "obstacle " + std::to_string(index) + " (" + world.body_kind(body) + ")";
  if (!scene.obstacles[static_cast<std::size_t>(index)].name.empty())
    s += " " + scene.obstacles[static_cast<std::size_t>(index)].name;
  return s;
}

std::vector<int> named_obstacles(const FlightPictureMarks& marks) {
  std::vector<int> named;
  for (const auto& f : marks.focus)
    if (f.obstacle_index >= 0) named.push_back(f.obstacle_index);
  return named;
}

}  // namespace

PictureSettings picture_settings(const std::string& yaml_overlay) {
  Params p = Params::from_text(kestrel_flight_pictures_yaml, "executive/flight/pictures.yaml");
  if (!yaml_overlay.empty()) p = Params::overlay(p, Params::from_text(yaml_overlay, "overlay"));
  PictureSettings s;
  s.corridor_half_width_m = p.get_positive("side_corridor_half_width_m");
  s.inset_span_m = p.get_positive("inset_span_m");
  s.inset_size_px = static_cast<int>(p.get_in_range("inset_size_px", 40, 2000));
  s.max_insets = static_cast<int>(p.get_in_range("max_insets", 0, 100));
  s.long_side_px = static_cast<int>(p.get_in_range("image_long_side_px", 200, 10000));
  s.max_px_per_m = p.get_positive("max_px_per_m");
  return s;
}

cv::Point FlightView::to_px(const Eigen::Vector2d& v) const {
  return {plot.x + static_cast<int>(std::lround((v.x() - lo.x()) * px_per_m)),
          plot.y + static_cast<int>(std::lround((hi.y() - v.y()) * px_per_m))};
}

std::vector<PictureFocus> focus_from_verification(const models::Scene& scene,
                                                  const models::CollisionWorld& world,
                                                  const models::PathVerification& v, int max_insets,
                                                  int* not_shown) {
  std::vector<PictureFocus> out;
  const auto add = [&](PictureFocus::Kind kind, int body, const models::PathPoint& where,
                       double clearance_m) {
    PictureFocus f;
    f.kind = kind;
    f.position_m = where.position_m;
    f.t_s = where.t_rel_s;
    f.clearance_m = clearance_m;
    f.obstacle_index = world.body_scene_index(body);
    f.obstacle = obstacle_name(scene, world, body);
    f.obstacle_point_m = nearest_point(scene, f.obstacle_index, f.position_m);
    out.push_back(f);
  };
  if (v.has_minimum && max_insets > 0)
    add(PictureFocus::Kind::kClosest, v.minimum.body, v.minimum.where, v.minimum.distance_m);
  int skipped = 0;
  for (const auto& c : v.contacts) {
    if (static_cast<int>(out.size()) >= max_insets) {
      ++skipped;
      continue;
    }
    add(PictureFocus::Kind::kContact, c.first_body, c.begin, c.deepest_m);
  }
  if (not_shown != nullptr) *not_shown = skipped;
  return out;
}

std::vector<PictureFocus> focus_of_flight(const models::Scene& scene,
                                          const std::vector<TrajectorySample>& trajectory,
                                          double radius_m, int max_insets, int* not_shown) {
  if (not_shown != nullptr) *not_shown = 0;
  std::vector<std::int64_t> t_ns;
  std::vector<Eigen::Vector3d> positions;
  for (const auto& s : trajectory) {
    const auto t = static_cast<std::int64_t>(std::llround(s.t_s * 1e9));
    if (!t_ns.empty() && t <= t_ns.back()) continue;  // verify_path needs increasing times
    t_ns.push_back(t);
    positions.push_back(s.position_m);
  }
  if (t_ns.empty()) return {};
  models::CollisionWorld world(scene);
  const models::PathVerification v = models::verify_path(world, t_ns, positions, radius_m, 1);
  std::vector<PictureFocus> out = focus_from_verification(scene, world, v, max_insets, not_shown);
  for (auto& f : out) f.t_s += trajectory.front().t_s;  // the run's clock, as its report
  return out;
}

std::vector<EscapeMark> read_escape_log(const std::string& summary_json_path) {
  std::vector<EscapeMark> out;
  json::Value root;
  try {
    root = json::load_file(summary_json_path);
  } catch (const ConfigError&) {
    return out;
  }
  const std::function<void(const json::Value&)> find = [&](const json::Value& v) {
    if (!v.is_object()) return;
    for (auto it = v.begin(); it != v.end(); ++it) {
      if (it.key() == "mpc_escape_log" && it->is_array()) {
        for (const auto& e : *it) {
          if (!e.is_object()) continue;
          EscapeMark m;
          m.t_s = json::number_or(e, "t_s", 0.0);
          if (e.contains("phase") && e["phase"].is_string())
            m.phase = e["phase"].get<std::string>();
          if (e.contains("reason") && e["reason"].is_string())
            m.reason = e["reason"].get<std::string>();
          out.push_back(m);
        }
      } else {
        find(*it);
      }
    }
  };
  find(root);
  std::stable_sort(out.begin(), out.end(),
                   [](const EscapeMark& a, const EscapeMark& b) { return a.t_s < b.t_s; });
  return out;
}

SideAxis course_axis(const models::Scene& scene) {
  SideAxis a;
  a.origin = scene.start;
  Eigen::Vector3d along = scene.goal - scene.start;
  along.z() = 0;
  a.along = along.norm() > 1e-9 ? along.normalized() : Eigen::Vector3d::UnitX();
  return a;
}

SideAxis track_axis(const std::vector<TrajectorySample>& trajectory) {
  SideAxis a;
  if (trajectory.empty()) return a;
  a.origin = trajectory.front().position_m;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& s : trajectory) mean += s.position_m.head<2>();
  mean /= static_cast<double>(trajectory.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& s : trajectory) {
    const Eigen::Vector2d d = s.position_m.head<2>() - mean;
    cov += d * d.transpose();
  }
  const Eigen::Vector2d first = trajectory.front().position_m.head<2>();
  const Eigen::Vector2d last = trajectory.back().position_m.head<2>();
  Eigen::Vector2d dir = last - first;
  if (cov.trace() > 1e-12) {
    // The principal axis (closed form for a symmetric 2x2), pointing first -> last.
    const double angle = 0.5 * std::atan2(2 * cov(0, 1), cov(0, 0) - cov(1, 1));
    Eigen::Vector2d pc(std::cos(angle), std::sin(angle));
    if (pc.dot(dir) < 0) pc = -pc;
    dir = pc;
  }
  if (!(dir.norm() > 1e-9)) dir = Eigen::Vector2d::UnitX();
  dir.normalize();
  a.along = Eigen::Vector3d(dir.x(), dir.y(), 0);
  return a;
}

FlightView draw_top_view(const models::Scene& scene,
                         const std::vector<TrajectorySample>& trajectory,
                         const std::vector<HorizonPath>& horizons, const FlightPictureMarks& marks,
                         const PictureSettings& s) {
  // The region: the flight and its horizons; with a course also start, goal (with its
  // ring) and at least 10 m either side of the start -> goal line (what the flight saw).
  Eigen::AlignedBox3d region;
  for (const auto& t : trajectory) region.extend(t.position_m);
  for (const auto& h : horizons)
    for (const auto& p : h.position_m) region.extend(p);
  double margin = 2.0;
  if (marks.course) {
    region.extend(scene.start);
    region.extend(scene.goal);
    Eigen::Vector3d side(-(scene.goal - scene.start).y(), (scene.goal - scene.start).x(), 0);
    side = side.norm() > 1e-9 ? side.normalized() : Eigen::Vector3d::UnitY();
    for (const Eigen::Vector3d& p : {scene.start, scene.goal})
      for (double k : {-10.0, 10.0}) region.extend(p + k * side);
    margin = marks.success_radius_m + 2.0;
  }
  if (region.isEmpty()) region.extend(Eigen::Vector3d::Zero());
  Frame f = plot_frame(Vec2(region.min().x() - margin, region.min().y() - margin),
                       Vec2(region.max().x() + margin, region.max().y() + margin), s, 300);
  const Corridor corridor(trajectory, s.corridor_half_width_m);
  const Project top = [](const Eigen::Vector3d& p) { return Vec2(p.x(), p.y()); };
  const std::vector<int> named = named_obstacles(marks);
  const auto corridor_underlay = [&](cv::Mat& roi, const Frame& fr) {
    // The side view's corridor, so a reader sees what the side view shows.
    const double half = 0.5 * corridor.cell_m();
    for (const auto& c : corridor.cells())
      cv::rectangle(
          roi,
          cv::Rect(fr.local(c.centre + Vec2(-half, half)), fr.local(c.centre + Vec2(half, -half))),
          kCorridor, cv::FILLED);
  };
  return draw_view(
      marks.title, "top view; shaded: the side view's corridor", f, "x", "y", scene, trajectory,
      horizons, marks, top, true,
      [&](cv::Mat& roi, const Frame& fr) { draw_obstacles_top(roi, fr, scene, named); },
      corridor_underlay, s);
}

FlightView draw_side_view(const models::Scene& scene,
                          const std::vector<TrajectorySample>& trajectory,
                          const std::vector<HorizonPath>& horizons, const FlightPictureMarks& marks,
                          const SideAxis& axis, const PictureSettings& s) {
  const Project side = [&](const Eigen::Vector3d& p) {
    return Vec2((p - axis.origin).dot(axis.along), p.z());
  };
  double lo_s = 0, hi_s = 0, z_lo = INFINITY, z_hi = -INFINITY;
  const auto extend = [&](const Eigen::Vector3d& p) {
    const Vec2 v = side(p);
    lo_s = std::min(lo_s, v.x());
    hi_s = std::max(hi_s, v.x());
    z_lo = std::min(z_lo, v.y());
    z_hi = std::max(z_hi, v.y());
  };
  for (const auto& t : trajectory) extend(t.position_m);
  for (const auto& h : horizons)
    for (const auto& p : h.position_m) extend(p);
  if (marks.course) {
    extend(scene.start);
    extend(scene.goal);
  }
  if (!std::isfinite(z_lo)) z_lo = z_hi = 0;
  if (scene.ground_plane) z_lo = std::min(z_lo, scene.ground_z_m);
  z_lo -= 0.5;
  z_hi = std::max(z_hi, z_lo + 4.0) + 1.0;
  Frame f = plot_frame(Vec2(lo_s - 3, z_lo), Vec2(hi_s + 3, z_hi), s, 240);
  const Corridor corridor(trajectory, s.corridor_half_width_m);
  const auto draw_scene = [&](cv::Mat& roi, const Frame& fr) {
    draw_obstacles_side(roi, fr, scene, corridor, axis);
    if (scene.ground_plane) {
      const int v = fr.local(Vec2(0, scene.ground_z_m)).y;
      cv::line(roi, {0, v}, {roi.cols, v}, kGround, 2);
    }
  };
  const std::string subtitle =
      format("side view: only what lies within %g m of the path (horizontally), darker = nearer",
             s.corridor_half_width_m);
  return draw_view(marks.title, subtitle, f, marks.course ? "along start->goal" : "along the track",
                   "z", scene, trajectory, horizons, marks, side, false, draw_scene, nullptr, s);
}

FlightPicturePaths draw_flight_pictures(const models::Scene& scene,
                                        const std::vector<TrajectorySample>& trajectory,
                                        const std::vector<HorizonPath>& horizons,
                                        const FlightPictureMarks& marks,
                                        const std::string& out_dir) {
  const PictureSettings s = picture_settings();
  FlightPicturePaths paths{out_dir + "/topdown.png", out_dir + "/side.png"};
  write_png(draw_top_view(scene, trajectory, horizons, marks, s).image, paths.topdown);
  write_png(draw_side_view(scene, trajectory, horizons, marks, course_axis(scene), s).image,
            paths.side);
  return paths;
}

void draw_verify_plot(const models::Scene& scene, const models::CollisionWorld& world,
                      const std::vector<std::int64_t>& t_ns,
                      const std::vector<Eigen::Vector3d>& positions_m,
                      const models::PathVerification& verification, const std::string& title,
                      const std::string& path) {
  const PictureSettings s = picture_settings();
  std::vector<TrajectorySample> track(positions_m.size());
  for (std::size_t i = 0; i < positions_m.size(); ++i) {
    track[i].t_s = 1e-9 * static_cast<double>(t_ns[i] - t_ns.front());
    track[i].position_m = positions_m[i];
    if (i > 0 && t_ns[i] > t_ns[i - 1])
      track[i].velocity_mps = (positions_m[i] - positions_m[i - 1]) /
                              (1e-9 * static_cast<double>(t_ns[i] - t_ns[i - 1]));
  }
  if (track.size() > 1) track[0].velocity_mps = track[1].velocity_mps;
  FlightPictureMarks marks;
  marks.course = false;
  marks.vehicle_radius_m = verification.radius_m;
  marks.focus =
      focus_from_verification(scene, world, verification, s.max_insets, &marks.contacts_not_shown);
  marks.title =
      title + ": " +
      (verification.clean()
           ? std::string("clean")
           : "CONTACT, " + std::to_string(verification.contacts.size()) +
                 (verification.contacts.size() == 1 ? " contact interval" : " contact intervals")) +
      format(", min clearance %+.3f m",
             verification.has_minimum ? verification.minimum.distance_m : NAN);
  const FlightView top = draw_top_view(scene, track, {}, marks, s);
  const FlightView side = draw_side_view(scene, track, {}, marks, track_axis(track), s);
  const int width = std::max(top.image.cols, side.image.cols);
  cv::Mat both(top.image.rows + side.image.rows, width, CV_8UC3, kBackground);
  top.image.copyTo(both(cv::Rect(0, 0, top.image.cols, top.image.rows)));
  side.image.copyTo(both(cv::Rect(0, top.image.rows, side.image.cols, side.image.rows)));
  cv::line(both, {0, top.image.rows}, {width, top.image.rows}, cv::Scalar(120, 120, 120), 1);
  write_png(both, path);
}

}  // namespace kestrel::flight
