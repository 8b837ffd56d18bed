#pragma once
// The sweep's two plots, drawn with OpenCV: success rate vs target speed (one line per
// ablation) and the forward-speed distribution per target speed (the paper's Fig. 6:
// each trial's mean forward speed with its spread, per ablation, beside the target).
#include <string>
#include <vector>

#include "executive/flight/eval_sweep.hpp"

namespace kestrel::flight {

void draw_success_plot(const std::vector<std::string>& ablations, const std::vector<double>& speeds,
                       const std::vector<TrialResult>& results, const std::string& path);
void draw_speed_plot(const std::vector<std::string>& ablations, const std::vector<double>& speeds,
                     const std::vector<TrialResult>& results, const std::string& path);

}  // namespace kestrel::flight
