#include "aimpath/link/controller.hpp"

#include <algorithm>
#include <exception>

#include "aimpath/link/crc32.hpp"
#include "aimpath/link/replay_window.hpp"

namespace aimpath::link {

// Acknowledge at least every this many new chunks even inside a batch, so the sender's
// window keeps moving while the controller drains a full socket buffer.
constexpr std::uint32_t kAckEvery = 32;

struct Controller::Session {
  std::uint32_t id = 0;
  Endpoint peer;
  ReplayWindow replay;
  Clock::time_point last_heard{};
  bool uploading = false;
  BeginPayload begin{};
  std::vector<std::uint8_t> buffer;  // begin.total_bytes, allocated at BEGIN
  std::vector<bool> held;            // begin.chunk_count
  std::uint32_t held_count = 0;
  std::uint32_t contiguous = 0;
  std::uint32_t unacked = 0;
  bool ack_pending = false;
  bool has_result = false;  // the upload was judged: END is answered with `result`
  ResultPayload result;
};

Controller::Controller(ControllerOptions options) : options_(std::move(options)) {}
Controller::~Controller() = default;

std::size_t Controller::session_count() const { return sessions_.size(); }

std::size_t Controller::buffered_bytes() const {
  std::size_t n = 0;
  for (const auto& [id, s] : sessions_) n += s->buffer.capacity();
  return n;
}

Controller::Session* Controller::find_or_open(std::uint32_t id, const Endpoint& from,
                                              Clock::time_point now, bool may_open) {
  if (auto it = sessions_.find(id); it != sessions_.end()) return it->second.get();
  if (!may_open || id == 0) return nullptr;
  if (sessions_.size() >= options_.max_sessions) tick(now);  // free idle sessions first
  if (sessions_.size() >= options_.max_sessions) {
    // Then the least recently heard session that holds no partial upload (judged, or
    // commands only): only uploads in progress are protected.
    auto victim = sessions_.end();
    for (auto it = sessions_.begin(); it != sessions_.end(); ++it) {
      const Session& s = *it->second;
      if (s.uploading && !s.has_result) continue;
      if (victim == sessions_.end() || s.last_heard < victim->second->last_heard) victim = it;
    }
    if (victim == sessions_.end()) return nullptr;
    sessions_.erase(victim);
  }
  auto s = std::make_unique<Session>();
  s->id = id;
  s->peer = from;
  s->last_heard = now;
  Session* raw = s.get();
  sessions_.emplace(id, std::move(s));
  return raw;
}

void Controller::reply(Session& s, MessageType type, std::vector<std::uint8_t> payload,
                       std::vector<Outgoing>& out) {
  out.push_back({s.peer, encode_datagram({type, s.id, ++sequence_}, payload)});
}

void Controller::reply_status(Session& s, std::vector<Outgoing>& out) {
  StatusPayload p;
  p.state = state_;
  p.last_error = last_error_;
  p.document_crc = accepted_.empty() ? 0 : accepted_crc_;
  p.dropped = static_cast<std::uint32_t>(std::min<std::uint64_t>(counters_.dropped(), 0xFFFFFFFFu));
  p.progress = progress_;
  reply(s, MessageType::kStatus, encode(p), out);
}

void Controller::reject(Session& s, LinkError error, std::string message, std::vector<Outgoing>& out) {
  ResultPayload r;
  r.accepted = false;
  r.error = error;
  r.total_bytes = s.begin.total_bytes;
  r.message = std::move(message);
  reply(s, MessageType::kResult, encode(r), out);
}

void Controller::handle(std::span<const std::uint8_t> bytes, const Endpoint& from, Clock::time_point now,
                        std::vector<Outgoing>& out) {
  ++counters_.datagrams;
  const ParseResult parsed = parse_datagram(bytes);
  if (!parsed.datagram) {
    switch (parsed.error) {
      case ParseError::kTooShort: ++counters_.too_short; break;
      case ParseError::kBadMagic: ++counters_.bad_magic; break;
      case ParseError::kBadVersion: ++counters_.bad_version; break;
      case ParseError::kBadType: ++counters_.bad_type; break;
      case ParseError::kBadLength: ++counters_.bad_length; break;
      case ParseError::kBadCrc: ++counters_.bad_crc; break;
      case ParseError::kBadPayload: ++counters_.bad_payload; break;
    }
    return;
  }
  const Datagram& d = *parsed.datagram;
  const MessageType type = d.header.type;
  if (type == MessageType::kAck || type == MessageType::kResult || type == MessageType::kStatus) {
    ++counters_.wrong_direction;  // a controller's own messages, looped back
    return;
  }
  const bool opens = type != MessageType::kChunk && type != MessageType::kEnd;
  const bool known = sessions_.count(d.header.session) != 0;
  Session* s = find_or_open(d.header.session, from, now, opens);
  if (s == nullptr) {
    if (opens && d.header.session != 0) {
      ++counters_.busy;
      Session temp;  // answer without holding state: the sender learns it at once
      temp.id = d.header.session;
      temp.peer = from;
      reject(temp, LinkError::kBusy, "controller holds its maximum of " +
                 std::to_string(options_.max_sessions) + " sessions", out);
    } else {
      ++counters_.unknown_session;
      if (type == MessageType::kEnd && d.header.session != 0) {
        Session temp;
        temp.id = d.header.session;
        temp.peer = from;
        reject(temp, LinkError::kUnknownSession, "session unknown to the controller (expired?)", out);
      }
    }
    return;
  }
  if (known) {
    switch (s->replay.accept(d.header.sequence)) {
      case ReplayWindow::Verdict::kNew: break;
      case ReplayWindow::Verdict::kDuplicate: ++counters_.duplicate; return;
      case ReplayWindow::Verdict::kStale: ++counters_.stale; return;
    }
  } else {
    s->replay.accept(d.header.sequence);
  }
  s->last_heard = now;
  s->peer = from;
  switch (type) {
    case MessageType::kBegin: on_begin(*s, d.payload, out); break;
    case MessageType::kChunk: on_chunk(*s, d.payload, out); break;
    case MessageType::kEnd: on_end(*s, d.payload, out); break;
    case MessageType::kSetpoint: {
      const auto setpoint = decode_setpoint(d.payload);
      if (!setpoint) { ++counters_.bad_payload; break; }
      if (last_setpoint_ && setpoint->index <= last_setpoint_->index) { ++counters_.setpoints_late; break; }
      if (last_setpoint_) counters_.setpoints_missed += setpoint->index - last_setpoint_->index - 1;
      ++counters_.setpoints;
      last_setpoint_ = setpoint;
      last_heartbeat_ = now;  // the stream itself keeps the watchdog fed (Franka FCI)
      break;
    }
    default: on_command(*s, type, now, out); break;
  }
}

void Controller::on_begin(Session& s, std::span<const std::uint8_t> payload, std::vector<Outgoing>& out) {
  const auto begin = decode_begin(payload);
  if (!begin) {
    ++counters_.bad_payload;
    reject(s, LinkError::kBadBegin, "BEGIN fields inconsistent", out);
    return;
  }
  if (s.uploading && begin->total_bytes == s.begin.total_bytes && begin->chunk_bytes == s.begin.chunk_bytes &&
      begin->document_crc == s.begin.document_crc) {
    s.ack_pending = true;  // a retransmitted BEGIN: our ACK was lost
    flush(out);
    return;
  }
  if (begin->total_bytes > options_.max_document_bytes) {
    ++counters_.uploads_rejected;
    reject(s, LinkError::kTooLarge, std::to_string(begin->total_bytes) + " bytes > limit " +
               std::to_string(options_.max_document_bytes), out);
    return;
  }
  s.uploading = true;
  s.begin = *begin;
  s.buffer.assign(begin->total_bytes, 0);
  s.held.assign(begin->chunk_count, false);
  s.held_count = 0;
  s.contiguous = 0;
  s.unacked = 0;
  s.has_result = false;
  s.ack_pending = true;
  flush(out);
}

void Controller::on_chunk(Session& s, std::span<const std::uint8_t> payload, std::vector<Outgoing>& out) {
  const auto chunk = decode_chunk(payload);
  if (!s.uploading || s.has_result) {
    // Late chunks after the verdict: nothing to store; re-ack so the sender moves on.
    if (s.has_result) s.ack_pending = true; else ++counters_.unknown_session;
    return;
  }
  if (!chunk || chunk->index >= s.begin.chunk_count) { ++counters_.bad_payload; return; }
  const std::size_t offset = std::size_t{chunk->index} * s.begin.chunk_bytes;
  const std::size_t expected = std::min<std::size_t>(s.begin.chunk_bytes, s.begin.total_bytes - offset);
  if (chunk->data.size() != expected) { ++counters_.bad_payload; return; }
  ++counters_.chunks;
  s.ack_pending = true;
  if (s.held[chunk->index]) { ++counters_.duplicate_chunks; return; }
  std::copy(chunk->data.begin(), chunk->data.end(), s.buffer.begin() + static_cast<std::ptrdiff_t>(offset));
  s.held[chunk->index] = true;
  ++s.held_count;
  while (s.contiguous < s.begin.chunk_count && s.held[s.contiguous]) ++s.contiguous;
  if (++s.unacked >= kAckEvery || s.held_count == s.begin.chunk_count) flush(out);
}

void Controller::flush(std::vector<Outgoing>& out) {
  for (auto& [id, sp] : sessions_) {
    Session& s = *sp;
    if (!s.ack_pending) continue;
    s.ack_pending = false;
    s.unacked = 0;
    AckPayload a;
    if (s.has_result) {
      a.contiguous = a.received = s.begin.chunk_count;
    } else {
      a.contiguous = s.contiguous;
      a.received = s.held_count;
      for (std::uint32_t i = 0; i < 64; ++i) {
        const std::uint64_t k = std::uint64_t{s.contiguous} + 1 + i;
        if (k < s.begin.chunk_count && s.held[k]) a.later |= std::uint64_t{1} << i;
      }
    }
    reply(s, MessageType::kAck, encode(a), out);
  }
}

void Controller::on_end(Session& s, std::span<const std::uint8_t> payload, std::vector<Outgoing>& out) {
  const auto end = decode_end(payload);
  if (!end) { ++counters_.bad_payload; return; }
  if (!s.uploading) { reject(s, LinkError::kIncomplete, "END without BEGIN", out); return; }
  if (s.has_result) {  // a retransmitted END: the verdict was lost
    reply(s, MessageType::kResult, encode(s.result), out);
    return;
  }
  if (s.held_count != s.begin.chunk_count) {
    reject(s, LinkError::kIncomplete, std::to_string(s.held_count) + " of " +
               std::to_string(s.begin.chunk_count) + " chunks received", out);
    return;
  }
  ResultPayload& r = s.result;
  r = ResultPayload{};
  r.total_bytes = s.begin.total_bytes;
  r.document_crc = crc32(s.buffer);
  if (r.document_crc != s.begin.document_crc || r.document_crc != end->document_crc) {
    r.error = LinkError::kChecksumMismatch;
    r.message = "received document's crc32 differs from the sender's";
  } else if (state_ == ControllerState::kExecuting) {
    r.error = LinkError::kBusy;
    r.message = "controller is executing a trajectory; STOP it first";
  } else {
    DocumentInfo info;
    try {
      if (options_.validate) info = options_.validate(s.buffer);
      r.accepted = true;
    } catch (const std::exception& e) {
      r.error = LinkError::kInvalidDocument;
      r.message = e.what();
    }
    if (r.accepted) {
      accepted_ = std::move(s.buffer);
      accepted_crc_ = r.document_crc;
      accepted_duration_ = info.duration_s;
      progress_ = 0.0;
      if (state_ == ControllerState::kIdle) state_ = ControllerState::kReady;  // HOLD stays HOLD
    }
  }
  if (r.message.size() > kMaxResultMessage) r.message.resize(kMaxResultMessage);
  (r.accepted ? counters_.uploads_accepted : counters_.uploads_rejected) += 1;
  s.has_result = true;
  s.buffer = {};  // the partial-upload memory is released at the verdict
  s.held = {};
  reply(s, MessageType::kResult, encode(r), out);
}

void Controller::on_command(Session& s, MessageType type, Clock::time_point now, std::vector<Outgoing>& out) {
  switch (type) {
    case MessageType::kExecute:
      if (state_ == ControllerState::kHold) {
        last_error_ = LinkError::kHold;
      } else if (accepted_.empty()) {
        last_error_ = LinkError::kNoTrajectory;
      } else if (state_ != ControllerState::kExecuting) {  // idempotent while executing
        state_ = ControllerState::kExecuting;
        last_error_ = LinkError::kNone;
        execute_start_ = now;
        last_heartbeat_ = now;
        progress_ = 0.0;
      }
      break;
    case MessageType::kStop:
      if (state_ == ControllerState::kExecuting) state_ = ControllerState::kReady;
      break;
    case MessageType::kArm:
      if (state_ == ControllerState::kHold) {
        state_ = accepted_.empty() ? ControllerState::kIdle : ControllerState::kReady;
        last_error_ = LinkError::kNone;
      }
      break;
    case MessageType::kHeartbeat:
      last_heartbeat_ = now;
      break;
    default:
      break;
  }
  tick(now);
  reply_status(s, out);
}

void Controller::tick(Clock::time_point now) {
  if (state_ == ControllerState::kExecuting) {
    if (now - last_heartbeat_ > options_.watchdog) {
      state_ = ControllerState::kHold;
      last_error_ = LinkError::kWatchdog;
      ++counters_.watchdog_trips;
    } else {
      const double elapsed = std::chrono::duration<double>(now - execute_start_).count();
      progress_ = accepted_duration_ > 0.0 ? std::min(1.0, elapsed / accepted_duration_) : 1.0;
      if (progress_ >= 1.0) state_ = ControllerState::kReady;
    }
  }
  for (auto it = sessions_.begin(); it != sessions_.end();) {
    if (now - it->second->last_heard > options_.session_idle) it = sessions_.erase(it);
    else ++it;
  }
}

void Controller::serve(UdpSocket& socket, Clock::duration duration, const std::function<bool()>& stop) {
  constexpr auto kSlice = std::chrono::milliseconds(5);
  constexpr int kBatch = 256;  // datagrams drained before acks are flushed
  std::vector<std::uint8_t> buffer(kMaxDatagram + 1);
  std::vector<Outgoing> out;
  const Clock::time_point deadline = Clock::now() + duration;
  for (Clock::time_point now = Clock::now(); now < deadline; now = Clock::now()) {
    if (stop && stop()) return;
    const auto wait = std::min<Clock::duration>(kSlice, deadline - now);
    auto got = socket.receive(buffer, std::chrono::duration_cast<std::chrono::microseconds>(wait));
    for (int n = 0; got && n < kBatch; ++n) {
      handle(std::span(buffer.data(), got->size), got->from, Clock::now(), out);
      for (const Outgoing& o : out) socket.send_to(o.bytes, o.to);
      out.clear();
      got = socket.receive(buffer, std::chrono::microseconds(0));
    }
    if (got) handle(std::span(buffer.data(), got->size), got->from, Clock::now(), out);
    flush(out);
    tick(Clock::now());
    for (const Outgoing& o : out) socket.send_to(o.bytes, o.to);
    out.clear();
  }
}

}  // namespace aimpath::link
