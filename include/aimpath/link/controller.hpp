// The reference controller endpoint (the receiving side of the link; `aimpath listen`
// runs it). The protocol logic is free of I/O: handle() takes one datagram and
// the time, and appends replies; tick() lets time pass (and emits the setpoints that came
// due); serve() runs it on a UdpSocket. State machine, timeouts and counters:
// docs/protocol.md.
//
// Safety properties (tested in tests/link/):
//  - a datagram with a bad magic, version, type, length, CRC or payload, a duplicate or
//    stale sequence number, or an unknown session is dropped and counted, never acted on;
//  - at most max_sessions sessions; an upload's memory is allocated as its chunks arrive
//    (never at BEGIN), at most max_document_bytes, and only for chunks inside the
//    sender's window (kMaxChunksAhead past the first missing one); an upload without a
//    new chunk for upload_idle is discarded; a new upload from the address of a session
//    with an upload in progress replaces that upload; when every session is taken, a new
//    session replaces the least recently heard one without an upload in progress, else
//    the upload idle the longest: an operator's sender always gets in;
//  - a trajectory is accepted only when every chunk arrived, its CRC-32 equals the
//    sender's, validate() accepted it and store() (when set) stored it (an injected check: in `aimpath listen`
//    link_checks::check_trajectory, the motion and arm stages' checks run again; a
//    controller without an arm model may use link::read_document and
//    link::check_tool_motion); a refusal's reason is the last error;
//  - EXECUTE plays the accepted trajectory: its setpoints go out at their times (to
//    stream_to), progress runs 0..1, and at the end the state is DONE;
//  - while EXECUTING, no HEARTBEAT or SETPOINT for `watchdog` switches to HOLD, and so does
//    STOP, from any state and from any sender, also when no session is free; only ARM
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

#include "aimpath/link/document.hpp"
#include "aimpath/link/setpoint.hpp"
#include "aimpath/link/udp_socket.hpp"
#include "aimpath/link/wire.hpp"

