// models/sequence: the TUM RGB-D and 7-Scenes readers on the real ../shared/data sequences
// (poses associated by the TUM rule, checked by brute force over the whole ground truth),
// the 16-bit PNG reader against OpenCV's cv::imread, associate.py's greedy one-to-one
// matching, and every kind of bad input naming its file and line.
#include <gtest/gtest.h>

#include <unistd.h>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>

#include "executive/base/error.hpp"
#include "models/sequence/sequence.hpp"

namespace km = kestrel::models;
namespace fs = std::filesystem;

namespace {

const std::string kData = KESTREL_DATA_DIR;
const std::string kTum = kData + "/tum_fr1_rpy_48";
const std::string kSeven = kData + "/7scenes_tsdf_fusion_40";

std::string error_of(const km::SequenceOptions& o) {
  try {
    km::load_sequence(o);
  } catch (const kestrel::ConfigError& e) {
    return e.what();
  }
  return "";
}

bool any_contains(const std::vector<std::string>& v, const std::string& a, const std::string& b) {
  for (const std::string& s : v)
    if (s.find(a) != std::string::npos && s.find(b) != std::string::npos) return true;
  return false;
}

// A small TUM folder in a temp dir: three PNGs copied from the real data.
struct TempTum {
  fs::path dir;
  explicit TempTum(const std::string& name) {
    dir = fs::temp_directory_path() / ("kestrel-seq-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir / "depth");
  }
  ~TempTum() { fs::remove_all(dir); }
  void write(const std::string& name, const std::string& text) const {
    std::ofstream(dir / name) << text;
  }
  void copy_png(const std::string& name) const {
    fs::copy_file(kTum + "/depth/1305031233.534161.png", dir / "depth" / name);
  }
};

}  // namespace

TEST(SequencePng, ReadsWhatOpenCvReads) {
  for (const std::string& png :
       {kTum + "/depth/1305031233.534161.png", kSeven + "/frame-000007.depth.png"}) {
    if (!fs::exists(png)) GTEST_SKIP() << "no data at " << png;
    int w = 0, h = 0;
    std::vector<std::uint8_t> bytes;
    ASSERT_EQ(km::read_png_u16(png, w, h, bytes), "") << png;
    const cv::Mat ref = cv::imread(png, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(ref.type(), CV_16UC1);
    ASSERT_EQ(w, ref.cols);
    ASSERT_EQ(h, ref.rows);
    ASSERT_TRUE(ref.isContinuous());
    EXPECT_EQ(std::memcmp(bytes.data(), ref.data, bytes.size()), 0) << png;
  }
}

TEST(SequencePng, RefusesWhatIsNoDepthPng) {
  TempTum t("png");
  t.write("not.png", "hello");
  int w = 0, h = 0;
  std::vector<std::uint8_t> bytes;
  EXPECT_EQ(km::read_png_u16((t.dir / "not.png").string(), w, h, bytes), "not a PNG file");
  EXPECT_EQ(km::read_png_u16((t.dir / "absent.png").string(), w, h, bytes), "cannot open");
  // A truncated PNG: the first 2000 bytes of a real one.
  if (fs::exists(kTum)) {
    std::ifstream in(kTum + "/depth/1305031233.534161.png", std::ios::binary);
    std::string head(2000, '\0');
    in.read(head.data(), 2000);
    t.write("cut.png", head);
    EXPECT_EQ(km::read_png_u16((t.dir / "cut.png").string(), w, h, bytes),
              "corrupt or truncated PNG");
  }
}

TEST(SequenceAssociate, GreedyOneToOneByIncreasingDifference) {
  // Candidates (|a - b| < 0.02): a1-b0 0.001, a1-b1 0.013, a0-b0 0.015. associate.py takes
  // a1-b0 first; a1-b1 and a0-b0 then reuse a taken stamp, so a0 and a2 stay unmatched
  // (a0 -> b1 is 0.027, a2 -> b1 0.038: beyond the limit).
  const std::vector<double> a{0.985, 0.999, 1.050};
  const std::vector<double> b{1.000, 1.012, 1.2};
  const auto pairs = km::associate_by_time(a, b, 0.02);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0], std::make_pair(std::size_t{1}, std::size_t{0}));
  // With a wider limit a0 takes b1 (0.027) and a2 nothing left within 0.03.
  const auto wider = km::associate_by_time(a, b, 0.03);
  ASSERT_EQ(wider.size(), 2u);
  EXPECT_EQ(wider[0], std::make_pair(std::size_t{0}, std::size_t{1}));
  EXPECT_EQ(wider[1], std::make_pair(std::size_t{1}, std::size_t{0}));
}

