// The serial transport on a pseudo-terminal (termios raw mode works on a pty; the baud
// rate is accepted and ignored there) and the transports' configuration errors.
#include "plugins/mavlink/transport.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <stdlib.h>
#include <unistd.h>

#include <string>
#include <vector>

#include "executive/base/error.hpp"
#include "plugins/mavlink/codec.hpp"

namespace kestrel::mavlink {
namespace {

long read_with_wait(Transport& t, std::uint8_t* buf, std::size_t cap) {
  pollfd p{t.fd(), POLLIN, 0};
  ::poll(&p, 1, 2000);
  return t.receive(buf, cap);
}

TEST(SerialTransport, FramesBothWaysOverAPty) {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(::grantpt(master), 0);
  ASSERT_EQ(::unlockpt(master), 0);
  const std::string slave = ::ptsname(master);
  SerialTransport serial(slave, 921600);
  EXPECT_EQ(serial.describe(), slave);

  Encoder autopilot(1, 1);
  Heartbeat hb;
  hb.type = kMavTypeQuadrotor;
  hb.autopilot = kMavAutopilotPx4;
  std::uint8_t frame[kMaxFrameBytes];
  const std::size_t n = autopilot.encode(hb, frame);
  ASSERT_EQ(::write(master, frame, n), static_cast<ssize_t>(n));
  std::uint8_t buf[512];
  const long got = read_with_wait(serial, buf, sizeof buf);
  ASSERT_EQ(got, static_cast<long>(n));
  Parser parser;
  int frames = 0;
  parser.feed(buf, static_cast<std::size_t>(got), [&](const Frame& f) {
    Heartbeat d;
    EXPECT_TRUE(decode(f, d));
    EXPECT_EQ(d.autopilot, kMavAutopilotPx4);
    ++frames;
  });
  EXPECT_EQ(frames, 1);

  Encoder us(1, kMavCompIdOnboardComputer);
  const std::size_t m = us.encode(SetPositionTargetLocalNed{}, frame);
  ASSERT_TRUE(serial.send(frame, m));
  pollfd p{master, POLLIN, 0};
  ASSERT_GT(::poll(&p, 1, 2000), 0);
  EXPECT_EQ(::read(master, buf, sizeof buf), static_cast<ssize_t>(m));
  ::close(master);
}

TEST(SerialTransport, BadBaudAndMissingDeviceAreConfigErrors) {
  EXPECT_EQ(baud_constant(12345), 0u);
  EXPECT_NE(baud_constant(921600), 0u);
  try {
    SerialTransport bad("/dev/null", 12345);
    FAIL() << "a baud rate termios lacks must be refused";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("serial_baud"), std::string::npos) << e.what();
  }
  try {
    SerialTransport missing("/dev/kestrel-no-such-device", 57600);
    FAIL() << "a missing device must be refused";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/kestrel-no-such-device"), std::string::npos);
  }
}

TEST(UdpTransport, LearnsTheRemoteFromTheLastSource) {
  UdpTransport a("127.0.0.1", 0, "", 0);
  EXPECT_FALSE(a.has_remote());
  std::uint8_t byte = 0x42;
  EXPECT_FALSE(a.send(&byte, 1));  // nobody to send to yet
  UdpTransport b("127.0.0.1", 0, "127.0.0.1", a.bound_port());
  ASSERT_TRUE(b.send(&byte, 1));
  std::uint8_t buf[16];
  ASSERT_EQ(read_with_wait(a, buf, sizeof buf), 1);
  a.lock_remote_to_last_source();
  ASSERT_TRUE(a.has_remote());
  ASSERT_TRUE(a.send(&byte, 1));
  EXPECT_EQ(read_with_wait(b, buf, sizeof buf), 1);
  EXPECT_THROW(UdpTransport("not-an-address", 0, "", 0), ConfigError);
  EXPECT_THROW(UdpTransport("127.0.0.1", 0, "127.0.0.1", 0), ConfigError);
}

}  // namespace
}  // namespace kestrel::mavlink
