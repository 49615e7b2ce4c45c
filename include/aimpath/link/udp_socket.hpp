// A non-blocking IPv4 UDP socket with poll()-based timed receive: the only place the link
// stage touches POSIX sockets.
#pragma once

#include <netinet/in.h>

#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace aimpath::link {

/// The link's clock for every timeout and deadline.
using Clock = std::chrono::steady_clock;

/// An IPv4 address and port.
struct Endpoint {
  sockaddr_in address{};
  std::uint16_t port() const;
  std::string to_string() const;  // "127.0.0.1:5000"
  bool operator==(const Endpoint& other) const;
};

/// Resolves "HOST:PORT" (numeric IPv4 or a name such as localhost; port 1..65535).
/// Throws InputError naming the text when it has no port, a bad port or an unknown host.
Endpoint parse_endpoint(std::string_view host_port);

/// The loopback address 127.0.0.1 with port.
Endpoint loopback(std::uint16_t port);

class UdpSocket {
 public:
  /// Binds to address:port (port 0 = an ephemeral port; see local_port()). Throws IoError
  /// when the socket cannot be created or bound (port in use, permission).
  explicit UdpSocket(std::uint16_t port = 0, const std::string& address = "0.0.0.0");
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  std::uint16_t local_port() const;

  /// Sends one datagram. Returns false when the kernel refused it for now (buffer full,
  /// ICMP unreachable from an earlier send): on UDP that is a loss, handled by retransmission.
  bool send_to(std::span<const std::uint8_t> bytes, const Endpoint& to);

  struct Received {
    std::size_t size = 0;
    Endpoint from;
  };
  /// Waits up to timeout for one datagram into buffer. A longer datagram is truncated to
  /// buffer.size() bytes: give a buffer of kMaxDatagram + 1 bytes so the parser rejects it.
  /// std::nullopt on timeout.
  std::optional<Received> receive(std::span<std::uint8_t> buffer, std::chrono::microseconds timeout);

 private:
  int fd_ = -1;
};

}  // namespace aimpath::link
