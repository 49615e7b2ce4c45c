// The reference controller endpoint (the receiving side of the link; `aimpath listen` and
// the simulator use it). The protocol logic is free of I/O: handle() takes one datagram and
// the time, and appends replies; serve() runs it on a UdpSocket. State machine, timeouts
// and counters: docs/protocol.md.
//
// Safety properties (tested in tests/link/):
//  - a datagram with a bad magic, version, type, length, CRC or payload, a duplicate or
//    stale sequence number, or an unknown session is dropped and counted, never acted on;
//  - at most max_sessions sessions, each holding at most max_document_bytes (when full, a
//    new session replaces the least recently heard one without an upload in progress);
//  - a trajectory is accepted only when every chunk arrived, its CRC-32 equals the
//    sender's, and validate() accepted it;
//  - while EXECUTING, no HEARTBEAT or SETPOINT for `watchdog` switches to HOLD; only ARM
//    leaves HOLD.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "aimpath/link/setpoint.hpp"
#include "aimpath/link/udp_socket.hpp"
#include "aimpath/link/wire.hpp"

namespace aimpath::link {

/// What validate() learns about an accepted document.
struct DocumentInfo {
  double duration_s = 0.0;  // execution time; progress = elapsed / duration
};

/// Checks a reassembled document (the motion stage's checks, run again on the receiving
/// side). Throws (any std::exception; its what() goes back to the sender) to reject it.
using DocumentValidator = std::function<DocumentInfo(std::span<const std::uint8_t> document)>;

struct ControllerOptions {
  std::size_t max_sessions = 4;
  std::size_t max_document_bytes = std::size_t{64} << 20;
  /// Heartbeat timeout while EXECUTING: 5 periods of a 100 Hz control loop.
  std::chrono::milliseconds watchdog{50};
  /// A session silent this long is freed (its partial upload discarded).
  std::chrono::milliseconds session_idle{5000};
  /// When empty, every complete, checksum-verified document is accepted with duration 0.
  DocumentValidator validate;
};

/// Datagrams dropped, by reason, and events. dropped() is their sum of drops.
struct ControllerCounters {
  std::uint64_t too_short = 0, bad_magic = 0, bad_version = 0, bad_type = 0, bad_length = 0,
                bad_crc = 0, bad_payload = 0, duplicate = 0, stale = 0, unknown_session = 0,
                busy = 0, wrong_direction = 0;
  std::uint64_t datagrams = 0, chunks = 0, duplicate_chunks = 0, uploads_accepted = 0,
                uploads_rejected = 0, watchdog_trips = 0;
  /// Setpoint stream: valid setpoints, and indices skipped (lost) or not above the last.
  std::uint64_t setpoints = 0, setpoints_missed = 0, setpoints_late = 0;
  std::uint64_t dropped() const {
    return too_short + bad_magic + bad_version + bad_type + bad_length + bad_crc + bad_payload +
           duplicate + stale + unknown_session + busy + wrong_direction;
  }
};

/// A reply to send.
struct Outgoing {
  Endpoint to;
  std::vector<std::uint8_t> bytes;
};

class Controller {
 public:
  explicit Controller(ControllerOptions options = {});
  ~Controller();
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  /// Processes one received datagram (any bytes); appends replies to out.
  void handle(std::span<const std::uint8_t> datagram, const Endpoint& from, Clock::time_point now,
              std::vector<Outgoing>& out);
  /// Appends the acknowledgements held back to coalesce them (call after a batch of handle()).
  void flush(std::vector<Outgoing>& out);
  /// Lets time pass: watchdog, execution progress, idle sessions freed.
  void tick(Clock::time_point now);

  /// Receives and answers on socket for at most duration, or until stop() returns true
  /// (checked between datagrams, at least every 5 ms). Bounded in time.
  void serve(UdpSocket& socket, Clock::duration duration, const std::function<bool()>& stop = {});

  ControllerState state() const { return state_; }
  LinkError last_error() const { return last_error_; }
  double progress() const { return progress_; }
  const ControllerCounters& counters() const { return counters_; }
  /// The last accepted document (empty before the first) and how many were accepted.
  const std::vector<std::uint8_t>& accepted_document() const { return accepted_; }
  std::uint64_t accepted_count() const { return counters_.uploads_accepted; }
  std::size_t session_count() const;
  /// Bytes held by partial uploads over every session.
  std::size_t buffered_bytes() const;
  /// The last setpoint received in order (none before the first).
  const std::optional<Setpoint>& last_setpoint() const { return last_setpoint_; }

 private:
  struct Session;
  Session* find_or_open(std::uint32_t id, const Endpoint& from, Clock::time_point now, bool may_open);
  void reply(Session& s, MessageType type, std::vector<std::uint8_t> payload, std::vector<Outgoing>& out);
  void reply_status(Session& s, std::vector<Outgoing>& out);
  void on_begin(Session& s, std::span<const std::uint8_t> payload, std::vector<Outgoing>& out);
  void on_chunk(Session& s, std::span<const std::uint8_t> payload, std::vector<Outgoing>& out);
  void on_end(Session& s, std::span<const std::uint8_t> payload, std::vector<Outgoing>& out);
  void on_command(Session& s, MessageType type, Clock::time_point now, std::vector<Outgoing>& out);
  void reject(Session& s, LinkError error, std::string message, std::vector<Outgoing>& out);

  ControllerOptions options_;
  ControllerCounters counters_;
  std::map<std::uint32_t, std::unique_ptr<Session>> sessions_;
  ControllerState state_ = ControllerState::kIdle;
  LinkError last_error_ = LinkError::kNone;
  std::vector<std::uint8_t> accepted_;
  std::uint32_t accepted_crc_ = 0;
  double accepted_duration_ = 0.0;
  double progress_ = 0.0;
  Clock::time_point execute_start_{};
  Clock::time_point last_heartbeat_{};
  std::uint32_t sequence_ = 0;
  std::optional<Setpoint> last_setpoint_;
};

}  // namespace aimpath::link
