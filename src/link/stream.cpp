#include "aimpath/link/stream.hpp"

#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>

#include "aimpath/link/wire.hpp"

namespace aimpath::link {

Clock::duration to_clock_duration(double seconds) {
  constexpr double kMax = 1e9;  // s: 31 years, 1e18 ns, far inside int64
  const double s = std::isfinite(seconds) ? std::clamp(seconds, 0.0, kMax) : (seconds > 0 ? kMax : 0.0);
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

void sleep_until(Clock::time_point until) {
  // steady_clock is CLOCK_MONOTONIC on Linux (libstdc++), so its epoch is the kernel's.
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(until.time_since_epoch()).count();
  if (ns <= 0) return;
  timespec deadline{};
  deadline.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  deadline.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  for (int attempt = 0; attempt < 64; ++attempt)
    if (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr) != EINTR) return;
}

StreamReport stream_setpoints(UdpSocket& socket, const Endpoint& to, std::uint32_t session,
                              std::uint32_t first_sequence, std::span<const Setpoint> setpoints,
                              Clock::time_point start, const StreamOptions& options,
                              const std::function<bool()>& stop) {
  StreamReport report;
  if (setpoints.empty()) return report;
  const double t0 = setpoints.front().t;
  for (std::size_t i = 0; i < setpoints.size(); ++i) {
    if (stop && stop()) break;
    const Setpoint& s = setpoints[i];
    const auto due = start + to_clock_duration(s.t - t0);
    sleep_until(due);
    const auto bytes = encode_datagram(
        {MessageType::kSetpoint, session, first_sequence + static_cast<std::uint32_t>(i)}, encode(s));
    const auto sent_at = Clock::now();
    if (socket.send_to(bytes, to)) ++report.sent;
    else ++report.send_failed;
    const auto lateness = sent_at - due;
    report.max_lateness_s = std::max(report.max_lateness_s, std::chrono::duration<double>(lateness).count());
    if (lateness > options.late_limit) ++report.late;
  }
  return report;
}

std::optional<Setpoint> StreamMonitor::on_datagram(std::span<const std::uint8_t> bytes, Clock::time_point at) {
  const ParseResult parsed = parse_datagram(bytes);
  if (!parsed.datagram || parsed.datagram->header.type != MessageType::kSetpoint) {
    ++counters_.invalid;
    return std::nullopt;
  }
  const auto s = decode_setpoint(parsed.datagram->payload);
  if (!s) {
    ++counters_.invalid;
    return std::nullopt;
  }
  if (last_ && s->index <= last_->index) {
    ++counters_.out_of_order;
    return std::nullopt;
  }
  if (!last_) {
    first_arrival_ = at;
    first_t_ = s->t;
  } else {
    counters_.missed += s->index - last_->index - 1;
    const double interval = std::chrono::duration<double>(at - last_arrival_).count();
    const double error = std::abs(interval - (s->t - last_->t));
    counters_.max_period_error_s = std::max(counters_.max_period_error_s, error);
    period_error_sq_ += error * error;
    ++intervals_;
    counters_.rms_period_error_s = std::sqrt(period_error_sq_ / static_cast<double>(intervals_));
  }
  const double lateness = std::chrono::duration<double>(at - first_arrival_).count() - (s->t - first_t_);
  counters_.max_lateness_s = std::max(counters_.max_lateness_s, lateness);
  if (lateness > std::chrono::duration<double>(options_.late_limit).count()) ++counters_.late;
  ++counters_.received;
  last_ = s;
  last_arrival_ = at;
  return s;
}

std::size_t StreamMonitor::receive(UdpSocket& socket, std::size_t count, Clock::duration duration,
                                   std::vector<Setpoint>* keep) {
  std::vector<std::uint8_t> buffer(kMaxDatagram + 1);
  std::size_t got_count = 0;
  const auto deadline = Clock::now() + duration;
  // Bounded by the deadline; the count guards against a flood that never pauses.
  for (std::uint64_t n = 0; got_count < count && n < 100'000'000; ++n) {
    const auto now = Clock::now();
    if (now >= deadline) break;
    const auto got = socket.receive(buffer, std::chrono::duration_cast<std::chrono::microseconds>(deadline - now));
    if (!got) continue;
    if (auto s = on_datagram(std::span(buffer.data(), got->size), Clock::now())) {
      ++got_count;
      if (keep != nullptr) keep->push_back(*s);
    }
  }
  return got_count;
}

}  // namespace aimpath::link
