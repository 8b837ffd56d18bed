#pragma once
// The sweep's two plots, drawn with OpenCV: success rate vs target speed (one line per
// ablation, the trial count of every point in a table under the axis) and the
// forward-speed distribution per target speed (the paper's Fig. 6: each trial's mean
// forward speed with its spread, per ablation, beside the target). Each names the scene
// kind it was flown on, so a sweep per kind gives one figure per kind. The data ranges sit
// inside the frame with a margin: a 100 % line is never drawn on the frame.
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "executive/flight/eval_sweep.hpp"

namespace kestrel::flight {

// Reached / flown trials of one ablation at one speed (every outcome counts as flown).
struct SuccessCount {
  int ok = 0;
  int n = 0;
};
// counts[ablation][speed], in the order given.
std::vector<std::vector<SuccessCount>> success_counts(const std::vector<std::string>& ablations,
                                                      const std::vector<double>& speeds,
                                                      const std::vector<TrialResult>& results);

// A drawn plot and its axes (for tests).
struct EvalPlot {
  cv::Mat image;                          // BGR
  cv::Rect frame;                         // the axes' frame
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;  // the data range the frame spans
  cv::Rect counts_table;                  // success plot: the n table under the axis
  cv::Point at(double x, double y) const;
};
// The colour of ablation i in both plots (BGR).
cv::Scalar ablation_colour(std::size_t i);

EvalPlot success_plot(const std::vector<std::string>& ablations, const std::vector<double>& speeds,
                      const std::vector<TrialResult>& results, const std::string& scene_kind);
EvalPlot speed_plot(const std::vector<std::string>& ablations, const std::vector<double>& speeds,
                    const std::vector<TrialResult>& results, const std::string& scene_kind);

// Write the plots as PNG files (ConfigError naming the path when that fails).
void draw_success_plot(const std::vector<std::string>& ablations, const std::vector<double>& speeds,
                       const std::vector<TrialResult>& results, const std::string& path,
                       const std::string& scene_kind = "");
void draw_speed_plot(const std::vector<std::string>& ablations, const std::vector<double>& speeds,
                     const std::vector<TrialResult>& results, const std::string& path,
                     const std::string& scene_kind = "");

}  // namespace kestrel::flight
