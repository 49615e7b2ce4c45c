// The sending side of the link (what `aimpath send` runs): uploads a trajectory
// document in chunks with selective acknowledgement and retransmission, and commands the
// controller. Every wait is bounded by the call's timeout. Protocol: docs/protocol.md.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <span>

#include "aimpath/core/error.hpp"

#include "aimpath/link/setpoint.hpp"
#include "aimpath/link/stream.hpp"
#include "aimpath/link/udp_socket.hpp"
#include "aimpath/link/wire.hpp"

namespace aimpath::link {

struct SendOptions {
  /// The whole upload (or command) must be acknowledged within this time.
  std::chrono::milliseconds timeout{5000};
  /// Bytes per chunk, 1..kMaxPayload-4 (the default fills a datagram).
  std::size_t chunk_bytes = kMaxPayload - 4;
  /// Chunks in flight from the first unacknowledged one, 1..4096.
  std::size_t window = 128;
  /// A chunk or control message not acknowledged after this long is sent again.
  std::chrono::milliseconds retransmit{20};
};

/// The controller answered and refused the trajectory (RESULT not accepted: the document
/// failed its checks, too large, busy, checksum mismatch). what() is one line with the
/// controller's reason; `aimpath send` exits 6 for it.
class ControllerRefused : public ProcessingError {
 public:
  ControllerRefused(const std::string& what, LinkError error) : ProcessingError(what), error_(error) {}
  LinkError error() const { return error_; }

 private:
  LinkError error_;
};

struct ExecuteOptions {
  /// The whole run (EXECUTE to DONE) must finish within this time.
  std::chrono::milliseconds timeout{5000};
  /// A HEARTBEAT (answered by a STATUS: progress) this often; well inside the
  /// controller's watchdog (50 ms by default).
  std::chrono::milliseconds heartbeat{10};
  /// A command not answered after this long is sent again.
  std::chrono::milliseconds retransmit{20};
};

struct ExecutionReport {
  StatusPayload final_status;  // state DONE, progress 1
  std::uint64_t heartbeats = 0;
  double elapsed_s = 0.0;      // EXECUTE sent to DONE seen
};

struct UploadReport {
  std::uint32_t document_crc = 0;  // crc32 of the document, equal to the controller's
  std::uint32_t chunks = 0;
  std::uint64_t datagrams_sent = 0;
  std::uint64_t retransmissions = 0;  // chunks and control messages sent more than once
  std::uint64_t replies_dropped = 0;  // replies that failed parsing or matched nothing
};

class ControllerClient {
 public:
  /// Talks to controller from socket. session 0 picks a random non-zero session id.
  ControllerClient(UdpSocket& socket, Endpoint controller, std::uint32_t session = 0);

  /// Uploads document (1 byte .. 4 GiB) and waits until the controller has acknowledged
  /// every chunk and accepted the whole document with the same CRC-32.
  /// Throws ControllerRefused (one line naming the controller and the reason it gave) when
  /// the controller rejects it, ProcessingError when it does not answer within
  /// options.timeout; InputError when the document is empty; std::invalid_argument for
  /// options out of range.
  UploadReport upload(std::span<const std::uint8_t> document, const SendOptions& options = {});

  /// Sends EXECUTE, STOP, ARM or HEARTBEAT and returns the controller's STATUS reply,
  /// retransmitting until one arrives. Throws ProcessingError on timeout.
  StatusPayload command(MessageType type, const SendOptions& options = {});

  /// Starts the accepted trajectory whose CRC-32 is document_crc (EXECUTE with a fresh
  /// run id: a retransmission never restarts it) and keeps the link alive with heartbeats
  /// until the controller reports DONE; on_status (optional) sees every STATUS.
  /// Throws ControllerRefused when the controller refuses EXECUTE (HOLD, no or another
  /// trajectory: its reason), ProcessingError when the run ends otherwise (HOLD by the
  /// watchdog or a STOP) or does not finish within options.timeout (then a STOP is sent,
  /// best effort, so the arm holds).
  ExecutionReport execute(std::uint32_t document_crc, const ExecuteOptions& options = {},
                          const std::function<void(const StatusPayload&)>& on_status = {});

  /// Streams setpoints to the controller at their times from start (stream_setpoints with
  /// this session and its sequence numbers); the stream feeds the controller's watchdog.
  StreamReport stream(std::span<const Setpoint> setpoints, Clock::time_point start,
                      const StreamOptions& options = {}, const std::function<bool()>& stop = {});

  /// Sends one SETPOINT datagram (176 bytes; no reply, no retransmission: a late setpoint
  /// is useless). Returns false when the kernel refused it.
  bool send_setpoint(const Setpoint& setpoint);

  /// Asks, on every datagram from now on, for STATUS replies carrying the arm's joint
  /// state (kFlagJointState; StatusPayload::joints is then set by a controller that knows
  /// it, and left unset by one that does not).
  void request_joint_state(bool on) { joint_state_ = on; }

  std::uint32_t session() const { return session_; }
  const Endpoint& controller() const { return controller_; }

 private:
  void send(MessageType type, std::span<const std::uint8_t> payload, UploadReport& report);

  UdpSocket& socket_;
  Endpoint controller_;
  std::uint32_t session_;
  std::uint32_t sequence_ = 0;
  std::uint32_t run_ = 0;
  bool joint_state_ = false;
};

}  // namespace aimpath::link
