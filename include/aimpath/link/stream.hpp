// The paced setpoint stream (docs/protocol.md, "Setpoint stream"): a sender that emits
// setpoints at their times on absolute deadlines (clock_nanosleep(TIMER_ABSTIME) on
// CLOCK_MONOTONIC, so no drift accumulates over a stream: 1 kHz for a 1 kHz trajectory),
// and the receiving side's monitor that counts what was lost, out of order and late
// (the anchors: ABB EGM's sequence numbers, KUKA RSI's late-packet count). The reference
// controller streams its trajectory the same way while EXECUTING (ControllerOptions::
// stream_to).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "aimpath/link/setpoint.hpp"
#include "aimpath/link/udp_socket.hpp"

namespace aimpath::link {

/// seconds as a Clock duration, clamped to [0, 1e9 s] (a trajectory's t is any finite
/// number; the conversion to integer nanoseconds must not overflow).
Clock::duration to_clock_duration(double seconds);

/// Sleeps until `until` on Clock (CLOCK_MONOTONIC) with clock_nanosleep(TIMER_ABSTIME);
/// returns at once if it has passed. Bounded: at most 64 restarts after signals.
void sleep_until(Clock::time_point until);

struct StreamOptions {
  /// A setpoint sent (or, by StreamMonitor, received) later than this after its time is
  /// counted late. It is still sent: its index lets the receiver judge it.
  std::chrono::microseconds late_limit{1000};
};

struct StreamReport {
  std::uint64_t sent = 0;
  std::uint64_t send_failed = 0;  // the kernel refused the datagram (a loss)
  std::uint64_t late = 0;         // sent more than late_limit after its time
  double max_lateness_s = 0.0;    // worst send time after the setpoint's time
};

/// Sends setpoints[i] at start + (t_i − t_0) as SETPOINT datagrams of session to `to`,
/// header sequences first_sequence, first_sequence + 1, …. Bounded: setpoints.size()
/// iterations; stop (if given) is asked before each and ends the stream early when true.
/// Precondition: t non-decreasing (check_trajectory guarantees strictly increasing).
StreamReport stream_setpoints(UdpSocket& socket, const Endpoint& to, std::uint32_t session,
                              std::uint32_t first_sequence, std::span<const Setpoint> setpoints,
                              Clock::time_point start, const StreamOptions& options = {},
                              const std::function<bool()>& stop = {});

/// What a stream's receiver saw (StreamMonitor).
struct StreamCounters {
  std::uint64_t received = 0;      // valid setpoints in order (index above the last)
  std::uint64_t missed = 0;        // indices skipped between them (lost)
  std::uint64_t out_of_order = 0;  // index not above the last: dropped
  std::uint64_t late = 0;          // arrived more than late_limit after its schedule
  std::uint64_t invalid = 0;       // not a valid SETPOINT datagram (header, CRC, payload)
  /// Arrival relative to the schedule set by the first setpoint: arrival − (arrival_0 +
  /// t − t_0). The worst positive value, and the worst |arrival interval − t interval|
  /// between consecutive setpoints (the period jitter) with its RMS.
  double max_lateness_s = 0.0;
  double max_period_error_s = 0.0;
  double rms_period_error_s = 0.0;
};

class StreamMonitor {
 public:
  explicit StreamMonitor(StreamOptions options = {}) : options_(options) {}

  /// Judges one datagram that arrived at `at`; the setpoint when valid and in order.
  std::optional<Setpoint> on_datagram(std::span<const std::uint8_t> bytes, Clock::time_point at);

  /// Receives on socket until `count` setpoints arrived in order or `duration` passed;
  /// appends them to keep when given. Bounded by duration. Returns how many arrived.
  std::size_t receive(UdpSocket& socket, std::size_t count, Clock::duration duration,
                      std::vector<Setpoint>* keep = nullptr);

  const StreamCounters& counters() const { return counters_; }

 private:
  StreamOptions options_;
  StreamCounters counters_;
  std::optional<Setpoint> last_;
  Clock::time_point first_arrival_{}, last_arrival_{};
  double first_t_ = 0.0;
  double period_error_sq_ = 0.0;
  std::uint64_t intervals_ = 0;
};

}  // namespace aimpath::link
