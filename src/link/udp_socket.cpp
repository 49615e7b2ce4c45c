#include "aimpath/link/udp_socket.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>

#include "aimpath/core/error.hpp"

namespace aimpath::link {

std::uint16_t Endpoint::port() const { return ntohs(address.sin_port); }

std::string Endpoint::to_string() const {
  char text[INET_ADDRSTRLEN] = {};
  inet_ntop(AF_INET, &address.sin_addr, text, sizeof text);
  return std::string(text) + ":" + std::to_string(port());
}

bool Endpoint::operator==(const Endpoint& other) const {
  return address.sin_addr.s_addr == other.address.sin_addr.s_addr &&
         address.sin_port == other.address.sin_port;
}

Endpoint loopback(std::uint16_t port) {
  Endpoint e;
  e.address.sin_family = AF_INET;
  e.address.sin_port = htons(port);
  e.address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  return e;
}

Endpoint parse_endpoint(std::string_view text) {
  const auto colon = text.rfind(':');
  if (colon == std::string_view::npos || colon == 0)
    throw InputError("'" + std::string(text) + "': expected HOST:PORT");
  const std::string host(text.substr(0, colon));
  const std::string_view port_text = text.substr(colon + 1);
  unsigned port = 0;
  const auto [end, ec] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (ec != std::errc() || end != port_text.data() + port_text.size() || port == 0 || port > 65535)
    throw InputError("'" + std::string(text) + "': port must be 1..65535");
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  if (getaddrinfo(host.c_str(), nullptr, &hints, &found) != 0 || found == nullptr)
    throw InputError("'" + std::string(text) + "': unknown host '" + host + "'");
  Endpoint e;
  std::memcpy(&e.address, found->ai_addr, sizeof(sockaddr_in));
  freeaddrinfo(found);
  e.address.sin_port = htons(static_cast<std::uint16_t>(port));
  return e;
}

UdpSocket::UdpSocket(std::uint16_t port, const std::string& address) {
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw IoError(std::string("udp socket: ") + std::strerror(errno));
  // Room for a whole send window of chunks (the kernel caps this at rmem_max).
  const int buffer_bytes = 1 << 20;
  ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &buffer_bytes, sizeof buffer_bytes);
  ::setsockopt(fd_, SOL_SOCKET, SO_SNDBUF, &buffer_bytes, sizeof buffer_bytes);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  if (inet_pton(AF_INET, address.c_str(), &a.sin_addr) != 1) {
    ::close(fd_);
    throw IoError("udp socket: bad bind address '" + address + "'");
  }
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int err = errno;
    ::close(fd_);
    throw IoError("udp socket: cannot bind " + address + ":" + std::to_string(port) + ": " +
                  std::strerror(err));
  }
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

std::uint16_t UdpSocket::local_port() const {
  sockaddr_in a{};
  socklen_t n = sizeof a;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &n);
  return ntohs(a.sin_port);
}

bool UdpSocket::send_to(std::span<const std::uint8_t> bytes, const Endpoint& to) {
  const ssize_t n = ::sendto(fd_, bytes.data(), bytes.size(), 0,
                             reinterpret_cast<const sockaddr*>(&to.address), sizeof to.address);
  return n == static_cast<ssize_t>(bytes.size());
}

std::optional<UdpSocket::Received> UdpSocket::receive(std::span<std::uint8_t> buffer,
                                                      std::chrono::microseconds timeout) {
  // Bounded: at most a few EINTR/ECONNREFUSED retries, then report a timeout.
  for (int attempt = 0; attempt < 4; ++attempt) {
    sockaddr_in from{};
    socklen_t from_size = sizeof from;
    const ssize_t n = ::recvfrom(fd_, buffer.data(), buffer.size(), MSG_TRUNC,
                                 reinterpret_cast<sockaddr*>(&from), &from_size);
    if (n >= 0) {
      Received r;
      r.size = std::min(static_cast<std::size_t>(n), buffer.size());
      r.from.address = from;
      return r;
    }
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR && errno != ECONNREFUSED)
      return std::nullopt;
    if (errno == EAGAIN || errno == EWOULDBLOCK) {
      if (timeout.count() <= 0) return std::nullopt;
      pollfd p{fd_, POLLIN, 0};
      const int ms = static_cast<int>((timeout.count() + 999) / 1000);
      if (::poll(&p, 1, ms) <= 0) return std::nullopt;
      timeout = std::chrono::microseconds(0);  // one wait per call
    }
  }
  return std::nullopt;
}

}  // namespace aimpath::link
