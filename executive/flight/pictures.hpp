#pragma once
// The flight's pictures, drawn with OpenCV (core/imgproc; text with its Hershey fonts) and
// written by our PNG writer: topdown.png (world x-y, north up) and side.png (distance
// along start -> goal vs height) of a run folder, and the one picture of
// `kestrel verify --plot FILE.png` (top view above side view). docs/flight.md, "The
// pictures".
//
// Each view shows the obstacles, the flown path coloured by speed (viridis, with a
// labelled colour bar: range and unit), the predicted horizons the logger kept, start and
// goal, the MPC's stuck escapes (where each phase began, its reason, the back-off path)
// and, below the view, insets zoomed on the closest approach and on each contact, naming
// the obstacle (its index in the scene's `obstacles:` list and its kind) and the
// clearance; a numbered frame on the view shows where each inset is.
// The side view shows only what lies in the vehicle's corridor: the parts of obstacles
// within `side_corridor_half_width_m` (horizontally) of the flown path, shaded darker the
// nearer they are to it, so a clean flight never seems to pass through a tree metres to
// its side. Tunables: executive/flight/pictures.yaml.
//
// Not for the real-time path: runs after the flight (allocates, writes files).
#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "executive/flight/run_folder.hpp"
#include "models/collision/collision_world.hpp"
#include "models/collision/path_verification.hpp"
#include "models/scene/scene.hpp"

namespace kestrel::flight {

// executive/flight/pictures.yaml.
struct PictureSettings {
  double corridor_half_width_m = 1.0;
  double inset_span_m = 4.0;
  int inset_size_px = 260;
  int max_insets = 6;
  int long_side_px = 1400;
  double max_px_per_m = 40.0;
};
// The defaults of pictures.yaml, overlaid by `yaml_overlay` (YAML text; tests). Throws
// ConfigError naming the key.
PictureSettings picture_settings(const std::string& yaml_overlay = "");

// What an inset is zoomed on.
struct PictureFocus {
  enum class Kind { kClosest, kContact };
  Kind kind = Kind::kClosest;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();        // the vehicle's centre
  Eigen::Vector3d obstacle_point_m = Eigen::Vector3d::Zero();  // nearest point of the obstacle
  double t_s = 0.0;                                            // since the first sample
  double clearance_m = 0.0;  // signed; a contact: the deepest of its interval
  int obstacle_index = -1;   // in scene.obstacles; -1: the ground
  std::string obstacle;      // "obstacle 9 (cylinder)", "ground"
};

// One entry of the MPC's escape log (summary.json `mpc_escape_log`, plugins/mpc/escape.hpp).
struct EscapeMark {
  double t_s = 0.0;
  std::string phase;  // back_off | attempt | no_passage
  std::string reason;
};

struct FlightPictureMarks {
  std::string title;                // e.g. "forest seed 1, 7 m/s: reached after 9.8 s"
  std::vector<PictureFocus> focus;  // the insets: closest approach first, then contacts
  int contacts_not_shown = 0;       // contacts beyond max_insets (counted in the caption)
  std::vector<EscapeMark> escapes;  // in time order
  double success_radius_m = 5.0;    // drawn around the goal
  bool course = true;               // draw start, goal and its ring (false: verify)
  double vehicle_radius_m = 0.1;    // the body drawn in the insets
};

// The insets of a verified path: its closest approach (min clearance, ground included)
// first, then its contact intervals in time order (at the first touch, with the interval's
// deepest clearance), at most settings.max_insets in all; *not_shown gets the rest.
std::vector<PictureFocus> focus_from_verification(const models::Scene& scene,
                                                  const models::CollisionWorld& world,
                                                  const models::PathVerification& verification,
                                                  int max_insets, int* not_shown);
// The same for a run's trajectory: verifies it (models/collision, as `kestrel verify`).
std::vector<PictureFocus> focus_of_flight(const models::Scene& scene,
                                          const std::vector<TrajectorySample>& trajectory,
                                          double radius_m, int max_insets, int* not_shown);

// Every `mpc_escape_log` entry found anywhere in a summary.json (empty when the file or
// the log is missing).
std::vector<EscapeMark> read_escape_log(const std::string& summary_json_path);

// One drawn view, and where things are in it (for tests: properties, not hashes).
struct FlightView {
  cv::Mat image;                       // BGR
  cv::Rect plot;                       // the main plot area in the image
  Eigen::Vector2d lo, hi;              // the plot's view rectangle (m)
  double px_per_m = 1.0;               // main plot scale
  cv::Rect colour_bar;                 // the speed colour bar (0 at its left, max at its right)
  double max_speed_mps = 1.0;          // the colour bar's right end
  std::vector<cv::Rect> inset_frames;  // on the plot: the ground each inset shows
  std::vector<cv::Rect> insets;        // the insets themselves
  // The pixel of a view point (view coordinates: top x,y; side along, z).
  cv::Point to_px(const Eigen::Vector2d& v) const;
};

// The side view's axis: the horizontal unit vector along which "along" is measured from
// `origin` (runs: start -> goal).
struct SideAxis {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d along = Eigen::Vector3d::UnitX();
};
SideAxis course_axis(const models::Scene& scene);
// For a track with no course (verify): from its first sample along its main horizontal
// direction (the principal axis of its x-y positions).
SideAxis track_axis(const std::vector<TrajectorySample>& trajectory);

FlightView draw_top_view(const models::Scene& scene,
                         const std::vector<TrajectorySample>& trajectory,
                         const std::vector<HorizonPath>& horizons, const FlightPictureMarks& marks,
                         const PictureSettings& settings);
FlightView draw_side_view(const models::Scene& scene,
                          const std::vector<TrajectorySample>& trajectory,
                          const std::vector<HorizonPath>& horizons, const FlightPictureMarks& marks,
                          const SideAxis& axis, const PictureSettings& settings);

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

// `kestrel verify --plot FILE.png`: the verified path (times in ns, as verify_path took
// them) in one picture, top view above side view, with the insets of its closest approach
// and contacts. Throws ConfigError when the file cannot be written.
void draw_verify_plot(const models::Scene& scene, const models::CollisionWorld& world,
                      const std::vector<std::int64_t>& t_ns,
                      const std::vector<Eigen::Vector3d>& positions_m,
                      const models::PathVerification& verification, const std::string& title,
                      const std::string& path);

}  // namespace kestrel::flight
