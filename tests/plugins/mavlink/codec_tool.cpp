// The C++ end of the node-mavlink cross-check (crosscheck.mjs drives it):
//   mavlink_codec_tool encode               one JSON line per frame we encode:
//                                           {"msgid":N,"frame":"<hex>","fields":{...}}
//   mavlink_codec_tool decode FILE SEED     feeds FILE to the parser in random chunks (1..300
//                                           bytes, seeded) and prints one JSON line per frame
//                                           decoded, then {"counters":{...}}
// Floats are printed with 9 significant digits (round-trips a float32 exactly).
#include <cstdio>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "plugins/mavlink/codec.hpp"

namespace kestrel::mavlink {
namespace {

class Json {
 public:
  void field(const char* name, double v) { add(name, num(v)); }
  void field(const char* name, std::uint64_t v) { add(name, "\"" + std::to_string(v) + "\""); }
  void field_int(const char* name, long long v) { add(name, std::to_string(v)); }
  template <std::size_t N>
  void field(const char* name, const std::array<float, N>& a) {
    std::string s = "[";
    for (std::size_t i = 0; i < N; ++i) s += (i ? "," : "") + num(a[i]);
    add(name, s + "]");
  }
  std::string text() const { return "{" + body_ + "}"; }

 private:
  static std::string num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
  }
  void add(const char* name, const std::string& value) {
    if (!body_.empty()) body_ += ",";
    body_ += "\"" + std::string(name) + "\":" + value;
  }
  std::string body_;
};

std::string fields_of(const Heartbeat& m) {
  Json j;
  j.field_int("custom_mode", m.custom_mode);
  j.field_int("type", m.type);
  j.field_int("autopilot", m.autopilot);
  j.field_int("base_mode", m.base_mode);
  j.field_int("system_status", m.system_status);
  j.field_int("mavlink_version", m.mavlink_version);
  return j.text();
}
std::string fields_of(const AttitudeQuaternion& m) {
  Json j;
  j.field_int("time_boot_ms", m.time_boot_ms);
  j.field("q1", m.q1);
  j.field("q2", m.q2);
  j.field("q3", m.q3);
  j.field("q4", m.q4);
  j.field("rollspeed", m.rollspeed);
  j.field("pitchspeed", m.pitchspeed);
  j.field("yawspeed", m.yawspeed);
  j.field("repr_offset_q", m.repr_offset_q);
  return j.text();
}
std::string fields_of(const LocalPositionNed& m) {
  Json j;
  j.field_int("time_boot_ms", m.time_boot_ms);
  j.field("x", m.x);
  j.field("y", m.y);
  j.field("z", m.z);
  j.field("vx", m.vx);
  j.field("vy", m.vy);
  j.field("vz", m.vz);
  return j.text();
}
std::string fields_of(const CommandLong& m) {
  Json j;
  j.field("param1", m.param1);
  j.field("param2", m.param2);
  j.field("param3", m.param3);
  j.field("param4", m.param4);
  j.field("param5", m.param5);
  j.field("param6", m.param6);
  j.field("param7", m.param7);
  j.field_int("command", m.command);
  j.field_int("target_system", m.target_system);
  j.field_int("target_component", m.target_component);
  j.field_int("confirmation", m.confirmation);
  return j.text();
}
std::string fields_of(const SetAttitudeTarget& m) {
  Json j;
  j.field_int("time_boot_ms", m.time_boot_ms);
  j.field("q", m.q);
  j.field("body_roll_rate", m.body_roll_rate);
  j.field("body_pitch_rate", m.body_pitch_rate);
  j.field("body_yaw_rate", m.body_yaw_rate);
  j.field("thrust", m.thrust);
  j.field_int("target_system", m.target_system);
  j.field_int("target_component", m.target_component);
  j.field_int("type_mask", m.type_mask);
  j.field("thrust_body", m.thrust_body);
  return j.text();
}
std::string fields_of(const SetPositionTargetLocalNed& m) {
  Json j;
  j.field_int("time_boot_ms", m.time_boot_ms);
  j.field("x", m.x);
  j.field("y", m.y);
  j.field("z", m.z);
  j.field("vx", m.vx);
  j.field("vy", m.vy);
  j.field("vz", m.vz);
  j.field("afx", m.afx);
  j.field("afy", m.afy);
  j.field("afz", m.afz);
  j.field("yaw", m.yaw);
  j.field("yaw_rate", m.yaw_rate);
  j.field_int("type_mask", m.type_mask);
  j.field_int("target_system", m.target_system);
  j.field_int("target_component", m.target_component);
  j.field_int("coordinate_frame", m.coordinate_frame);
  return j.text();
}
std::string fields_of(const Odometry& m) {
  Json j;
  j.field("time_usec", m.time_usec);
  j.field("x", m.x);
  j.field("y", m.y);
  j.field("z", m.z);
  j.field("q", m.q);
  j.field("vx", m.vx);
  j.field("vy", m.vy);
  j.field("vz", m.vz);
  j.field("rollspeed", m.rollspeed);
  j.field("pitchspeed", m.pitchspeed);
  j.field("yawspeed", m.yawspeed);
  j.field("pose_covariance", m.pose_covariance);
  j.field("velocity_covariance", m.velocity_covariance);
  j.field_int("frame_id", m.frame_id);
  j.field_int("child_frame_id", m.child_frame_id);
  j.field_int("reset_counter", m.reset_counter);
  j.field_int("estimator_type", m.estimator_type);
  j.field_int("quality", m.quality);
  return j.text();
}

std::string hex(const std::uint8_t* b, std::size_t n) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    s += digits[b[i] >> 4];
    s += digits[b[i] & 15];
  }
  return s;
}

