#include "executive/flight/eval_plots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "executive/base/error.hpp"
#include "executive/flight/png_writer.hpp"

namespace kestrel::flight {
namespace {

const cv::Scalar kText(30, 30, 30);
const cv::Scalar kAxis(60, 60, 60);
const cv::Scalar kGrid(225, 225, 225);

cv::Scalar ablation_colour(std::size_t i) {
  static const cv::Scalar colours[] = {{180, 90, 30}, {40, 140, 240}, {60, 170, 60},
                                       {40, 40, 210}, {170, 90, 150}, {90, 90, 90}};
  return colours[i % (sizeof colours / sizeof colours[0])];
}

// A plot area with data ranges on both axes.
struct Axes {
  cv::Mat image;
  cv::Rect area;
  double x0, x1, y0, y1;
  cv::Point at(double x, double y) const {
    return {
        area.x + static_cast<int>(std::lround((x - x0) / (x1 - x0) * area.width)),
        area.y + area.height - static_cast<int>(std::lround((y - y0) / (y1 - y0) * area.height))};
  }
};

Axes make_axes(double x0, double x1, double y0, double y1, const std::string& title,
               const std::string& x_label, const std::string& y_label,
               const std::vector<double>& x_ticks, double y_step) {
  Axes a{cv::Mat(560, 860, CV_8UC3, cv::Scalar(255, 255, 255)),
         cv::Rect(70, 50, 600, 440),
         x0,
         x1,
         y0,
         y1};
  for (double y = y0; y <= y1 + 1e-9; y += y_step) {
    cv::line(a.image, a.at(x0, y), a.at(x1, y), kGrid, 1);
    char label[32];
    std::snprintf(label, sizeof label, "%g", y);
    cv::putText(a.image, label, a.at(x0, y) + cv::Point(-40, 5), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                kText, 1, cv::LINE_AA);
  }
  for (double x : x_ticks) {
    cv::line(a.image, a.at(x, y0), a.at(x, y0) + cv::Point(0, 5), kAxis, 1);
    char label[32];
    std::snprintf(label, sizeof label, "%g", x);
    cv::putText(a.image, label, a.at(x, y0) + cv::Point(-6, 22), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                kText, 1, cv::LINE_AA);
  }
  cv::rectangle(a.image, a.area, kAxis, 1);
  cv::putText(a.image, title, {70, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.6, kText, 1, cv::LINE_AA);
  cv::putText(a.image, x_label, {a.area.x + a.area.width / 2 - 60, a.area.y + a.area.height + 50},
              cv::FONT_HERSHEY_SIMPLEX, 0.5, kText, 1, cv::LINE_AA);
  cv::putText(a.image, y_label, {5, 44}, cv::FONT_HERSHEY_SIMPLEX, 0.45, kText, 1, cv::LINE_AA);
  return a;
}

void draw_legend(Axes& a, const std::vector<std::string>& ablations) {
  for (std::size_t i = 0; i < ablations.size(); ++i) {
    const cv::Point p(a.area.x + a.area.width + 20, a.area.y + 20 + static_cast<int>(i) * 24);
    cv::line(a.image, p, p + cv::Point(24, 0), ablation_colour(i), 3, cv::LINE_AA);
    cv::putText(a.image, ablations[i], p + cv::Point(32, 5), cv::FONT_HERSHEY_SIMPLEX, 0.5, kText,
                1, cv::LINE_AA);
  }
}

}  // namespace

void draw_success_plot(const std::vector<std::string>& ablations, const std::vector<double>& speeds,
                       const std::vector<TrialResult>& results, const std::string& path) {
  const double lo = speeds.empty() ? 0 : *std::min_element(speeds.begin(), speeds.end());
  const double hi = speeds.empty() ? 1 : *std::max_element(speeds.begin(), speeds.end());
  Axes a = make_axes(lo - 1, hi + 1, 0, 100, "success rate vs target speed", "target speed [m/s]",
                     "success [%]", speeds, 20);
  for (std::size_t i = 0; i < ablations.size(); ++i) {
    std::vector<cv::Point> line;
    for (double v : speeds) {
      int n = 0, ok = 0;
      for (const auto& r : results)
        if (r.ablation == ablations[i] && r.speed_mps == v) {
          ++n;
          ok += r.success();
        }
      if (n == 0) continue;
      // Small vertical offsets keep coinciding lines (all 100 %) visible.
      const cv::Point p = a.at(v, 100.0 * ok / n) + cv::Point(0, static_cast<int>(i) * 2 - 4);
      line.push_back(p);
      cv::circle(a.image, p, 4, ablation_colour(i), cv::FILLED, cv::LINE_AA);
    }
    cv::polylines(a.image, line, false, ablation_colour(i), 2, cv::LINE_AA);
  }
  draw_legend(a, ablations);
  write_png(a.image, path);
}

void draw_speed_plot(const std::vector<std::string>& ablations, const std::vector<double>& speeds,
                     const std::vector<TrialResult>& results, const std::string& path) {
  const double lo = speeds.empty() ? 0 : *std::min_element(speeds.begin(), speeds.end());
  const double hi = speeds.empty() ? 1 : *std::max_element(speeds.begin(), speeds.end());
  double top = hi * 1.25;
  for (const auto& r : results)
    top = std::max(top, r.forward_speed_mean_mps + r.forward_speed_std_mps);
  top = std::ceil(top / 2) * 2;
  Axes a = make_axes(lo - 1, hi + 1, 0, top, "forward speed per trial (mean +- std) vs target",
                     "target speed [m/s]", "forward speed [m/s]", speeds, 2);
  // The target itself: forward speed = target speed.
  cv::line(a.image, a.at(lo - 1, lo - 1), a.at(hi + 1, hi + 1), cv::Scalar(170, 170, 170), 1,
           cv::LINE_AA);
  const double slot = 0.8 / std::max<std::size_t>(1, ablations.size());
  for (std::size_t i = 0; i < ablations.size(); ++i) {
    const double dx = -0.4 + slot * (static_cast<double>(i) + 0.5);
    for (const auto& r : results) {
      if (r.ablation != ablations[i] || r.outcome == "error") continue;
      const double x = r.speed_mps + dx;
      cv::line(a.image, a.at(x, std::max(0.0, r.forward_speed_mean_mps - r.forward_speed_std_mps)),
               a.at(x, r.forward_speed_mean_mps + r.forward_speed_std_mps), ablation_colour(i), 1,
               cv::LINE_AA);
      if (r.success())
        cv::circle(a.image, a.at(x, r.forward_speed_mean_mps), 3, ablation_colour(i), cv::FILLED,
                   cv::LINE_AA);
      else
        cv::drawMarker(a.image, a.at(x, r.forward_speed_mean_mps), ablation_colour(i),
                       cv::MARKER_TILTED_CROSS, 7, 1, cv::LINE_AA);
    }
  }
  draw_legend(a, ablations);
  cv::putText(a.image, "dot: reached, x: failed",
              {a.area.x + a.area.width + 20, a.area.y + a.area.height}, cv::FONT_HERSHEY_SIMPLEX,
              0.45, kText, 1, cv::LINE_AA);
  write_png(a.image, path);
}

}  // namespace kestrel::flight
