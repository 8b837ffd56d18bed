// The ULog reader against PX4's reference reader (pyulog's published outputs for five real
// logs), against logs built here message by message, and against damage (truncation at many
// offsets, flipped bytes): never a crash, never a hang, the samples before the damage kept.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>

#include "executive/base/error.hpp"
#include "models/trajectory/trajectory.hpp"
#include "models/trajectory/trajectory_ulog.hpp"
#include "models/ulog/px4_events.hpp"
#include "models/ulog/python_format.hpp"
#include "models/ulog/ulog.hpp"
#include "models/ulog/ulog_report.hpp"

namespace km = kestrel::models;

namespace {

const std::string kDir = std::string(KESTREL_DATA_DIR) + "/px4_ulog/";

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Python's str.strip(), which pyulog's own test applies to both sides.
std::string strip(const std::string& s) {
  const char* ws = " \t\n\r\x0b\x0c";
  const auto first = s.find_first_not_of(ws);
  if (first == std::string::npos) return {};
  return s.substr(first, s.find_last_not_of(ws) - first + 1);
}

#define REQUIRE_DATA()                                  \
  if (!std::filesystem::exists(kDir + "sample.ulg")) {  \
    GTEST_SKIP() << "real ULogs not found in " << kDir; \
  }

// The first line where two texts differ, for a readable failure.
std::string first_difference(const std::string& a, const std::string& b) {
  std::istringstream sa(a), sb(b);
  std::string la, lb;
  for (int line = 1;; ++line) {
    const bool ga = static_cast<bool>(std::getline(sa, la));
    const bool gb = static_cast<bool>(std::getline(sb, lb));
    if (!ga && !gb) return "identical";
    if (la != lb || ga != gb)
      return "line " + std::to_string(line) + ":\n  ours:      " + la.substr(0, 300) +
             "\n  reference: " + lb.substr(0, 300);
  }
}

// ---- A ULog writer for hand-made logs -------------------------------------------------
class Writer {
 public:
  explicit Writer(std::uint64_t start_us = 1000) {
    bytes_ = std::string("ULog\x01\x12\x35\x01", 8);
    put(start_us);
  }
  template <typename T>
  void put(T v) {
    bytes_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void message(char type, const std::string& body) {
    put(static_cast<std::uint16_t>(body.size()));
    bytes_ += type;
    bytes_ += body;
  }
  void flag_bits(std::uint8_t incompat0, std::array<std::uint64_t, 3> offsets) {
    std::string b(16, '\0');
    b[8] = static_cast<char>(incompat0);
    for (auto o : offsets) b.append(reinterpret_cast<const char*>(&o), 8);
    message('B', b);
  }
  void info(const std::string& type_key, const std::string& value) {
    message('I', std::string(1, static_cast<char>(type_key.size())) + type_key + value);
  }
  void add(std::uint8_t multi_id, std::uint16_t msg_id, const std::string& name) {
    std::string b(1, static_cast<char>(multi_id));
    b.append(reinterpret_cast<const char*>(&msg_id), 2);
    message('A', b + name);
  }
  void data(std::uint16_t msg_id, const std::string& payload) {
    message('D', std::string(reinterpret_cast<const char*>(&msg_id), 2) + payload);
  }
  template <typename T>
  static std::string raw(T v) {
    return std::string(reinterpret_cast<const char*>(&v), sizeof v);
  }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

// A position + attitude log: NED position (t, 1 + t, -2 t), identity attitude (FRD = NED).
std::string position_log(int samples) {
  Writer w;
  w.flag_bits(0, {0, 0, 0});
  w.message('F', "vehicle_local_position:uint64_t timestamp;float x;float y;float z;");
  w.message('F', "vehicle_attitude:uint64_t timestamp;float[4] q;");
  w.info("char[3] sys_name", "PX4");
  w.add(0, 1, "vehicle_local_position");
  w.add(0, 2, "vehicle_attitude");
  for (int i = 0; i < samples; ++i) {
    const std::uint64_t t = 1'000'000 + 100'000ull * i;
    const float s = 0.1f * static_cast<float>(i);
    w.data(1, Writer::raw(t) + Writer::raw(s) + Writer::raw(1.0f + s) + Writer::raw(-2.0f * s));
    w.data(2, Writer::raw(t) + Writer::raw(1.0f) + Writer::raw(0.0f) + Writer::raw(0.0f) +
                  Writer::raw(0.0f));
  }
  return w.bytes();
}

}  // namespace

// ---- pyulog's published outputs ---------------------------------------------------------

TEST(UlogReference, InfoMatchesPyulogForEveryReferenceFile) {
  REQUIRE_DATA();
  for (const char* name : {"sample", "sample_appended_multiple"}) {
    const km::UlogFile log = km::read_ulog(kDir + name + ".ulg");
    const std::string ours = strip(km::ulog_info_report(log, /*verbose=*/true));
    const std::string reference = strip(read_file(kDir + name + "_info.txt"));
    EXPECT_EQ(ours, reference) << name << ": " << first_difference(ours, reference);
    EXPECT_TRUE(log.damage.empty()) << name << ": " << log.damage.front().what;
    EXPECT_EQ(log.problem_count, 0u) << name << ": " << log.problems.front();
  }
}

TEST(UlogReference, MessagesMatchPyulogForEveryReferenceFile) {
  REQUIRE_DATA();
  // pyulog decodes the events of a log without embedded definitions with PX4's published
  // ones (downloaded); we take them from the log that embeds them.
  const km::Px4EventDefinitions fallback =
      km::Px4EventDefinitions::from_file(kDir + "sample_px4_events.ulg");
  for (const char* name : {"sample", "sample_log_small", "sample_px4_events",
                           "sample_logging_tagged_and_default_params"}) {
    const km::UlogFile log = km::read_ulog(kDir + name + ".ulg");
    km::UlogMessagesOptions options;
    options.raw = true;
    options.fallback_events = &fallback;
    const std::string ours = strip(km::ulog_messages_report(log, options).text);
    const std::string reference = strip(read_file(kDir + name + "_messages.txt"));
    EXPECT_EQ(ours, reference) << name << ": " << first_difference(ours, reference);
  }
}

TEST(UlogReference, AllFiveLogsReadWithoutDamage) {
  REQUIRE_DATA();
  for (const char* name : {"sample", "sample_appended_multiple", "sample_log_small",
                           "sample_px4_events", "sample_logging_tagged_and_default_params"}) {
    const km::UlogFile log = km::read_ulog(kDir + name + ".ulg");
    EXPECT_TRUE(log.damage.empty()) << name;
    EXPECT_EQ(log.problem_count, 0u)
        << name << ": " << (log.problems.empty() ? "" : log.problems[0]);
    EXPECT_NE(log.find_topic("vehicle_local_position"), nullptr) << name;
  }
}

TEST(UlogReference, EscapedMessagesNeverCarryControlBytes) {
  REQUIRE_DATA();
  const km::UlogFile log = km::read_ulog(kDir + "sample_px4_events.ulg");
  const std::string text = km::ulog_messages_report(log, {}).text;
  for (char c : text) EXPECT_FALSE(static_cast<unsigned char>(c) < 0x20 && c != '\n');
  EXPECT_NE(text.find("[commander] \\x1b[32mReady for takeoff!\\x1b[0m"), std::string::npos);
}

TEST(UlogReference, WithoutDefinitionsTheEventTwinStringsAreShown) {
  REQUIRE_DATA();
  const km::UlogFile log = km::read_ulog(kDir + "sample_logging_tagged_and_default_params.ulg");
  const km::UlogMessagesReport report = km::ulog_messages_report(log, {});
  EXPECT_EQ(report.undecoded_events, 1u);
  EXPECT_NE(report.text.find("[logger] [logger] ./log/2022-04-29/08_45_27.ulg\n"),
            std::string::npos);
}

// ---- hand-made logs: every message type ------------------------------------------------

TEST(UlogSynthetic, NestedTypesArraysInstancesAndEveryMessageType) {
  Writer w(5000);
  w.flag_bits(0, {0, 0, 0});
  w.message('F', "wheel:float speed;uint8_t[2] flags;");
  w.message('F', "rover:uint64_t timestamp;wheel[2] wheels;int16_t[3] acc;uint8_t _padding0[3];");
  w.info("char[4] sys_name", "Test");
  w.info("float gain", Writer::raw(0.1f));
  w.message('M', std::string("\x00\x0e", 2) + "char[3] dumpxx" + "abc");
  w.message('M', std::string("\x01\x0e", 2) + "char[3] dumpxx" + "def");
  w.message('P', std::string("\x0f") + "int32_t SYS_ID1" + Writer::raw(std::int32_t{7}));
  w.message('Q', std::string("\x01\x0f") + "int32_t SYS_ID1" + Writer::raw(std::int32_t{1}));
  w.add(0, 3, "rover");
  w.add(1, 4, "rover");
  auto rover = [](std::uint64_t t, float s0, std::int16_t a) {
    return Writer::raw(t) + Writer::raw(s0) + std::string("\x01\x02", 2) + Writer::raw(2 * s0) +
           std::string("\x03\x04", 2) + Writer::raw(a) + Writer::raw(std::int16_t(a + 1)) +
           Writer::raw(std::int16_t(a + 2));
  };
  w.data(3, rover(6000, 1.5f, -7));
  w.data(4, rover(6100, 2.5f, 9));
  w.message('L', std::string("6") + Writer::raw(std::uint64_t{6200}) + "hello");
  w.message('C', std::string("4") + Writer::raw(std::uint16_t{2}) +
                     Writer::raw(std::uint64_t{6300}) + "tagged");
  w.message('O', Writer::raw(std::uint16_t{50}));
  w.message('S', std::string("\x2f\x73\x13\x20\x25\x0c\xbb\x12", 8));
  w.message('X', "future");  // a message type newer than the reader: skipped
  w.message('P', std::string("\x0f") + "int32_t SYS_ID1" + Writer::raw(std::int32_t{8}));
  w.message('R', Writer::raw(std::uint16_t{3}));
  w.data(3, rover(6400, 9.0f, 0));  // removed subscription: not kept
  w.add(0, 5, "rover");             // re-added under a new id: appended to instance 0
  w.data(5, rover(6500, 3.5f, 1));
  const km::UlogFile log = km::parse_ulog(w.bytes(), "synthetic.ulg");

  ASSERT_TRUE(log.damage.empty()) << log.damage.front().what;
  EXPECT_EQ(log.start_timestamp_us, 5000u);
  EXPECT_EQ(log.last_timestamp_us, 6500u);
  const km::UlogTopic* r0 = log.find_topic("rover", 0);
  const km::UlogTopic* r1 = log.find_topic("rover", 1);
  ASSERT_NE(r0, nullptr);
  ASSERT_NE(r1, nullptr);
  // 8 + 2 * (4 + 2) + 3 * 2 = 26 bytes; the padding at the end is not part of the message.
  EXPECT_EQ(r0->message_size, 26u);
  ASSERT_EQ(r0->samples(), 2u);
  EXPECT_EQ(r1->samples(), 1u);
  EXPECT_EQ(r0->field_index("wheels[1].flags[0]"), 5);
  EXPECT_DOUBLE_EQ(r0->as_double(0, r0->field_index("wheels[1].speed")), 3.0);
  EXPECT_EQ(r0->as_int64(0, r0->field_index("acc[2]")), -5);
  EXPECT_EQ(r0->as_int64(1, r0->field_index("wheels[0].flags[1]")), 2);
  EXPECT_EQ(r0->timestamp_us(1), 6500u);
  EXPECT_DOUBLE_EQ(r1->as_double(0, r1->field_index("wheels[0].speed")), 2.5);
  EXPECT_EQ(log.info.at("sys_name").text(), "Test");
  EXPECT_FLOAT_EQ(static_cast<float>(*log.info.at("gain").number()), 0.1f);
  ASSERT_EQ(log.info_multiple.at("dumpxx").size(), 1u);
  EXPECT_EQ(log.info_multiple.at("dumpxx")[0].size(), 2u);
  ASSERT_EQ(log.initial_parameters.size(), 1u);
  ASSERT_EQ(log.changed_parameters.size(), 1u);
  EXPECT_EQ(*log.changed_parameters[0].value.number(), 8.0);
  EXPECT_EQ(log.changed_parameters[0].timestamp_us, 6100u);
  ASSERT_EQ(log.default_parameters.size(), 1u);
  EXPECT_EQ(log.default_parameters[0].default_types, 1);
  ASSERT_EQ(log.logged.size(), 2u);
  EXPECT_TRUE(log.logged[1].tagged);
  EXPECT_EQ(log.logged[1].tag, 2);
  EXPECT_EQ(log.logged[1].text, "tagged");
  ASSERT_EQ(log.dropouts.size(), 1u);
  EXPECT_EQ(log.dropouts[0].duration_ms, 50);
  EXPECT_EQ(log.sync_messages, 1);
  // The future message type and the DATA for the removed subscription.
  EXPECT_EQ(log.problem_count, 2u);
  const std::string info = km::ulog_info_report(log, true);
  EXPECT_NE(info.find(" dumpxx: [['abc', 'def']]"), std::string::npos) << info;
  EXPECT_NE(info.find(" gain: 0.10000000149011612"), std::string::npos) << info;
  // The topic table: name (multi id, size), samples, bytes.
  std::istringstream lines(info);
  std::string line, found;
  while (std::getline(lines, line))
    if (line.find(" rover (1, 26) ") == 0) found = line;
  std::istringstream tokens(found);
  std::vector<std::string> words{std::istream_iterator<std::string>(tokens), {}};
  ASSERT_EQ(words.size(), 5u) << info;
  EXPECT_EQ(words[3], "1");
  EXPECT_EQ(words[4], "26");
}

TEST(UlogSynthetic, AppendedDataIsReadFromTheFlagBitsOffsets) {
  Writer w;
  w.flag_bits(1, {0, 0, 0});
  w.message('F', "t:uint64_t timestamp;");
  w.add(0, 1, "t");
  w.data(1, Writer::raw(std::uint64_t{2000}));
  const std::size_t appended = w.bytes().size() + 5;  // a cut message before the appended data
  w.data(1, Writer::raw(std::uint64_t{3000}));
  w.bytes().resize(appended);
  w.message('M', std::string("\x00\x0f", 2) + "char[2] hardflt" + "ok");
  // Patch the first appended offset into the FLAG_BITS message (after 16 + 3 + 16 bytes).
  const std::uint64_t offset = appended;
  std::memcpy(&w.bytes()[16 + 3 + 16], &offset, 8);
  const km::UlogFile log = km::parse_ulog(w.bytes(), "appended.ulg");
  EXPECT_TRUE(log.data_appended());
  ASSERT_EQ(log.find_topic("t")->samples(), 1u);
  ASSERT_EQ(log.info_multiple.count("hardflt"), 1u);
  EXPECT_EQ(log.info_multiple.at("hardflt")[0][0].text(), "ok");
  ASSERT_EQ(log.damage.size(), 1u);
  EXPECT_NE(
      log.damage[0].what.find("runs past the appended data at offset " + std::to_string(appended)),
      std::string::npos)
      << log.damage[0].what;
}

TEST(UlogSynthetic, UnknownIncompatibleFlagStopsReading) {
  Writer w;
  w.flag_bits(2, {0, 0, 0});
  w.message('F', "t:uint64_t timestamp;");
  const km::UlogFile log = km::parse_ulog(w.bytes(), "flags.ulg");
  ASSERT_EQ(log.damage.size(), 1u);
  EXPECT_NE(log.damage[0].what.find("incompatible flags"), std::string::npos);
  EXPECT_TRUE(log.formats.empty());
}

TEST(UlogSynthetic, AFormatThatContainsItselfIsRefusedNotRecursedForever) {
  Writer w;
  w.message('F', "loop:uint64_t timestamp;loop inner;");
  w.add(0, 1, "loop");
  w.data(1, Writer::raw(std::uint64_t{1}));
  const km::UlogFile log = km::parse_ulog(w.bytes(), "loop.ulg");
  EXPECT_EQ(log.find_topic("loop"), nullptr);
  EXPECT_GE(log.problem_count, 1u);
  EXPECT_NE(log.problems[0].find("nested deeper"), std::string::npos) << log.problems[0];
}

TEST(UlogSynthetic, ArraysOfEmptyNestedTypesDoNotMultiplyForever) {
  Writer w;
  w.message('F', "e:");
  w.message('F', "a:e[60000] x;");
  w.message('F', "b:a[60000] y;");
  w.message('F', "c:uint64_t timestamp;b[60000] z;");
  w.add(0, 1, "c");
  const km::UlogFile log = km::parse_ulog(w.bytes(), "bomb.ulg");
  EXPECT_EQ(log.find_topic("c"), nullptr);
  ASSERT_EQ(log.problems.size(), 1u);
  EXPECT_NE(log.problems[0].find("nested fields"), std::string::npos) << log.problems[0];
}

TEST(UlogSynthetic, NotAUlogIsAConfigErrorWithoutRawBytes) {
  EXPECT_THROW(km::parse_ulog(std::string("\x89PNG\r\n\x1a\n", 8), "x.png"), kestrel::ConfigError);
  try {
    km::parse_ulog(std::string("\x89PNG\r\n\x1a\n", 8), "x.png");
  } catch (const kestrel::ConfigError& e) {
    for (const char* p = e.what(); *p; ++p) EXPECT_GE(static_cast<unsigned char>(*p), 0x20);
  }
  EXPECT_EQ(km::ulog_escape(std::string("a\x1b[0m\n\xff\xc3\xa9", 9)), "a\\x1b[0m\\n\\xff\xc3\xa9");
}

TEST(UlogTrajectory, NedBecomesEnuAndMicrosecondsStayExact) {
  const km::UlogFile log = km::parse_ulog(position_log(11), "pos.ulg");
  const km::Trajectory t = km::ulog_trajectory(log, {});
  ASSERT_EQ(t.samples.size(), 11u);
  EXPECT_EQ(t.format, km::TrajectoryFormat::kUlog);
  EXPECT_TRUE(t.has_orientation);
  const auto& s = t.samples[10];
  EXPECT_EQ(s.t_ns, 2'000'000'000);
  const double x_ned = 1.0f, y_ned = 2.0f, z_ned = -2.0f;
  EXPECT_NEAR(s.position_m.x(), y_ned, 1e-6);
  EXPECT_NEAR(s.position_m.y(), x_ned, 1e-6);
  EXPECT_NEAR(s.position_m.z(), -z_ned, 1e-6);
  // Level and facing north: the nose (FLU x) points along ENU y, the body's up along ENU z.
  const Eigen::Vector3d nose = s.orientation * Eigen::Vector3d::UnitX();
  const Eigen::Vector3d up = s.orientation * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR((nose - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((up - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
}

TEST(UlogTrajectory, YawNinetyDegreesFacesEast) {
  Writer w;
  w.message('F', "vehicle_local_position:uint64_t timestamp;float x;float y;float z;");
  w.message('F', "vehicle_attitude:uint64_t timestamp;float[4] q;");
  w.add(0, 1, "vehicle_local_position");
  w.add(0, 2, "vehicle_attitude");
  const float h = static_cast<float>(std::sqrt(0.5));
  // Yaw +90 deg about NED z (down): the nose turns from north to east.
  w.data(2, Writer::raw(std::uint64_t{100}) + Writer::raw(h) + Writer::raw(0.0f) +
                Writer::raw(0.0f) + Writer::raw(h));
  w.data(1, Writer::raw(std::uint64_t{100}) + Writer::raw(0.0f) + Writer::raw(0.0f) +
                Writer::raw(0.0f));
  const km::Trajectory t = km::ulog_trajectory(km::parse_ulog(w.bytes(), "yaw.ulg"), {});
  const Eigen::Vector3d nose = t.samples[0].orientation * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((nose - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-6);
}

TEST(UlogTrajectory, RealFlightClimbsToAboutTwoMetres) {
  REQUIRE_DATA();
  const km::Trajectory t = km::load_trajectory(kDir + "sample_px4_events.ulg");
  EXPECT_EQ(t.format, km::TrajectoryFormat::kUlog);
  double top = -1e9, bottom = 1e9;
  for (const auto& s : t.samples) {
    top = std::max(top, s.position_m.z());
    bottom = std::min(bottom, s.position_m.z());
  }
  // README: vehicle_local_position z from +0.42 to -2.16 m (NED), so ENU z from -0.42 to 2.16.
  EXPECT_NEAR(top, 2.16, 0.01);
  EXPECT_NEAR(bottom, -0.42, 0.01);
  EXPECT_TRUE(t.has_orientation);
}

// ---- damage --------------------------------------------------------------------------------

TEST(UlogDamage, TruncatedLogsKeepEverySampleBeforeTheCut) {
  REQUIRE_DATA();
  const std::string full = read_file(kDir + "sample_log_small.ulg");
  const km::UlogFile whole = km::parse_ulog(full, "whole");
  const km::UlogTopic* position = whole.find_topic("vehicle_local_position");
  ASSERT_NE(position, nullptr);
  std::size_t previous = 0;
  for (std::size_t cut : {std::size_t{16}, std::size_t{17}, std::size_t{60},
                          whole.definitions_end - 1, whole.definitions_end + 7, full.size() / 4,
                          full.size() / 2, full.size() * 3 / 4, full.size() - 1}) {
    const km::UlogFile log = km::parse_ulog(std::string_view(full).substr(0, cut), "cut.ulg");
    const km::UlogTopic* p = log.find_topic("vehicle_local_position");
    const std::size_t n = p == nullptr ? 0 : p->samples();
    EXPECT_GE(n, previous) << "cut at " << cut;
    EXPECT_LE(n, position->samples());
    if (p != nullptr) {
      EXPECT_TRUE(std::equal(p->data.begin(), p->data.end(), position->data.begin()))
          << "cut at " << cut << ": samples differ from the whole file's";
    }
    previous = n;
    if (cut > 16) {
      ASSERT_FALSE(log.damage.empty()) << "cut at " << cut;
      EXPECT_LT(log.damage.back().offset, cut);
      EXPECT_NE(
          log.damage.back().what.find("the end of the file (" + std::to_string(cut) + " bytes)"),
          std::string::npos)
          << log.damage.back().what;
    }
  }
  EXPECT_GT(previous, position->samples() * 9 / 10);
}

TEST(UlogDamage, FlippedBytesNeverCrashAndKeepWholeSamples) {
  REQUIRE_DATA();
  const std::string full = read_file(kDir + "sample_log_small.ulg");
  std::mt19937 random(17);
  std::size_t damaged = 0;
  for (int trial = 0; trial < 60; ++trial) {
    std::string bytes = full;
    const int flips = 1 + trial % 8;
    for (int f = 0; f < flips; ++f) {
      const std::size_t at = 16 + random() % (bytes.size() - 16);
      bytes[at] = static_cast<char>(bytes[at] ^ (1 << (random() % 8)));
    }
    const km::UlogFile log = km::parse_ulog(bytes, "flipped.ulg");
    for (const auto& t : log.topics)
      EXPECT_EQ(t.data.size() % std::max<std::size_t>(1, t.message_size), 0u);
    damaged += log.damage.empty() && log.problem_count == 0 ? 0 : 1;
    (void)km::ulog_info_report(log, true);
    (void)km::ulog_messages_report(log, {});
  }
  EXPECT_GT(damaged, 0u);
}

TEST(UlogDamage, ACorruptSizeFieldResynchronisesAtTheNextSyncMessage) {
  REQUIRE_DATA();
  std::string bytes = read_file(kDir + "sample_log_small.ulg");
  const km::UlogFile whole = km::parse_ulog(bytes, "whole");
  // The first DATA message past the middle of the file is made to claim type 0 (never valid).
  std::size_t at = whole.definitions_end;
  while (at < bytes.size() / 2 || bytes[at + 2] != 'D') {
    std::uint16_t size = 0;
    std::memcpy(&size, &bytes[at], 2);
    at += 3 + size;
  }
  bytes[at + 2] = 0;
  const km::UlogFile log = km::parse_ulog(bytes, "zero.ulg");
  ASSERT_EQ(log.damage.size(), 1u);
  EXPECT_EQ(log.damage[0].offset, at);
  EXPECT_NE(log.damage[0].what.find("SYNC"), std::string::npos) << log.damage[0].what;
  const auto* p = log.find_topic("vehicle_local_position");
  ASSERT_NE(p, nullptr);
  EXPECT_GT(p->samples(), whole.find_topic("vehicle_local_position")->samples() / 2);
}

TEST(PythonFormat, FloatReprMatchesPython) {
  namespace py = km::python;
  EXPECT_EQ(py::float_repr(2.5), "2.5");
  EXPECT_EQ(py::float_repr(100.0), "100.0");
  EXPECT_EQ(py::float_repr(0.0001), "0.0001");
  EXPECT_EQ(py::float_repr(1e-05), "1e-05");
  EXPECT_EQ(py::float_repr(1e16), "1e+16");
  EXPECT_EQ(py::float_repr(1234567890123456.0), "1234567890123456.0");
  EXPECT_EQ(py::float_repr(-1.5e-7), "-1.5e-07");
  EXPECT_EQ(py::float_repr(static_cast<double>(0.1f)), "0.10000000149011612");
  EXPECT_EQ(py::str_repr("it's"), "\"it's\"");
  EXPECT_EQ(py::str_repr("a\nb\\"), "'a\\nb\\\\'");
  EXPECT_EQ(py::bytes_repr(std::string("\x00\xff'", 3)), "b\"\\x00\\xff'\"");
}
