#include "aimpath/link/wire.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <stdexcept>

#include "aimpath/link/crc32.hpp"

namespace aimpath::link {
namespace {

// Always-on bounds check: the decoders are the parser's last line against a bad length.
void check_range(std::span<const std::uint8_t> in, std::size_t at, std::size_t n) {
  if (at > in.size() || n > in.size() - at) throw std::out_of_range("link: read past the end of a payload");
}

}  // namespace

bool is_known_type(std::uint8_t type) {
  return (type >= 1 && type <= 10) || type == 16;
}

const char* to_string(ParseError error) {
  switch (error) {
    case ParseError::kTooShort: return "too short";
    case ParseError::kBadMagic: return "bad magic";
    case ParseError::kBadVersion: return "bad version";
    case ParseError::kBadType: return "bad type";
    case ParseError::kBadLength: return "bad length";
    case ParseError::kBadCrc: return "bad crc";
    case ParseError::kBadPayload: return "bad payload";
  }
  return "?";
}

const char* to_string(LinkError error) {
  switch (error) {
    case LinkError::kNone: return "none";
    case LinkError::kBusy: return "controller busy";
    case LinkError::kTooLarge: return "document too large for the controller";
    case LinkError::kBadBegin: return "inconsistent upload header";
    case LinkError::kChecksumMismatch: return "document checksum mismatch";
    case LinkError::kInvalidDocument: return "document failed validation";
    case LinkError::kIncomplete: return "upload incomplete";
    case LinkError::kNoTrajectory: return "no accepted trajectory";
    case LinkError::kHold: return "controller in HOLD (re-arm first)";
    case LinkError::kWatchdog: return "watchdog: heartbeats stopped";
    case LinkError::kUnknownSession: return "unknown session";
    case LinkError::kStopped: return "stopped (re-arm first)";
    case LinkError::kWrongTrajectory: return "not the accepted trajectory";
    case LinkError::kNotStored: return "the controller could not store the document";
  }
  return "?";
}

const char* to_string(ControllerState state) {
  switch (state) {
    case ControllerState::kIdle: return "IDLE";
    case ControllerState::kReady: return "READY";
    case ControllerState::kExecuting: return "EXECUTING";
    case ControllerState::kHold: return "HOLD";
    case ControllerState::kDone: return "DONE";
  }
  return "?";
}

void put_u16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v));
  out.push_back(static_cast<std::uint8_t>(v >> 8));
}
void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_u64(std::vector<std::uint8_t>& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_f64(std::vector<std::uint8_t>& out, double v) { put_u64(out, std::bit_cast<std::uint64_t>(v)); }

std::uint16_t get_u16(std::span<const std::uint8_t> in, std::size_t at) {
  check_range(in, at, 2);
  return static_cast<std::uint16_t>(in[at] | (in[at + 1] << 8));
}
std::uint32_t get_u32(std::span<const std::uint8_t> in, std::size_t at) {
  check_range(in, at, 4);
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | in[at + static_cast<std::size_t>(i)];
  return v;
}
std::uint64_t get_u64(std::span<const std::uint8_t> in, std::size_t at) {
  check_range(in, at, 8);
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | in[at + static_cast<std::size_t>(i)];
  return v;
}
double get_f64(std::span<const std::uint8_t> in, std::size_t at) {
  return std::bit_cast<double>(get_u64(in, at));
}

std::vector<std::uint8_t> encode_datagram(const Header& header, std::span<const std::uint8_t> payload) {
  if (payload.size() > kMaxPayload) throw std::length_error("link: payload larger than kMaxPayload");
  std::vector<std::uint8_t> out;
  out.reserve(kHeaderBytes + payload.size());
  put_u32(out, kMagic);
  out.push_back(kVersion);
  out.push_back(static_cast<std::uint8_t>(header.type));
  put_u16(out, header.flags);
  put_u32(out, header.session);
  put_u32(out, header.sequence);
  put_u32(out, static_cast<std::uint32_t>(payload.size()));
  const std::uint32_t crc = crc32(payload, crc32(std::span(out.data(), 20)));
  put_u32(out, crc);
  out.insert(out.end(), payload.begin(), payload.end());
  return out;
}

ParseResult parse_datagram(std::span<const std::uint8_t> bytes) {
  ParseResult r;
  if (bytes.size() < kHeaderBytes) return r;  // kTooShort
  if (get_u32(bytes, 0) != kMagic) { r.error = ParseError::kBadMagic; return r; }
  if (bytes[4] != kVersion) { r.error = ParseError::kBadVersion; return r; }
  if (!is_known_type(bytes[5])) { r.error = ParseError::kBadType; return r; }
  const std::uint32_t length = get_u32(bytes, 16);
  if (length > kMaxPayload || length != bytes.size() - kHeaderBytes) {
    r.error = ParseError::kBadLength;
    return r;
  }
  const auto payload = bytes.subspan(kHeaderBytes, length);
  if (crc32(payload, crc32(bytes.first(20))) != get_u32(bytes, 20)) {
    r.error = ParseError::kBadCrc;
    return r;
  }
  Datagram d;
  d.header.type = static_cast<MessageType>(bytes[5]);
  d.header.session = get_u32(bytes, 8);
  d.header.sequence = get_u32(bytes, 12);
  d.header.flags = get_u16(bytes, 6);
  d.payload = payload;
  r.datagram = d;
  return r;
}

std::vector<std::uint8_t> encode(const BeginPayload& p) {
  std::vector<std::uint8_t> out;
  put_u32(out, p.total_bytes);
  put_u32(out, p.chunk_bytes);
  put_u32(out, p.chunk_count);
  put_u32(out, p.document_crc);
  return out;
}
std::vector<std::uint8_t> encode(const ChunkPayload& p) {
  std::vector<std::uint8_t> out;
  out.reserve(4 + p.data.size());
  put_u32(out, p.index);
  out.insert(out.end(), p.data.begin(), p.data.end());
  return out;
}
std::vector<std::uint8_t> encode(const AckPayload& p) {
  std::vector<std::uint8_t> out;
  put_u32(out, p.contiguous);
  put_u32(out, p.received);
  put_u64(out, p.later);
  return out;
}
std::vector<std::uint8_t> encode(const EndPayload& p) {
  std::vector<std::uint8_t> out;
  put_u32(out, p.document_crc);
  return out;
}
std::vector<std::uint8_t> encode(const ExecutePayload& p) {
  std::vector<std::uint8_t> out;
  put_u32(out, p.document_crc);
  put_u32(out, p.run);
  return out;
}
std::vector<std::uint8_t> encode(const ResultPayload& p) {
  std::vector<std::uint8_t> out;
  out.push_back(p.accepted ? 1 : 0);
  out.push_back(static_cast<std::uint8_t>(p.error));
  put_u16(out, 0);
  put_u32(out, p.document_crc);
  put_u32(out, p.total_bytes);
  const std::size_t n = std::min(p.message.size(), kMaxResultMessage);
  out.insert(out.end(), p.message.begin(), p.message.begin() + static_cast<std::ptrdiff_t>(n));
  return out;
}
std::vector<std::uint8_t> encode(const StatusPayload& p) {
  std::vector<std::uint8_t> out;
  out.push_back(static_cast<std::uint8_t>(p.state));
  out.push_back(static_cast<std::uint8_t>(p.last_error));
  put_u16(out, 0);
  put_u32(out, p.document_crc);
  put_u32(out, p.dropped);
  put_f64(out, p.progress);
  if (p.joints) {
    put_u16(out, p.joints->joint_count);
    put_u16(out, 0);
    for (double q : p.joints->q) put_f64(out, q);
    for (double qd : p.joints->qd) put_f64(out, qd);
  }
  const std::size_t n = std::min(p.message.size(), kMaxResultMessage);
  out.insert(out.end(), p.message.begin(), p.message.begin() + static_cast<std::ptrdiff_t>(n));
  return out;
}

std::optional<BeginPayload> decode_begin(std::span<const std::uint8_t> in) {
  if (in.size() != 16) return std::nullopt;
  BeginPayload p{get_u32(in, 0), get_u32(in, 4), get_u32(in, 8), get_u32(in, 12)};
  if (p.total_bytes == 0 || p.chunk_bytes == 0 || p.chunk_bytes > kMaxPayload - 4) return std::nullopt;
  const std::uint64_t expected = (std::uint64_t{p.total_bytes} + p.chunk_bytes - 1) / p.chunk_bytes;
  if (p.chunk_count != expected) return std::nullopt;
  return p;
}
std::optional<ChunkPayload> decode_chunk(std::span<const std::uint8_t> in) {
  if (in.size() < 5) return std::nullopt;
  return ChunkPayload{get_u32(in, 0), in.subspan(4)};
}
std::optional<AckPayload> decode_ack(std::span<const std::uint8_t> in) {
  if (in.size() != 16) return std::nullopt;
  return AckPayload{get_u32(in, 0), get_u32(in, 4), get_u64(in, 8)};
}
std::optional<EndPayload> decode_end(std::span<const std::uint8_t> in) {
  if (in.size() != 4) return std::nullopt;
  return EndPayload{get_u32(in, 0)};
}
std::optional<ExecutePayload> decode_execute(std::span<const std::uint8_t> in) {
  if (in.size() != 8) return std::nullopt;
  const ExecutePayload p{get_u32(in, 0), get_u32(in, 4)};
  if (p.run == 0) return std::nullopt;
  return p;
}
std::optional<ResultPayload> decode_result(std::span<const std::uint8_t> in) {
  if (in.size() < 12 || in.size() > 12 + kMaxResultMessage) return std::nullopt;
  if (in[0] > 1 || in[1] > static_cast<std::uint8_t>(kLastLinkError)) return std::nullopt;
  ResultPayload p;
  p.accepted = in[0] == 1;
  p.error = static_cast<LinkError>(in[1]);
  p.document_crc = get_u32(in, 4);
  p.total_bytes = get_u32(in, 8);
  p.message.assign(in.begin() + 12, in.end());
  return p;
}
std::optional<StatusPayload> decode_status(std::span<const std::uint8_t> in, std::uint16_t flags) {
  const std::size_t fixed = (flags & kFlagJointState) ? 20 + kJointStateBytes : 20;
  if (in.size() < fixed || in.size() > fixed + kMaxResultMessage) return std::nullopt;
  if (in[0] > static_cast<std::uint8_t>(ControllerState::kDone) ||
      in[1] > static_cast<std::uint8_t>(kLastLinkError))
    return std::nullopt;
  StatusPayload p;
  p.state = static_cast<ControllerState>(in[0]);
  p.last_error = static_cast<LinkError>(in[1]);
  p.document_crc = get_u32(in, 4);
  p.dropped = get_u32(in, 8);
  p.progress = get_f64(in, 12);
  if (!std::isfinite(p.progress)) return std::nullopt;
  if (flags & kFlagJointState) {
    JointState j;
    j.joint_count = get_u16(in, 20);
    if (j.joint_count < 1 || j.joint_count > j.q.size()) return std::nullopt;
    for (std::size_t i = 0; i < j.q.size(); ++i) {
      j.q[i] = get_f64(in, 24 + 8 * i);
      j.qd[i] = get_f64(in, 24 + 8 * (j.q.size() + i));
      if (!std::isfinite(j.q[i]) || !std::isfinite(j.qd[i])) return std::nullopt;
    }
    p.joints = j;
  }
  p.message.assign(in.begin() + static_cast<std::ptrdiff_t>(fixed), in.end());
  return p;
}

}  // namespace aimpath::link