template <typename T>
void emit(Encoder& enc, const T& m) {
  std::uint8_t buf[kMaxFrameBytes];
  const std::size_t n = enc.encode(m, buf);
  std::printf("{\"msgid\":%u,\"frame\":\"%s\",\"fields\":%s}\n", message_id<T>(),
              hex(buf, n).c_str(), fields_of(m).c_str());
}

int encode_all() {
  Encoder enc(1, kMavCompIdOnboardComputer);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> f(-100.0f, 100.0f);
  std::uniform_int_distribution<int> u8(0, 255);
  for (int i = 0; i < 20; ++i) {
    // Every other instance leaves its trailing fields zero, so trimming is exercised.
    const bool sparse = i % 2 == 1;
    Heartbeat hb;
    hb.custom_mode = static_cast<std::uint32_t>(rng());
    hb.type = kMavTypeOnboardController;
    hb.autopilot = kMavAutopilotInvalid;
    hb.base_mode = static_cast<std::uint8_t>(u8(rng));
    hb.system_status = sparse ? 0 : kMavStateActive;
    hb.mavlink_version = sparse ? 0 : 3;
    emit(enc, hb);
    AttitudeQuaternion aq;
    aq.time_boot_ms = static_cast<std::uint32_t>(rng());
    aq.q1 = f(rng);
    aq.q2 = f(rng);
    aq.q3 = f(rng);
    aq.q4 = f(rng);
    aq.rollspeed = f(rng);
    aq.pitchspeed = f(rng);
    aq.yawspeed = sparse ? 0 : f(rng);
    if (!sparse) aq.repr_offset_q = {f(rng), f(rng), f(rng), f(rng)};
    emit(enc, aq);
    LocalPositionNed lp;
    lp.time_boot_ms = static_cast<std::uint32_t>(rng());
    lp.x = f(rng);
    lp.y = f(rng);
    lp.z = f(rng);
    lp.vx = f(rng);
    lp.vy = f(rng);
    lp.vz = sparse ? 0 : f(rng);
    emit(enc, lp);
    CommandLong cl;
    cl.param1 = f(rng);
    cl.param2 = f(rng);
    cl.param7 = f(rng);
    cl.command = static_cast<std::uint16_t>(rng());
    cl.target_system = static_cast<std::uint8_t>(u8(rng));
    cl.target_component = static_cast<std::uint8_t>(u8(rng));
    cl.confirmation = sparse ? 0 : static_cast<std::uint8_t>(u8(rng));
    emit(enc, cl);
    SetAttitudeTarget at;
    at.time_boot_ms = static_cast<std::uint32_t>(rng());
    at.q = {f(rng), f(rng), f(rng), f(rng)};
    at.body_yaw_rate = f(rng);
    at.thrust = f(rng);
    at.target_system = 1;
    at.target_component = 1;
    at.type_mask = static_cast<std::uint8_t>(u8(rng));
    if (!sparse) at.thrust_body = {f(rng), f(rng), f(rng)};
    emit(enc, at);
    SetPositionTargetLocalNed sp;
    sp.time_boot_ms = static_cast<std::uint32_t>(rng());
    sp.x = f(rng);
    sp.y = f(rng);
    sp.z = f(rng);
    sp.vx = f(rng);
    sp.vy = f(rng);
    sp.vz = f(rng);
    sp.afx = f(rng);
    sp.afy = f(rng);
    sp.afz = f(rng);
    sp.yaw = f(rng);
    sp.yaw_rate = f(rng);
    sp.type_mask = static_cast<std::uint16_t>(rng() & 0x0FFF);
    sp.target_system = 1;
    sp.target_component = 1;
    sp.coordinate_frame = sparse ? 0 : kMavFrameLocalNed;
    emit(enc, sp);
    Odometry o;
    o.time_usec = (static_cast<std::uint64_t>(rng()) << 32) | rng();
    o.x = f(rng);
    o.y = f(rng);
    o.z = f(rng);
    o.q = {f(rng), f(rng), f(rng), f(rng)};
    o.vx = f(rng);
    o.vy = f(rng);
    o.vz = f(rng);
    o.rollspeed = f(rng);
    o.pitchspeed = f(rng);
    o.yawspeed = f(rng);
    for (float& c : o.pose_covariance) c = f(rng);
    if (!sparse)
      for (float& c : o.velocity_covariance) c = f(rng);
    o.frame_id = kMavFrameLocalNed;
    o.child_frame_id = sparse ? 0 : kMavFrameBodyFrd;
    if (!sparse) {
      o.reset_counter = static_cast<std::uint8_t>(u8(rng));
      o.estimator_type = static_cast<std::uint8_t>(u8(rng) % 9);
      o.quality = static_cast<std::int8_t>(u8(rng) % 101);
    }
    emit(enc, o);
  }
  return 0;
}

