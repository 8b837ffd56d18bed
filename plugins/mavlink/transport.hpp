#pragma once
// Byte transports of the MAVLink link: UDP (PX4's offboard port) and a serial device
// (termios, raw 8N1). Both are non-blocking file descriptors the link's I/O thread polls;
// nothing here runs on the real-time path.
//
// UDP: bound to bind_address:port; datagrams go to the remote address when one is known:
// configured, or the source of the autopilot's HEARTBEAT (lock_remote_to_last_source()).
// Serial: `device` opened O_NOCTTY | O_NONBLOCK, raw mode, `baud` (a termios B* rate).
// Constructors throw ConfigError naming the address / device and errno's text.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include <netinet/in.h>

namespace kestrel::mavlink {

class Transport {
 public:
  virtual ~Transport() = default;
  virtual int fd() const = 0;
  // Reads what is available (non-blocking): bytes read, 0 when nothing, -1 on an error.
  virtual long receive(std::uint8_t* buffer, std::size_t capacity) = 0;
  // Sends one frame; false when it could not (no remote yet, or the OS refused).
  virtual bool send(const std::uint8_t* data, std::size_t n) = 0;
  // UDP: take the source of the last datagram received as the remote. Serial: no-op.
  virtual void lock_remote_to_last_source() {}
  virtual bool has_remote() const { return true; }
  virtual std::string describe() const = 0;
};

class UdpTransport final : public Transport {
 public:
  // remote_address "" = learned; port 0 binds an ephemeral port (tests).
  UdpTransport(const std::string& bind_address, int port, const std::string& remote_address,
               int remote_port);
  ~UdpTransport() override;
  int fd() const override { return fd_; }
  long receive(std::uint8_t* buffer, std::size_t capacity) override;
  bool send(const std::uint8_t* data, std::size_t n) override;
  void lock_remote_to_last_source() override;
  bool has_remote() const override { return has_remote_; }
  std::string describe() const override;
  int bound_port() const;

 private:
  int fd_ = -1;
  bool fixed_remote_ = false;
  bool has_remote_ = false;
  sockaddr_in remote_{};
  sockaddr_in last_source_{};
  bool have_last_source_ = false;
};

class SerialTransport final : public Transport {
 public:
  SerialTransport(const std::string& device, int baud);
  ~SerialTransport() override;
  int fd() const override { return fd_; }
  long receive(std::uint8_t* buffer, std::size_t capacity) override;
  bool send(const std::uint8_t* data, std::size_t n) override;
  std::string describe() const override { return device_; }

 private:
  int fd_ = -1;
  std::string device_;
};

// The termios speed constant of a baud rate; 0 for a rate termios does not have.
unsigned baud_constant(int baud);

}  // namespace kestrel::mavlink
