// The pictures of a flight show what happened where: obstacles, the path coloured by
// speed, horizons, start/goal and the contact; the run-folder readers survive a cut line;
// our PNG writer's files read back (through OpenCV's libpng reader) pixel for pixel.
#include "executive/flight/pictures.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "executive/base/error.hpp"
#include "executive/flight/png_writer.hpp"

namespace kestrel::flight {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("kestrel_flight_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

bool is_grey(const cv::Vec3b& c) { return c[0] == c[1] && c[1] == c[2] && c[0] < 200; }
bool is_white(const cv::Vec3b& c) { return c[0] == 255 && c[1] == 255 && c[2] == 255; }

TEST(FlightPictures, DrawObstaclesPathAndContactWhereTheyAre) {
  models::Scene scene;
  scene.start = Eigen::Vector3d(0, 0, 1.5);
  scene.goal = Eigen::Vector3d(30, 0, 1.5);
  models::Cylinder tree;
  tree.center = Eigen::Vector3d(15, 3, 2.5);
  tree.radius_m = 0.8;
  tree.height_m = 5.0;
  scene.obstacles.push_back({tree, 0, ""});
  std::vector<TrajectorySample> flight;
  for (int i = 0; i <= 300; ++i) {
    TrajectorySample s;
    s.t_s = i * 0.01;
    s.position_m = Eigen::Vector3d(0.1 * i, 0.0, 1.5);
    s.velocity_mps = Eigen::Vector3d(2.0 + 0.02 * i, 0, 0);
    flight.push_back(s);
  }
  FlightPictureMarks marks;
  marks.title = "test flight";
  marks.contact_m = Eigen::Vector3d(20, 0, 1.5);
  const fs::path dir = fresh_dir("draw");
  const auto paths = draw_flight_pictures(scene, flight, {}, marks, dir.string());

  const cv::Mat top = cv::imread(paths.topdown);
  ASSERT_FALSE(top.empty());
  const cv::Mat side = cv::imread(paths.side);
  ASSERT_FALSE(side.empty());
  // Recover the top view's mapping from its layout: x spans [-7, 37] m (goal ring 5 m +
  // 2 m margin), y [-17, 17] m (10 m either side of the course + margin); 40 px title band.
  const double px_per_m = std::min(40.0, 1400.0 / 44.0);
  const auto at = [&](double x, double y) {
    const int u = static_cast<int>(std::lround((x + 7.0) * px_per_m));
    const int v = 40 + static_cast<int>(std::lround((17.0 - y) * px_per_m));
    return top.at<cv::Vec3b>(v, u);
  };
  EXPECT_TRUE(is_grey(at(15, 3))) << "the tree's centre is obstacle-coloured";
  EXPECT_TRUE(is_white(at(15, -3))) << "free space stays background";
  const cv::Vec3b slow = at(2, 0), fast = at(28, 0);
  EXPECT_FALSE(is_white(slow));
  EXPECT_GT(slow[0], slow[2]) << "slow is blue in the jet colour map";
  EXPECT_GT(fast[2], fast[0]) << "fast is red";
  const cv::Vec3b contact = at(20.0, 0);  // the marker covers the (orange) path there
  EXPECT_GT(contact[2], 200);
  EXPECT_LT(contact[1], 80);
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