template <typename T>
void print_decoded(const Frame& f) {
  T m;
  decode(f, m);
  std::printf("{\"msgid\":%u,\"version\":%d,\"seq\":%d,\"sysid\":%d,\"compid\":%d,\"fields\":%s}\n",
              f.msgid, f.version, f.seq, f.sysid, f.compid, fields_of(m).c_str());
}

int decode_file(const char* path, unsigned seed) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "kestrel: %s: cannot open\n", path);
    return 2;
  }
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                        std::istreambuf_iterator<char>());
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::size_t> chunk(1, 300);
  Parser parser;
  auto on_frame = [](const Frame& f) {
    switch (f.msgid) {
      case kHeartbeat: print_decoded<Heartbeat>(f); break;
      case kAttitudeQuaternion: print_decoded<AttitudeQuaternion>(f); break;
      case kLocalPositionNed: print_decoded<LocalPositionNed>(f); break;
      case kCommandLong: print_decoded<CommandLong>(f); break;
      case kSetAttitudeTarget: print_decoded<SetAttitudeTarget>(f); break;
      case kSetPositionTargetLocalNed: print_decoded<SetPositionTargetLocalNed>(f); break;
      case kOdometry: print_decoded<Odometry>(f); break;
      default: break;
    }
  };
  for (std::size_t i = 0; i < bytes.size();) {
    const std::size_t n = std::min(chunk(rng), bytes.size() - i);
    parser.feed(bytes.data() + i, n, on_frame);
    i += n;
  }
  // The stream goes on (a link does): zeros complete a frame a junk start byte near the
  // end declared, so it is rejected and the frames behind it are found.
  const std::vector<std::uint8_t> tail(kMaxFrameBytes, 0);
  parser.feed(tail.data(), tail.size(), on_frame);
  const ParserCounters& c = parser.counters();
  std::printf(
      "{\"counters\":{\"frames\":%llu,\"unknown\":%llu,\"bad_crc\":%llu,\"incompatible\":%llu,"
      "\"junk_bytes\":%llu}}\n",
      static_cast<unsigned long long>(c.frames), static_cast<unsigned long long>(c.unknown),
      static_cast<unsigned long long>(c.bad_crc), static_cast<unsigned long long>(c.incompatible),
      static_cast<unsigned long long>(c.junk_bytes));
  return 0;
}

}  // namespace
}  // namespace kestrel::mavlink

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "encode") return kestrel::mavlink::encode_all();
  if (mode == "decode" && argc == 4)
    return kestrel::mavlink::decode_file(argv[2], static_cast<unsigned>(std::stoul(argv[3])));
  std::fprintf(stderr, "usage: mavlink_codec_tool encode | decode FILE SEED\n");
  return 2;
}
