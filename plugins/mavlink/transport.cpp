#include "plugins/mavlink/transport.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "executive/base/error.hpp"

namespace kestrel::mavlink {
namespace {

sockaddr_in address_of(const std::string& host, int port, const char* what) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1)
    throw ConfigError(std::string("mavlink: ") + what + ": not an IPv4 address (got '" + host +
                      "')");
  return a;
}

}  // namespace

UdpTransport::UdpTransport(const std::string& bind_address, int port,
                           const std::string& remote_address, int remote_port) {
  if (port < 0 || port > 65535)
    throw ConfigError("mavlink: udp_port: must be 0..65535 (got " + std::to_string(port) + ")");
  const sockaddr_in local = address_of(bind_address, port, "udp_bind_address");
  if (!remote_address.empty()) {
    if (remote_port <= 0 || remote_port > 65535)
      throw ConfigError("mavlink: remote_port: must be 1..65535 with remote_address (got " +
                        std::to_string(remote_port) + ")");
    remote_ = address_of(remote_address, remote_port, "remote_address");
    fixed_remote_ = has_remote_ = true;
  }
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw ConfigError(std::string("mavlink: socket: ") + std::strerror(errno));
  const int one = 1;
  ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
    const int e = errno;
    ::close(fd_);
    throw ConfigError("mavlink: cannot bind udp " + bind_address + ":" + std::to_string(port) +
                      ": " + std::strerror(e));
  }
}

UdpTransport::~UdpTransport() {
  if (fd_ >= 0) ::close(fd_);
}

long UdpTransport::receive(std::uint8_t* buffer, std::size_t capacity) {
  sockaddr_in from{};
  socklen_t len = sizeof from;
  const ssize_t n = ::recvfrom(fd_, buffer, capacity, 0, reinterpret_cast<sockaddr*>(&from), &len);
  if (n < 0) return (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) ? 0 : -1;
  last_source_ = from;
  have_last_source_ = true;
  return n;
}

bool UdpTransport::send(const std::uint8_t* data, std::size_t n) {
  if (!has_remote_) return false;
  const ssize_t sent =
      ::sendto(fd_, data, n, 0, reinterpret_cast<const sockaddr*>(&remote_), sizeof remote_);
  return sent == static_cast<ssize_t>(n);
}

void UdpTransport::lock_remote_to_last_source() {
  if (fixed_remote_ || !have_last_source_) return;
  remote_ = last_source_;
  has_remote_ = true;
}

std::string UdpTransport::describe() const {
  char buf[64];
  if (!has_remote_) return "udp port " + std::to_string(bound_port()) + " (remote not known yet)";
  inet_ntop(AF_INET, &remote_.sin_addr, buf, sizeof buf);
  return "udp port " + std::to_string(bound_port()) + " <-> " + buf + ":" +
         std::to_string(ntohs(remote_.sin_port));
}

int UdpTransport::bound_port() const {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0) return -1;
  return ntohs(a.sin_port);
}

unsigned baud_constant(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 500000: return B500000;
    case 921600: return B921600;
    case 1000000: return B1000000;
    case 1500000: return B1500000;
    case 2000000: return B2000000;
    case 3000000: return B3000000;
    default: return 0;
  }
}

SerialTransport::SerialTransport(const std::string& device, int baud) : device_(device) {
  const unsigned speed = baud_constant(baud);
  if (speed == 0)
    throw ConfigError("mavlink: serial_baud: not a termios rate (got " + std::to_string(baud) +
                      "; 9600, 57600, 115200, 921600, ... 3000000)");
  fd_ = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0)
    throw ConfigError("mavlink: serial_device: cannot open '" + device +
                      "': " + std::strerror(errno));
  termios tio{};
  if (::tcgetattr(fd_, &tio) != 0) {
    const int e = errno;
    ::close(fd_);
    throw ConfigError("mavlink: serial_device: '" + device +
                      "' is not a terminal: " + std::strerror(e));
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~(CSTOPB | CRTSCTS);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  ::cfsetispeed(&tio, speed);
  ::cfsetospeed(&tio, speed);
  if (::tcsetattr(fd_, TCSANOW, &tio) != 0) {
    const int e = errno;
    ::close(fd_);
    throw ConfigError("mavlink: serial_device: cannot configure '" + device +
                      "': " + std::strerror(e));
  }
}

SerialTransport::~SerialTransport() {
  if (fd_ >= 0) ::close(fd_);
}

long SerialTransport::receive(std::uint8_t* buffer, std::size_t capacity) {
  const ssize_t n = ::read(fd_, buffer, capacity);
  if (n < 0) return (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) ? 0 : -1;
  return n;
}

bool SerialTransport::send(const std::uint8_t* data, std::size_t n) {
  const ssize_t sent = ::write(fd_, data, n);
  return sent == static_cast<ssize_t>(n);
}

}  // namespace kestrel::mavlink
