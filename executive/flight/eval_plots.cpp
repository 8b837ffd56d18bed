#include "executive/flight/eval_plots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "executive/base/error.hpp"
#include "executive/flight/png_writer.hpp"

namespace kestrel::flight {
namespace {

const cv::Scalar kText(30, 30, 30);
const cv::Scalar kAxis(60, 60, 60);
const cv::Scalar kGrid(225, 225, 225);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

std::string label_of(double v) {
  char label[32];
  std::snprintf(label, sizeof label, "%g", v + 0.0);  // no "-0"
  return label;
}

void text(cv::Mat& image, const std::string& s, cv::Point at, double scale,
          const cv::Scalar& colour = kText) {
  cv::putText(image, s, at, kFont, scale, colour, 1, cv::LINE_AA);
}

int text_width(const std::string& s, double scale) {
  int base = 0;
  return cv::getTextSize(s, kFont, scale, 1, &base).width;
}

// Axes whose frame holds [x0, x1] x [y0, y1] with a margin of 5 % of each span on every
// side, so no data point or line lies on the frame; ticks only at data values.
EvalPlot make_axes(double x0, double x1, double y0, double y1, const std::string& title,
                   const std::string& x_label, const std::string& y_label,
                   const std::vector<double>& x_ticks, double y_step, int extra_rows) {
  const double mx = 0.05 * (x1 - x0), my = 0.05 * (y1 - y0);
  EvalPlot a;
  a.x0 = x0 - mx;
  a.x1 = x1 + mx;
  a.y0 = y0 - my;
  a.y1 = y1 + my;
  a.frame = cv::Rect(80, 50, 600, 440);
  a.image = cv::Mat(560 + 18 * extra_rows, 900, CV_8UC3, cv::Scalar(255, 255, 255));
  for (double y = y0; y <= y1 + 1e-9; y += y_step) {
    cv::line(a.image, a.at(a.x0, y), a.at(a.x1, y), kGrid, 1);
    cv::line(a.image, a.at(a.x0, y), a.at(a.x0, y) - cv::Point(5, 0), kAxis, 1);
    const std::string label = label_of(y);
    text(a.image, label, a.at(a.x0, y) + cv::Point(-9 - text_width(label, 0.45), 5), 0.45);
  }
  for (double x : x_ticks) {
    cv::line(a.image, a.at(x, a.y0), a.at(x, a.y0) + cv::Point(0, 5), kAxis, 1);
    const std::string label = label_of(x);
    text(a.image, label, a.at(x, a.y0) + cv::Point(-text_width(label, 0.45) / 2, 20), 0.45);
  }
  cv::rectangle(a.image, a.frame, kAxis, 1);
  text(a.image, title, {a.frame.x, 24}, 0.6);
  text(a.image, x_label,
       {a.frame.x + (a.frame.width - text_width(x_label, 0.5)) / 2, a.frame.br().y + 42}, 0.5);
  text(a.image, y_label, {8, 44}, 0.45);
  return a;
}

void draw_legend(EvalPlot& a, const std::vector<std::string>& ablations) {
  for (std::size_t i = 0; i < ablations.size(); ++i) {
    const cv::Point p(a.frame.x + a.frame.width + 20, a.frame.y + 20 + static_cast<int>(i) * 24);
    cv::line(a.image, p, p + cv::Point(24, 0), ablation_colour(i), 3, cv::LINE_AA);
    text(a.image, ablations[i], p + cv::Point(32, 5), 0.5);
  }
}

std::string plot_title(const std::string& what, const std::string& scene_kind) {
  return scene_kind.empty() ? what : scene_kind + ": " + what;
}

}  // namespace

cv::Point EvalPlot::at(double x, double y) const {
  return {
      frame.x + static_cast<int>(std::lround((x - x0) / (x1 - x0) * frame.width)),
      frame.y + frame.height - static_cast<int>(std::lround((y - y0) / (y1 - y0) * frame.height))};
}

cv::Scalar ablation_colour(std::size_t i) {
  static const cv::Scalar colours[] = {{180, 90, 30}, {40, 140, 240}, {60, 170, 60},
                                       {40, 40, 210}, {170, 90, 150}, {90, 90, 90}};
  return colours[i % (sizeof colours / sizeof colours[0])];
}

std::vector<std::vector<SuccessCount>> success_counts(const std::vector<std::string>& ablations,
                                                      const std::vector<double>& speeds,
                                                      const std::vector<TrialResult>& results) {
  std::vector<std::vector<SuccessCount>> counts(ablations.size(),
                                                std::vector<SuccessCount>(speeds.size()));
  for (const auto& r : results)
    for (std::size_t a = 0; a < ablations.size(); ++a)
      for (std::size_t v = 0; v < speeds.size(); ++v)
        if (r.ablation == ablations[a] && r.speed_mps == speeds[v]) {
          ++counts[a][v].n;
          counts[a][v].ok += r.success();
        }
  return counts;
}

EvalPlot success_plot(const std::vector<std::string>& ablations, const std::vector<double>& speeds,
                      const std::vector<TrialResult>& results, const std::string& scene_kind) {
  const double lo = speeds.empty() ? 0 : *std::min_element(speeds.begin(), speeds.end());
  const double hi = speeds.empty() ? 1 : *std::max_element(speeds.begin(), speeds.end());
  const int rows = static_cast<int>(ablations.size()) + 1;
  EvalPlot a =
      make_axes(lo - 1, hi + 1, 0, 100, plot_title("success rate vs target speed", scene_kind),
                "target speed [m/s]", "success [%]", speeds, 20, rows);
  const auto counts = success_counts(ablations, speeds, results);
  for (std::size_t i = 0; i < ablations.size(); ++i) {
    std::vector<cv::Point> line;
    for (std::size_t v = 0; v < speeds.size(); ++v) {
      const SuccessCount& c = counts[i][v];
      if (c.n == 0) continue;
      // Small vertical offsets keep coinciding lines (all 100 %) visible.
      const cv::Point p =
          a.at(speeds[v], 100.0 * c.ok / c.n) +
          cv::Point(0, static_cast<int>(i) * 3 - static_cast<int>(ablations.size()));
      line.push_back(p);
      cv::circle(a.image, p, 4, ablation_colour(i), cv::FILLED, cv::LINE_AA);
    }
    cv::polylines(a.image, line, false, ablation_colour(i), 2, cv::LINE_AA);
  }
  // The counts under the axis: reached/flown per point, one row per ablation.
  const int top = a.frame.br().y + 56;
  a.counts_table = cv::Rect(8, top, a.frame.br().x - 8, 18 * rows);
  text(a.image, "reached / flown trials per point:", {8, top + 12}, 0.42);
  for (std::size_t i = 0; i < ablations.size(); ++i) {
    const int y = top + 12 + 18 * static_cast<int>(i + 1);
    text(a.image, ablations[i], {8, y}, 0.42, ablation_colour(i));
    for (std::size_t v = 0; v < speeds.size(); ++v) {
      const SuccessCount& c = counts[i][v];
      const std::string cell = c.n ? std::to_string(c.ok) + "/" + std::to_string(c.n) : "-";
      text(a.image, cell, {a.at(speeds[v], 0).x - text_width(cell, 0.42) / 2, y}, 0.42,
           ablation_colour(i));
    }
  }
  draw_legend(a, ablations);
  return a;
}

EvalPlot speed_plot(const std::vector<std::string>& ablations, const std::vector<double>& speeds,
                    const std::vector<TrialResult>& results, const std::string& scene_kind) {
  const double lo = speeds.empty() ? 0 : *std::min_element(speeds.begin(), speeds.end());
  const double hi = speeds.empty() ? 1 : *std::max_element(speeds.begin(), speeds.end());
  double top = hi * 1.25;
  for (const auto& r : results)
    if (std::isfinite(r.forward_speed_mean_mps + r.forward_speed_std_mps))
      top = std::max(top, r.forward_speed_mean_mps + r.forward_speed_std_mps);
  top = std::ceil(top / 2) * 2;
  EvalPlot a = make_axes(lo - 1, hi + 1, 0, top,
                         plot_title("forward speed per trial (mean +- std) vs target", scene_kind),
                         "target speed [m/s]", "forward speed [m/s]", speeds, 2, 0);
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
  text(a.image, "dot: reached, x: failed", {a.frame.x + a.frame.width + 20, a.frame.br().y}, 0.45);
  return a;
}

void draw_success_plot(const std::vector<std::string>& ablations, const std::vector<double>& speeds,
                       const std::vector<TrialResult>& results, const std::string& path,
                       const std::string& scene_kind) {
  write_png(success_plot(ablations, speeds, results, scene_kind).image, path);
}

void draw_speed_plot(const std::vector<std::string>& ablations, const std::vector<double>& speeds,
                     const std::vector<TrialResult>& results, const std::string& path,
                     const std::string& scene_kind) {
  write_png(speed_plot(ablations, speeds, results, scene_kind).image, path);
}

}  // namespace kestrel::flight
