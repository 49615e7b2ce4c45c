// Duplicate and stale sequence numbers (ABB EGM's sequence counter, IPsec's anti-replay
// window, RFC 4303 §3.4.3): a datagram is new if its sequence is above the highest seen,
// or within the 64 below it and not seen yet. Reordering within 64 datagrams is tolerated.
#pragma once

#include <cstdint>

namespace aimpath::link {

class ReplayWindow {
 public:
  enum class Verdict { kNew, kDuplicate, kStale };
  /// Judges sequence and, when kNew, records it. The first sequence seen is always kNew.
  Verdict accept(std::uint32_t sequence) {
    if (!started_) {
      started_ = true;
      highest_ = sequence;
      seen_ = 1;
      return Verdict::kNew;
    }
    if (sequence > highest_) {
      const std::uint32_t shift = sequence - highest_;
      seen_ = shift >= 64 ? 0 : seen_ << shift;
      seen_ |= 1;
      highest_ = sequence;
      return Verdict::kNew;
    }
    const std::uint32_t back = highest_ - sequence;
    if (back >= 64) return Verdict::kStale;
    const std::uint64_t bit = std::uint64_t{1} << back;
    if (seen_ & bit) return Verdict::kDuplicate;
    seen_ |= bit;
    return Verdict::kNew;
  }

 private:
  bool started_ = false;
  std::uint32_t highest_ = 0;
  std::uint64_t seen_ = 0;  // bit k: highest_ - k seen
};

}  // namespace aimpath::link
