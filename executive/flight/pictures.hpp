#pragma once
// The flight's pictures, drawn with OpenCV from a run folder: topdown.png (world x-y,
// north up) and side.png (distance along start -> goal vs height). Each shows the
// obstacles, the flown path coloured by speed with a legend, the predicted horizons the
// logger kept (one per second by default), start, goal with its success radius, and the
// contact point when the flight ended in one.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "executive/flight/run_folder.hpp"
#include "models/scene/scene.hpp"

namespace kestrel::flight {

struct FlightPictureMarks {
  std::string title;                         // e.g. "forest seed 1: reached, 9.8 s"
  std::optional<Eigen::Vector3d> contact_m;  // where the body touched an obstacle
  double success_radius_m = 5.0;             // drawn around the goal
};

struct FlightPicturePaths {
  std::string topdown;
  std::string side;
};

// Writes out_dir/topdown.png and out_dir/side.png. Throws ConfigError when a file cannot
// be written.
FlightPicturePaths draw_flight_pictures(const models::Scene& scene,
                                        const std::vector<TrajectorySample>& trajectory,
                                        const std::vector<HorizonPath>& horizons,
                                        const FlightPictureMarks& marks,
                                        const std::string& out_dir);

}  // namespace kestrel::flight