namespace aimpath::link {

/// What validate() learns about an accepted document.
struct DocumentInfo {
  /// Execution time when there are no setpoints; progress = elapsed / duration.
  double duration_s = 0.0;
  /// The trajectory to play on EXECUTE: setpoint i goes out at start + (t_i − t_0); the
  /// run lasts t_last − t_0. Empty: nothing is streamed and the run lasts duration_s.
  std::vector<Setpoint> setpoints;
};

/// Checks a reassembled document (the receiving side's checks, injected: the link itself
/// judges nothing about the trajectory). Throws (any std::exception; its what() goes back
/// to the sender) to reject it.
using DocumentValidator = std::function<DocumentInfo(std::span<const std::uint8_t> document)>;
/// Stores a document validate() accepted (`aimpath listen -o`), before the sender is told
/// it was accepted. Throws (any std::exception) when it could not: the upload is then
/// refused with LinkError::kNotStored and what() as the reason.
using DocumentStore = std::function<void(std::span<const std::uint8_t> document)>;

/// Chunks accepted past the first one missing: the sender's largest window (SendOptions).
inline constexpr std::uint32_t kMaxChunksAhead = 4096;

struct ControllerOptions {
  std::size_t max_sessions = 4;
  /// One upload's largest size (and so its memory): by default the largest document of an
  /// arm of kMaxSetpointJoints joints and kDefaultMaxSamples samples; a controller that
  /// knows its arm sets max_document_bytes(its joints, its samples) (link/document.hpp).
  std::size_t max_document_bytes = link::max_document_bytes(kMaxSetpointJoints, kDefaultMaxSamples);
  /// Heartbeat timeout while EXECUTING: 5 periods of a 100 Hz control loop.
  std::chrono::milliseconds watchdog{50};
  /// A session silent this long is freed (its partial upload discarded).
  std::chrono::milliseconds session_idle{5000};
  /// An upload without a new chunk this long is discarded (the session stays).
  std::chrono::milliseconds upload_idle{1000};
  /// When empty, every complete, checksum-verified document is accepted with duration 0.
  DocumentValidator validate;
  /// When set, called with each document validate() accepted, before it is acknowledged.
  DocumentStore store;
  /// Where the setpoints go while EXECUTING (the arm's servo loop, a simulator, a
  /// MATLAB/Simulink UDP Receive block); none: they are only counted.
  std::optional<Endpoint> stream_to;
  /// A setpoint emitted later than this after its time is counted late (KUKA RSI's limit).
  std::chrono::microseconds late_limit{1000};
};

/// Datagrams dropped, by reason, and events. dropped() is their sum of drops.
struct ControllerCounters {
  std::uint64_t too_short = 0, bad_magic = 0, bad_version = 0, bad_type = 0, bad_length = 0,
                bad_crc = 0, bad_payload = 0, duplicate = 0, stale = 0, unknown_session = 0,
                busy = 0, wrong_direction = 0, chunk_ahead = 0;
  std::uint64_t datagrams = 0, chunks = 0, duplicate_chunks = 0, uploads_accepted = 0,
                uploads_rejected = 0, watchdog_trips = 0;
  /// Partial uploads discarded: idle for upload_idle, replaced by a new upload from the
  /// same address, or evicted to open a session for a new sender.
  std::uint64_t uploads_expired = 0, uploads_replaced = 0, uploads_evicted = 0;
  /// Setpoint stream: valid setpoints, and indices skipped (lost) or not above the last.
  std::uint64_t setpoints = 0, setpoints_missed = 0, setpoints_late = 0;
  /// Execution: setpoints emitted, those emitted later than late_limit, the worst lateness,
  /// and runs started and completed.
  std::uint64_t stream_sent = 0, stream_late = 0, runs_started = 0, runs_done = 0;
  double stream_max_lateness_s = 0.0;
  std::uint64_t dropped() const {
    return too_short + bad_magic + bad_version + bad_type + bad_length + bad_crc + bad_payload +
           duplicate + stale + unknown_session + busy + wrong_direction + chunk_ahead;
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
  /// Lets time pass: watchdog, execution progress (appending the setpoints due by now, in
  /// order, addressed to stream_to, when it is set), DONE at the end, idle sessions freed.
  void tick(Clock::time_point now, std::vector<Outgoing>& out);
  /// The same, discarding the setpoints (they are still counted).
  void tick(Clock::time_point now);
  /// While EXECUTING, the next instant tick() has work: the next setpoint's time, the end
  /// of the run or the watchdog's limit, whichever is first. Clock::time_point::max()
  /// otherwise.
  Clock::time_point next_deadline() const;

  /// Receives and answers on socket for at most duration, or until stop() returns true
  /// (checked between datagrams, at least every 5 ms). While EXECUTING it is a paced loop:
  /// it sleeps to the next deadline with clock_nanosleep(TIMER_ABSTIME) (at most 1 ms),
  /// then drains the socket (at most 256 datagrams) and emits what came due. Bounded in
  /// time.
  void serve(UdpSocket& socket, Clock::duration duration, const std::function<bool()>& stop = {});

  /// HOLD now, as a STOP does (last error kStopped with reason): the controller's own stop
  /// (its process ends, an operator's button). With out: a STATUS to the session that
  /// started the run, so that its sender learns at once how the run ended.
  void hold(std::string reason);
  void hold(std::string reason, std::vector<Outgoing>& out);

  /// The arm's joints as its encoders read them now (q, qd of the arm model's joints, 1..8
  /// of each, the same count): STATUS replies to a sender that asks (kFlagJointState) carry
  /// the latest. Without it, or while the latest holds a value that is not finite (the
  /// joint state is then unknown), no STATUS carries joints. Throws std::invalid_argument
  /// for sizes out of range.
  void set_joint_state(std::span<const double> q, std::span<const double> qd);
  const std::optional<JointState>& joint_state() const { return joint_state_; }

  ControllerState state() const { return state_; }
  LinkError last_error() const { return last_error_; }
  /// The last error's reason (empty when none): a refused upload's validation message.
  const std::string& last_error_message() const { return last_error_message_; }
  double progress() const { return progress_; }
  const ControllerCounters& counters() const { return counters_; }
  /// The last accepted document (empty before the first) and how many were accepted.
  const std::vector<std::uint8_t>& accepted_document() const { return accepted_; }
  std::uint64_t accepted_count() const { return counters_.uploads_accepted; }
  std::size_t session_count() const;
  /// Bytes held by partial uploads over every session (allocated, not declared).
  std::size_t buffered_bytes() const;
  /// The last setpoint received in order (none before the first).
  const std::optional<Setpoint>& last_setpoint() const { return last_setpoint_; }
  /// The accepted trajectory's setpoints, and how many of them the current (or last) run
  /// has emitted.
  const std::vector<Setpoint>& trajectory() const { return setpoints_; }
  std::size_t setpoints_emitted() const { return next_setpoint_; }

 private:
  struct Session;
  Session* find_or_open(std::uint32_t id, const Endpoint& from, Clock::time_point now, bool may_open,
                        bool begins_upload);
  void discard_upload(Session& s);
  void reply(Session& s, MessageType type, std::vector<std::uint8_t> payload, std::vector<Outgoing>& out);
  void reply_status(Session& s, std::vector<Outgoing>& out);
  void on_begin(Session& s, std::span<const std::uint8_t> payload, Clock::time_point now, std::vector<Outgoing>& out);
  void on_chunk(Session& s, std::span<const std::uint8_t> payload, Clock::time_point now, std::vector<Outgoing>& out);
  void on_end(Session& s, std::span<const std::uint8_t> payload, std::vector<Outgoing>& out);
  void on_command(Session& s, MessageType type, std::span<const std::uint8_t> payload, Clock::time_point now,
                  std::vector<Outgoing>& out);
  void set_error(LinkError error, std::string message);
  void reject(Session& s, LinkError error, std::string message, std::vector<Outgoing>& out);

  ControllerOptions options_;
  ControllerCounters counters_;
  std::map<std::uint32_t, std::unique_ptr<Session>> sessions_;
  ControllerState state_ = ControllerState::kIdle;
  LinkError last_error_ = LinkError::kNone;
  std::vector<std::uint8_t> accepted_;
  std::uint32_t accepted_crc_ = 0;
  double accepted_duration_ = 0.0;  // the run's length, s
  std::vector<Setpoint> setpoints_;
  std::size_t next_setpoint_ = 0;
  std::uint32_t run_session_ = 0;  // the session that started the run (the stream's header)
  std::string last_error_message_;
  double progress_ = 0.0;
  Clock::time_point execute_start_{};
  Clock::time_point last_heartbeat_{};
  std::uint32_t sequence_ = 0;
  std::optional<Setpoint> last_setpoint_;
  std::optional<JointState> joint_state_;
};

}  // namespace aimpath::link
