// The pictures of a flight show what happened where, checked by properties of the drawn
// images (never a hash): obstacles, the path in viridis against OpenCV's own copy of the
// map, the colour bar, the inset frame around the closest approach and each contact with
// the obstacle named, the side view's corridor (no trunk pixels for a tree outside it),
// the escapes with their back-off path, verify's stacked plot; the run-folder readers
// survive a cut line; our PNG writer's files read back (libpng) pixel for pixel.
#include "executive/flight/pictures.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "executive/base/error.hpp"
#include "executive/flight/png_writer.hpp"
#include "executive/flight/viridis.hpp"

namespace kestrel::flight {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("kestrel_flight_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

bool is_grey(const cv::Vec3b& c) { return c[0] == c[1] && c[1] == c[2] && c[0] < 220; }
bool is_white(const cv::Vec3b& c) { return c[0] == 255 && c[1] == 255 && c[2] == 255; }
bool near_colour(const cv::Vec3b& c, const cv::Scalar& bgr, int tol) {
  for (int k = 0; k < 3; ++k)
    if (std::abs(c[k] - static_cast<int>(bgr[k])) > tol) return false;
  return true;
}
cv::Scalar viridis_bgr(double t) {
  const auto rgb = viridis_rgb(t);
  return cv::Scalar(rgb[2], rgb[1], rgb[0]);
}
// How many pixels of `image` in `area` satisfy `pred`.
template <class Pred>
int count_pixels(const cv::Mat& image, cv::Rect area, Pred pred) {
  area &= cv::Rect(0, 0, image.cols, image.rows);
  int n = 0;
  for (int v = area.y; v < area.y + area.height; ++v)
    for (int u = area.x; u < area.x + area.width; ++u) n += pred(image.at<cv::Vec3b>(v, u));
  return n;
}

models::Obstacle tree(double x, double y, double radius) {
  models::Cylinder c;
  c.center = Eigen::Vector3d(x, y, 2.5);
  c.radius_m = radius;
  c.height_m = 5.0;
  return {c, 0, ""};
}

// A course from (0, 0, 1.5) to (30, 0, 1.5); the flight goes straight along y = 0 up to
// x = `end_x`, accelerating from 2 to 8 m/s.
models::Scene course() {
  models::Scene scene;
  scene.start = Eigen::Vector3d(0, 0, 1.5);
  scene.goal = Eigen::Vector3d(30, 0, 1.5);
  return scene;
}
std::vector<TrajectorySample> straight_flight(double end_x) {
  std::vector<TrajectorySample> flight;
  for (int i = 0; 0.05 * i <= end_x + 1e-9; ++i) {
    TrajectorySample s;
    s.t_s = 0.01 * i;
    s.position_m = Eigen::Vector3d(0.05 * i, 0.0, 1.5);
    s.velocity_mps = Eigen::Vector3d(2.0 + 6.0 * 0.05 * i / end_x, 0, 0);
    flight.push_back(s);
  }
  return flight;
}

TEST(FlightPictures, ViridisTableMatchesOpenCVsCopy) {
  cv::Mat ramp(1, 256, CV_8UC1);
  for (int i = 0; i < 256; ++i) ramp.at<std::uint8_t>(0, i) = static_cast<std::uint8_t>(i);
  cv::Mat reference;
  cv::applyColorMap(ramp, reference, cv::COLORMAP_VIRIDIS);
  for (int i = 0; i < 256; ++i)
    EXPECT_TRUE(near_colour(reference.at<cv::Vec3b>(0, i), viridis_bgr(i / 255.0), 2))
        << "entry " << i << ": ours " << viridis_bgr(i / 255.0) << ", OpenCV "
        << reference.at<cv::Vec3b>(0, i);
  // Perceptually ordered: lightness (here luma) rises monotonically, unlike jet.
  double last = -1;
  for (int i = 0; i < 256; i += 15) {
    const auto c = viridis_rgb(i / 255.0);
    const double luma = 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2];
    EXPECT_GT(luma, last) << "entry " << i;
    last = luma;
  }
}

TEST(FlightPictures, TopViewHasObstaclesPathColourBarAndTheClosestApproachInset) {
  models::Scene scene = course();
  scene.obstacles.push_back(tree(15, 1.0, 0.3));  // 0.6 m clear of the 0.1 m body
  scene.obstacles.push_back(tree(22, -6, 0.8));
  const auto flight = straight_flight(30);
  FlightPictureMarks marks;
  marks.title = "test flight";
  marks.focus = focus_of_flight(scene, flight, 0.1, 6, &marks.contacts_not_shown);
  ASSERT_EQ(marks.focus.size(), 1u) << "a clean flight: the closest approach only";
  const PictureFocus& closest = marks.focus[0];
  EXPECT_EQ(closest.kind, PictureFocus::Kind::kClosest);
  EXPECT_EQ(closest.obstacle_index, 0);
  EXPECT_EQ(closest.obstacle, "obstacle 0 (cylinder)");
  EXPECT_NEAR(closest.clearance_m, 0.6, 1e-6);
  EXPECT_NEAR(closest.position_m.x(), 15.0, 1e-3);
  EXPECT_NEAR(closest.obstacle_point_m.y(), 0.7, 1e-4) << "the trunk's surface facing the path";

  const PictureSettings settings = picture_settings();
  const FlightView view = draw_top_view(scene, flight, {}, marks, settings);
  EXPECT_TRUE(is_grey(view.image.at<cv::Vec3b>(view.to_px({22, -6})))) << "a trunk's centre";
  EXPECT_TRUE(is_white(view.image.at<cv::Vec3b>(view.to_px({8, -8})))) << "free space";
  // The path in viridis: slow (dark blue-purple) near the start, fast (yellow-green) late.
  EXPECT_TRUE(near_colour(view.image.at<cv::Vec3b>(view.to_px({3, 0})),
                          viridis_bgr((2.0 + 6.0 * 3 / 30) / 8.0), 40));
  EXPECT_TRUE(near_colour(view.image.at<cv::Vec3b>(view.to_px({28, 0})),
                          viridis_bgr((2.0 + 6.0 * 28 / 30) / 8.0), 40));
  // The colour bar: viridis from 0 at its left to the top speed at its right.
  EXPECT_NEAR(view.max_speed_mps, 8.0, 0.01);
  const cv::Rect bar = view.colour_bar;
  ASSERT_GT(bar.width, 100);
  EXPECT_TRUE(
      near_colour(view.image.at<cv::Vec3b>(bar.y + bar.height / 2, bar.x), viridis_bgr(0.0), 1));
  EXPECT_TRUE(near_colour(view.image.at<cv::Vec3b>(bar.y + bar.height / 2, bar.x + bar.width - 1),
                          viridis_bgr(1.0), 1));
  // The inset's frame is drawn around the closest approach, the inset itself below.
  ASSERT_EQ(view.inset_frames.size(), 1u);
  const cv::Rect frame = view.inset_frames[0];
  EXPECT_TRUE(frame.contains(view.to_px({15, 0})));
  EXPECT_NEAR(frame.width, settings.inset_span_m * view.px_per_m, 2);
  const auto dark = [](const cv::Vec3b& c) { return c[0] < 80 && c[1] < 80 && c[2] < 80; };
  EXPECT_GT(count_pixels(view.image, cv::Rect(frame.x, frame.y, frame.width, 1), dark),
            frame.width / 2)
      << "the frame's top edge";
  ASSERT_EQ(view.insets.size(), 1u);
  const cv::Rect inset = view.insets[0];
  EXPECT_GE(inset.y, view.plot.y + view.plot.height) << "below the plot";
  EXPECT_EQ(inset.width, settings.inset_size_px);
  // Zoomed: the named trunk fills its part of the inset (0.6 m wide at 65 px/m).
  const double inset_px_per_m = settings.inset_size_px / settings.inset_span_m;
  const cv::Point trunk =
      inset.tl() +
      cv::Point(inset.width / 2, static_cast<int>(inset.height / 2 - 1.0 * inset_px_per_m));
  EXPECT_TRUE(is_grey(view.image.at<cv::Vec3b>(trunk))) << "the trunk in the inset";
}

TEST(FlightPictures, SideViewShowsOnlyWhatLiesInTheCorridor) {
  models::Scene scene = course();
  scene.obstacles.push_back(tree(10, 0.8, 0.3));  // reaches into the 1 m corridor
  scene.obstacles.push_back(tree(20, 2.0, 0.3));  // 1.7 m to the side: outside
  const auto flight = straight_flight(30);
  FlightPictureMarks marks;
  marks.title = "side";
  const FlightView view =
      draw_side_view(scene, flight, {}, marks, course_axis(scene), picture_settings());
  const auto obstacle_px = [&](double along) {
    // Above the path (z 2.5 .. 4.5), a column 0.3 m wide: trunk pixels are grey.
    const cv::Point a = view.to_px({along - 0.15, 4.5}), b = view.to_px({along + 0.15, 2.5});
    return count_pixels(view.image, cv::Rect(a, b), [](const cv::Vec3b& c) { return is_grey(c); });
  };
  EXPECT_GT(obstacle_px(10), 50) << "the trunk whose side reaches into the corridor";
  EXPECT_EQ(obstacle_px(20), 0) << "no trunk pixels for a tree outside the corridor";
  const FlightView wide = draw_side_view(scene, flight, {}, marks, course_axis(scene),
                                         picture_settings("side_corridor_half_width_m: 2.0"));
  const cv::Point a = wide.to_px({19.85, 4.5}), b = wide.to_px({20.15, 2.5});
  EXPECT_GT(count_pixels(wide.image, cv::Rect(a, b), [](const cv::Vec3b& c) { return is_grey(c); }),
            50)
      << "a 2 m corridor (the parameter) takes the tree 1.7 m to the side in";
  // Darker the nearer: the corridor shows the part of trunk 0 between 0.5 and 1.0 m
  // from the path, so it is lighter than a part on the path would be.
  const cv::Vec3b part = view.image.at<cv::Vec3b>(view.to_px({10, 3.5}));
  EXPECT_GT(part[0], 100);
  EXPECT_LT(part[0], 215);
}

TEST(FlightPictures, ContactInsetNamesTheObstacleAndMarksTheTouch) {
  models::Scene scene = course();
  scene.obstacles.push_back(tree(22, 5, 0.3));
  scene.obstacles.push_back(tree(20, 0.2, 0.3));  // in the way
  const auto flight = straight_flight(20);        // ends inside the trunk
  FlightPictureMarks marks;
  marks.title = "contact";
  marks.focus = focus_of_flight(scene, flight, 0.1, 6, &marks.contacts_not_shown);
  ASSERT_EQ(marks.focus.size(), 2u);
  const PictureFocus& contact = marks.focus[1];
  EXPECT_EQ(contact.kind, PictureFocus::Kind::kContact);
  EXPECT_EQ(contact.obstacle, "obstacle 1 (cylinder)");
  // First touch: the body (0.1 m) reaches the trunk's surface at x = 20 - sqrt(0.4^2 - 0.2^2).
  EXPECT_NEAR(contact.position_m.x(), 20 - std::sqrt(0.16 - 0.04), 2e-3);
  EXPECT_LT(contact.clearance_m, 0.0);
  const FlightView side =
      draw_side_view(scene, flight, {}, marks, course_axis(scene), picture_settings());
  ASSERT_EQ(side.inset_frames.size(), 2u);
  EXPECT_TRUE(side.inset_frames[1].contains(side.to_px({contact.position_m.x(), 1.5})));
  const auto red = [](const cv::Vec3b& c) { return c[2] > 200 && c[1] < 60 && c[0] < 60; };
  const cv::Point at = side.to_px({contact.position_m.x(), 1.5});
  EXPECT_GT(count_pixels(side.image, cv::Rect(at - cv::Point(10, 10), cv::Size(21, 21)), red), 20)
      << "the contact marker";
  EXPECT_GT(count_pixels(side.image, side.insets[1], red), 20) << "the touch in its inset";
}

TEST(FlightPictures, EscapesFromTheSummaryAreDrawnWithTheirBackOffPath) {
  const fs::path dir = fresh_dir("escape");
  {
    std::ofstream f(dir / "summary.json");
    f << R"({"plugins": {"mpc": {"mpc_escape_attempts": 1, "mpc_escape_log": [)"
      << R"({"t_s": 4.0, "phase": "attempt", "reason": "mpc: escape attempt 1 of 5"},)"
      << R"({"t_s": 2.0, "phase": "back_off", "reason": "mpc: stuck: backing off"}]}}})";
  }
  const auto escapes = read_escape_log((dir / "summary.json").string());
  ASSERT_EQ(escapes.size(), 2u);
  EXPECT_EQ(escapes[0].phase, "back_off") << "in time order";
  EXPECT_DOUBLE_EQ(escapes[0].t_s, 2.0);
  EXPECT_EQ(escapes[1].reason, "mpc: escape attempt 1 of 5");
  EXPECT_TRUE(read_escape_log((dir / "missing.json").string()).empty());

  // Forward to x = 10 by t = 2 s, back to x = 6 by t = 4 s (the back-off), then sideways.
  std::vector<TrajectorySample> flight;
  for (int i = 0; i <= 300; ++i) {
    TrajectorySample s;
    s.t_s = 0.02 * i;
    const double t = s.t_s;
    s.position_m = t <= 2   ? Eigen::Vector3d(5 * t, 0, 1.5)
                   : t <= 4 ? Eigen::Vector3d(10 - 2 * (t - 2), 0, 1.5)
                            : Eigen::Vector3d(6, 2 * (t - 4), 1.5);
    s.velocity_mps = Eigen::Vector3d(2, 0, 0);
    flight.push_back(s);
  }
  models::Scene scene = course();
  FlightPictureMarks marks;
  marks.title = "escape";
  marks.escapes = escapes;
  const FlightView view = draw_top_view(scene, flight, {}, marks, picture_settings());
  const auto orange = [](const cv::Vec3b& c) {
    return c[0] < 60 && c[1] > 110 && c[1] < 170 && c[2] > 220;
  };
  const cv::Point back_off = view.to_px({8, 0}), forward_only = view.to_px({3, 0});
  EXPECT_GT(count_pixels(view.image, cv::Rect(back_off - cv::Point(3, 5), cv::Size(7, 11)), orange),
            4)
      << "the back-off band";
  EXPECT_EQ(
      count_pixels(view.image, cv::Rect(forward_only - cv::Point(3, 5), cv::Size(7, 11)), orange),
      0)
      << "no band where the vehicle only flew forward";
  const cv::Point started = view.to_px({10, 0});
  EXPECT_GT(count_pixels(view.image, cv::Rect(started - cv::Point(8, 8), cv::Size(17, 17)), orange),
            10)
      << "the marker where the escape began";
}

TEST(FlightPictures, VerifyPlotStacksTopAndSideViews) {
  models::Scene scene = course();
  scene.obstacles.push_back(tree(10, 0, 0.5));
  std::vector<std::int64_t> t_ns;
  std::vector<Eigen::Vector3d> positions;
  for (int i = 0; i <= 20; ++i) {
    t_ns.push_back(100'000'000'000LL + 100'000'000LL * i);
    positions.emplace_back(i, 0, 2);
  }
  models::CollisionWorld world(scene);
  const auto result = models::verify_path(world, t_ns, positions, 0.1, 5);
  ASSERT_FALSE(result.clean());
  const fs::path path = fresh_dir("verify_plot") / "plot.png";
  draw_verify_plot(scene, world, t_ns, positions, result, "hit", path.string());
  const cv::Mat image = cv::imread(path.string());
  ASSERT_FALSE(image.empty());
  FlightPictureMarks marks;
  marks.course = false;
  marks.title = "x";
  int skipped = 0;
  marks.focus = focus_from_verification(scene, world, result, 6, &skipped);
  ASSERT_EQ(marks.focus.size(), 2u) << "the closest approach and the one contact";
  EXPECT_EQ(marks.focus[1].obstacle, "obstacle 0 (cylinder)");
  EXPECT_NEAR(marks.focus[1].t_s, 0.94, 1e-6) << "seconds since the first sample";
  std::vector<TrajectorySample> track;
  const FlightView top = draw_top_view(scene, track, {}, marks, picture_settings());
  EXPECT_GT(image.rows, top.image.rows) << "two views stacked";
  EXPECT_GE(image.cols, 900);
}

// Every pixel back exactly through cv::imread (libpng, independent of our encoder), for
// grey, BGR and BGRA, odd sizes, random pixels (Sub-filter wrap-around) and a flat plot.
TEST(PngWriter, RoundTripsThroughImreadExactly) {
  const fs::path dir = fresh_dir("png");
  cv::RNG rng(7);
  for (const int type : {CV_8UC1, CV_8UC3, CV_8UC4}) {
    for (const cv::Size size : {cv::Size(1, 1), cv::Size(37, 5), cv::Size(301, 123)}) {
      cv::Mat noise(size, type);
      rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
      cv::Mat plot(size, type, cv::Scalar::all(255));
      cv::line(plot, {0, 0}, {size.width - 1, size.height - 1}, cv::Scalar(10, 120, 250, 77), 2);
      for (const cv::Mat& image : {noise, plot}) {
        const std::string path = (dir / "round_trip.png").string();
        write_png(image, path);
        const cv::Mat back = cv::imread(path, cv::IMREAD_UNCHANGED);
        ASSERT_EQ(back.type(), image.type()) << "type " << type << " size " << size;
        ASSERT_EQ(back.size(), image.size());
        EXPECT_EQ(cv::norm(back, image, cv::NORM_INF), 0.0) << "type " << type << " size " << size;
      }
    }
  }
  // A region of a larger image (rows not contiguous) is written as what it shows.
  cv::Mat big(40, 50, CV_8UC3);
  rng.fill(big, cv::RNG::UNIFORM, 0, 256);
  const cv::Mat region = big(cv::Rect(3, 4, 20, 10));
  write_png(region, (dir / "region.png").string());
  EXPECT_EQ(cv::norm(cv::imread((dir / "region.png").string(), cv::IMREAD_UNCHANGED), region,
                     cv::NORM_INF),
            0.0);
}

TEST(PngWriter, ErrorsNameThePath) {
  const std::string missing = (fresh_dir("png_err") / "no_such_dir" / "x.png").string();
  try {
    write_png(cv::Mat(4, 4, CV_8UC3, cv::Scalar::all(0)), missing);
    FAIL() << "writing into a missing directory is an error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  EXPECT_THROW(write_png(cv::Mat(4, 4, CV_32FC1, cv::Scalar::all(0)), missing), ConfigError)
      << "float images";
}

TEST(FlightRunFolder, ReadsColumnsByNameAndSkipsACutLastLine) {
  const fs::path dir = fresh_dir("csv");
  {
    std::ofstream f(dir / "trajectory.csv");
    f << "t_s,px,py,pz,qw,qx,qy,qz,vx,vy,vz,ax,ay,az\n"
      << "0.000000,1,2,3,1,0,0,0,4,5,6,0,0,9.81\n"
      << "0.002000,1.5,2,3,1,0,0,0,4,5,6,0,0,9.81\n"
      << "0.004000,2.0,2,3,1,0";  // a run killed mid-line
  }
  const auto rows = read_trajectory_csv((dir / "trajectory.csv").string());
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_DOUBLE_EQ(rows[1].position_m.x(), 1.5);
  EXPECT_DOUBLE_EQ(rows[1].velocity_mps.z(), 6.0);
  {
    std::ofstream f(dir / "bad.csv");
    f << "t_s,px,py,pz,vx,vy,vz\n0,1,2,3,4,5,6\n0.1,x,2,3,4,5,6\n0.2,1,2,3,4,5,6\n";
  }
  try {
    read_trajectory_csv((dir / "bad.csv").string());
    FAIL() << "a malformed row in the middle is an error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:3"), std::string::npos) << e.what();
  }
  {
    std::ofstream f(dir / "horizons.csv");
    f << "t_s,k,px,py,pz,vx,vy,vz\n0,0,0,0,1,0,0,0\n0,1,1,0,1,0,0,0\n1,0,5,0,1,0,0,0\n";
  }
  const auto horizons = read_horizons_csv((dir / "horizons.csv").string());
  ASSERT_EQ(horizons.size(), 2u);
  EXPECT_EQ(horizons[0].position_m.size(), 2u);
  EXPECT_DOUBLE_EQ(horizons[1].position_m[0].x(), 5.0);
}

}  // namespace
}  // namespace kestrel::flight