TEST(SequenceTum, RealSequenceEveryFramePosedByTheNearestGroundTruth) {
  if (!fs::exists(kTum)) GTEST_SKIP() << "no data at " << kTum;
  km::SequenceOptions o;
  o.path = kTum;
  EXPECT_EQ(km::detect_sequence_layout(kTum), km::SequenceLayout::kTum);
  const km::RecordedSequence s = km::load_sequence(o);
  ASSERT_EQ(s.frames.size(), 48u);
  EXPECT_TRUE(s.warnings.empty()) << s.warnings.front();
  EXPECT_EQ(s.frames.front().t_ns, 0);
  EXPECT_NEAR(s.origin_s, 1305031233.534161, 1e-6);
  EXPECT_NEAR(1e-9 * static_cast<double>(s.frames.back().t_ns),
              1305031235.099591 - 1305031233.534161, 1e-6);
  EXPECT_EQ(s.poses.size(), 2742u);                   // groundtruth.txt, every line
  EXPECT_DOUBLE_EQ(s.frames[0].camera.fx_px, 517.3);  // Freiburg1, from the folder's name
  EXPECT_DOUBLE_EQ(s.frames[0].camera.cy_px, 255.3);
  EXPECT_EQ(s.frames[0].camera.width_px, 640);
  EXPECT_DOUBLE_EQ(s.frames[0].scale_m, 1.0 / 5000.0);
  // Independent: for each frame, the ground-truth line nearest in time, by brute force over
  // the whole file read here with plain iostreams.
  std::ifstream gt(kTum + "/groundtruth.txt");
  std::string line;
  std::vector<std::array<double, 8>> rows;
  while (std::getline(gt, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::array<double, 8> r{};
    for (double& v : r) in >> v;
    rows.push_back(r);
  }
  for (const km::SequenceFrame& f : s.frames) {
    const double t = s.origin_s + 1e-9 * static_cast<double>(f.t_ns);
    std::size_t best = 0;
    for (std::size_t i = 0; i < rows.size(); ++i)
      if (std::abs(rows[i][0] - t) < std::abs(rows[best][0] - t)) best = i;
    EXPECT_LT(std::abs(rows[best][0] - t), 0.02);
    EXPECT_NEAR(f.pose.position_m.x(), rows[best][1], 1e-12) << f.source;
    EXPECT_NEAR(f.pose.position_m.z(), rows[best][3], 1e-12) << f.source;
    EXPECT_NEAR(std::abs(f.pose.orientation.w()), std::abs(rows[best][7]), 1e-4) << f.source;
    EXPECT_EQ(f.bytes.size(), 640u * 480u * 2u);
  }
}

TEST(SequenceSevenScenes, RealSequenceFramesAtThirtyHertzWithTheFileIntrinsics) {
  if (!fs::exists(kSeven)) GTEST_SKIP() << "no data at " << kSeven;
  km::SequenceOptions o;
  o.path = kSeven;
  EXPECT_EQ(km::detect_sequence_layout(kSeven), km::SequenceLayout::kSevenScenes);
  const km::RecordedSequence s = km::load_sequence(o);
  ASSERT_EQ(s.frames.size(), 40u);
  EXPECT_TRUE(s.warnings.empty()) << s.warnings.front();
  EXPECT_EQ(s.frames[3].t_ns, 100'000'000);  // 3 / 30 Hz
  EXPECT_DOUBLE_EQ(s.frames[0].camera.fx_px, 585.0);
  EXPECT_DOUBLE_EQ(s.frames[0].camera.cx_px, 320.0);
  EXPECT_DOUBLE_EQ(s.frames[0].scale_m, 1e-3);
  // frame-000000.pose.txt: translation column.
  EXPECT_NEAR(s.frames[0].pose.position_m.x(), -3.404563400000000239e-01, 1e-12);
  EXPECT_NEAR(s.frames[0].pose.position_m.z(), 2.965691699999999931e-01, 1e-12);
  // The file's rotation block is orthonormal only to ~1e-4 (KinectFusion's float output):
  // the unit quaternion kept reproduces it to that.
  const Eigen::Matrix3d r = s.frames[0].pose.orientation.toRotationMatrix();
  EXPECT_NEAR(r(0, 0), 9.093128999999999795e-01, 1e-4);
  EXPECT_NEAR(r(1, 2), 4.527962600000000337e-02, 1e-4);
  EXPECT_NEAR(r(2, 0), 3.143392500000000145e-01, 1e-4);
}

TEST(SequenceBadInput, EachBadLineOrFileIsSkippedWithItsFileAndLine) {
  if (!fs::exists(kTum)) GTEST_SKIP() << "no data at " << kTum;
  TempTum t("fr1_bad");
  for (const char* n : {"1.0.png", "1.1.png", "1.2.png", "1.4.png"}) t.copy_png(n);
  t.write("depth/1.3.png", "not a png");
  t.write("depth.txt",
          "# timestamp filename\n"
          "1.0 depth/1.0.png\n"     // line 2: fine
          "1.1 depth/1.1.png\n"     // line 3: fine
          "1.1 depth/1.1.png\n"     // line 4: duplicate time
          "1.05 depth/1.0.png\n"    // line 5: before the previous
          "1.2 depth/absent.png\n"  // line 6: missing file
          "1.3 depth/1.3.png\n"     // line 7: not a PNG
          "1.6 depth/1.4.png\n"     // line 8: fine, after a 0.5 s gap; its pose is NaN
          "abc depth/1.2.png\n");   // line 9: no number
  t.write("groundtruth.txt",
          "# timestamp tx ty tz qx qy qz qw\n"
          "0.99 0 0 1 0 0 0 1\n"
          "1.10 0.1 0 1 0 0 0 1\n"
          "1.20 0.2 0 1 0 0 0 1\n"
          "1.30 0.3 0 1 0 0 0 1\n"
          "1.60 nan 0 1 0 0 0 1\n"  // line 6
          "1.70 0.5 0 1 0 0 0 1\n");
  km::SequenceOptions o;
  o.path = t.dir.string();
  const km::RecordedSequence s = km::load_sequence(o);
  const std::string d = (t.dir / "depth.txt").string();
  const std::string g = (t.dir / "groundtruth.txt").string();
  ASSERT_EQ(s.frames.size(), 2u);  // lines 2 and 3
  EXPECT_EQ(s.frames[1].t_ns, 100'000'000);
  EXPECT_TRUE(any_contains(s.warnings, d + ":4:", "the same as the previous"));
  EXPECT_TRUE(any_contains(s.warnings, d + ":5:", "unsorted"));
  EXPECT_TRUE(any_contains(s.warnings, d + ":6:", "cannot open"));
  EXPECT_TRUE(any_contains(s.warnings, d + ":7:", "not a PNG"));
  EXPECT_TRUE(any_contains(s.warnings, d + ":8:", "no ground-truth pose"));
  EXPECT_TRUE(any_contains(s.warnings, d + ":9:", "timestamp: not a number"));
  EXPECT_TRUE(any_contains(s.warnings, g + ":6:", "NaN"));
  // Every warning has the house form.
  for (const std::string& w : s.warnings) EXPECT_EQ(w.rfind("kestrel: ", 0), 0u) << w;
}

TEST(SequenceBadInput, AGapIsWarnedAbout) {
  if (!fs::exists(kTum)) GTEST_SKIP() << "no data at " << kTum;
  TempTum t("fr1_gap");
  t.copy_png("a.png");
  t.copy_png("b.png");
  t.write("depth.txt", "1.0 depth/a.png\n1.5 depth/b.png\n");
  t.write("groundtruth.txt", "1.0 0 0 1 0 0 0 1\n1.5 1 0 1 0 0 0 1\n");
  km::SequenceOptions o;
  o.path = t.dir.string();
  const km::RecordedSequence s = km::load_sequence(o);
  ASSERT_EQ(s.frames.size(), 2u);
  EXPECT_TRUE(any_contains(s.warnings, "depth frames: gap: 0.5 s from t = 0 s", "max_gap_s 0.1"));
}

TEST(SequenceBadInput, AKeyframeSubsetInAnotherToolsLayoutIsNamedNotGuessed) {
  // ../shared/data/tum_fr3_cabinet_kf58: TUM frames re-laid out (depth.txt numbered 0..57,
  // poses by line in truth_cam_poses.txt): refused with why, by detection and as --layout tum.
  const std::string cabinet = kData + "/tum_fr3_cabinet_kf58";
  if (!fs::exists(cabinet)) GTEST_SKIP() << "no data at " << cabinet;
  km::SequenceOptions o;
  o.path = cabinet;
  const std::string want = cabinet +
                           ": not a TUM RGB-D sequence: a keyframe subset re-laid out by another "
                           "tool (depth.txt's timestamps are frame numbers 0, 1, 2, ...";
  EXPECT_EQ(error_of(o).rfind(want, 0), 0u) << error_of(o);
  o.layout = km::SequenceLayout::kTum;
  EXPECT_EQ(error_of(o).rfind(want, 0), 0u) << error_of(o);
  EXPECT_NE(error_of(o).find("truth_cam_poses.txt"), std::string::npos);
  // A TUM folder that only lost its groundtruth.txt says that.
  TempTum t("no_gt");
  t.write("depth.txt", "1.0 depth/a.png\n");
  o.path = t.dir.string();
  o.layout = km::SequenceLayout::kAuto;
  EXPECT_EQ(error_of(o), o.path +
                             ": depth.txt but no groundtruth.txt: a TUM RGB-D sequence needs "
                             "both (its poses are associated with the depth frames by time)");
}

TEST(SequenceBadInput, UnusableSequencesAreErrorsNamingTheFile) {
  if (!fs::exists(kTum)) GTEST_SKIP() << "no data at " << kTum;
  TempTum t("fr1_none");
  km::SequenceOptions o;
  o.path = t.dir.string();
  EXPECT_NE(error_of(o).find("not a sequence: looked for depth.txt + groundtruth.txt"),
            std::string::npos)
      << error_of(o);
  t.write("depth.txt", "1.0 depth/absent.png\n");
  t.write("groundtruth.txt", "1.0 0 0 1 0 0 0 1\n1.1 0 0 1 0 0 0 1\n");
  EXPECT_NE(error_of(o).find(": no usable depth frame"), std::string::npos) << error_of(o);
  o.path = (t.dir / "nothing-here").string();
  EXPECT_NE(error_of(o).find("no such file or folder"), std::string::npos) << error_of(o);
  // A TUM folder whose name says no Freiburg camera needs the intrinsics.
  TempTum u("unnamed");
  u.copy_png("a.png");
  u.write("depth.txt", "1.0 depth/a.png\n");
  u.write("groundtruth.txt", "1.0 0 0 1 0 0 0 1\n1.1 0 0 1 0 0 0 1\n");
  o.path = u.dir.string();
  EXPECT_NE(error_of(o).find("cannot tell the camera"), std::string::npos) << error_of(o);
  o.camera = km::SequenceCamera{0, 0, 500, 500, 320, 240};
  EXPECT_EQ(error_of(o), "");
  // A bag without the ROS loader registered (this test links no plugin).
  t.write("x.bag", "");
  o.path = (t.dir / "x.bag").string();
  EXPECT_NE(error_of(o).find("ROS bags need Kestrel built with ROS 1"), std::string::npos)
      << error_of(o);
}
