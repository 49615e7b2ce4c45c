#include "aimpath/link/controller.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <stdexcept>

#include "aimpath/link/crc32.hpp"
#include "aimpath/link/replay_window.hpp"
#include "aimpath/link/stream.hpp"

namespace aimpath::link {

// Acknowledge at least every this many new chunks even inside a batch, so the sender's
// window keeps moving while the controller drains a full socket buffer.
constexpr std::uint32_t kAckEvery = 32;

struct Controller::Session {
  std::uint32_t id = 0;
  Endpoint peer;
  ReplayWindow replay;
  Clock::time_point last_heard{};
  Clock::time_point last_progress{};  // BEGIN or the last new chunk
  bool uploading = false;
  bool expired = false;  // the last upload was discarded for idling
  BeginPayload begin{};
  std::vector<std::uint8_t> buffer;  // grown as chunks arrive, up to begin.total_bytes
  std::vector<bool> held;            // grown as chunks arrive, up to begin.chunk_count
  std::uint32_t held_count = 0;
  std::uint32_t contiguous = 0;
  std::uint32_t unacked = 0;
  // CRC-32 of chunks [0, crc_chunks), advanced as the contiguous prefix grows, so the
  // document's checksum is ready at END instead of a pass over the whole buffer then.
  std::uint32_t prefix_crc = 0;
  std::uint32_t crc_chunks = 0;
  bool ack_pending = false;
  bool has_result = false;  // the upload was judged: END is answered with `result`
  ResultPayload result;
  std::uint32_t last_run = 0;  // ExecutePayload::run of this session's last started run
  bool wants_joints = false;   // its last datagram asked for the joint state (kFlagJointState)
};

namespace {
std::string hex(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

// Frees a vector's memory (assigning {} keeps its capacity).
template <typename T>
void release(std::vector<T>& v) {
  std::vector<T>().swap(v);
}

bool same_host(const Endpoint& a, const Endpoint& b) {
  return a.address.sin_addr.s_addr == b.address.sin_addr.s_addr;
}
}  // namespace

Controller::Controller(ControllerOptions options) : options_(std::move(options)) {}
Controller::~Controller() = default;

std::size_t Controller::session_count() const { return sessions_.size(); }

std::size_t Controller::buffered_bytes() const {
  std::size_t n = 0;
  for (const auto& [id, s] : sessions_) n += s->buffer.capacity();
  return n;
}

void Controller::discard_upload(Session& s) {
  s.uploading = false;
  s.expired = true;
  s.has_result = false;
  release(s.buffer);
  release(s.held);
  s.held_count = s.contiguous = s.unacked = s.crc_chunks = 0;
  s.ack_pending = false;
}

Controller::Session* Controller::find_or_open(std::uint32_t id, const Endpoint& from, Clock::time_point now,
                                              bool may_open, bool begins_upload) {
  if (auto it = sessions_.find(id); it != sessions_.end()) return it->second.get();
  if (!may_open || id == 0) return nullptr;
  auto in_progress = [](const Session& s) { return s.uploading && !s.has_result; };
  if (begins_upload) {
    // One partial upload per sending host: a sender that starts again (a new `aimpath
    // send` after one that was killed) replaces its unfinished upload.
    for (auto it = sessions_.begin(); it != sessions_.end();) {
      if (in_progress(*it->second) && same_host(it->second->peer, from)) {
        ++counters_.uploads_replaced;
        it = sessions_.erase(it);
      } else {
        ++it;
      }
    }
  }
  if (sessions_.size() >= options_.max_sessions) tick(now);  // free idle sessions first
  if (sessions_.size() >= options_.max_sessions && options_.max_sessions > 0) {
    // Then the least recently heard session that holds no partial upload (judged, or
    // commands only) and did not start the run; else the upload idle the longest. A new
    // sender always gets a session: partial uploads cannot lock the controller.
    auto victim = sessions_.end();
    auto rank = [&](const Session& s) {
      if (s.id == run_session_ && state_ == ControllerState::kExecuting) return std::pair{2, s.last_heard};
      if (in_progress(s)) return std::pair{1, s.last_progress};
      return std::pair{0, s.last_heard};
    };
    for (auto it = sessions_.begin(); it != sessions_.end(); ++it)
      if (victim == sessions_.end() || rank(*it->second) < rank(*victim->second)) victim = it;
    if (in_progress(*victim->second)) ++counters_.uploads_evicted;
    sessions_.erase(victim);
  }
  if (sessions_.size() >= options_.max_sessions) return nullptr;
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
  p.message = last_error_message_;
  if (s.wants_joints && joint_state_) {
    p.joints = joint_state_;
    out.push_back({s.peer, encode_datagram({MessageType::kStatus, s.id, ++sequence_, kFlagJointState}, encode(p))});
    return;
  }
  reply(s, MessageType::kStatus, encode(p), out);
}

void Controller::set_joint_state(std::span<const double> q, std::span<const double> qd) {
  if (q.empty() || q.size() > kMaxSetpointJoints || qd.size() != q.size())
    throw std::invalid_argument("Controller::set_joint_state: 1..8 joints, q and qd of one size");
  // An encoder that reads no number makes the whole state unknown: a 0 in its place would
  // be a joint angle the arm is not at, and a sender plans from it.
  for (std::size_t i = 0; i < q.size(); ++i)
    if (!std::isfinite(q[i]) || !std::isfinite(qd[i])) {
      joint_state_.reset();
      return;
    }
  JointState j;
  j.joint_count = static_cast<std::uint16_t>(q.size());
  std::copy(q.begin(), q.end(), j.q.begin());
  std::copy(qd.begin(), qd.end(), j.qd.begin());
  joint_state_ = j;
}

void Controller::set_error(LinkError error, std::string message) {
  last_error_ = error;
  last_error_message_ = std::move(message);
  if (last_error_message_.size() > kMaxResultMessage) last_error_message_.resize(kMaxResultMessage);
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
  if (type == MessageType::kBegin && !known && d.header.session != 0) {
    // A BEGIN the controller refuses anyway takes no session (and evicts none).
    const auto begin = decode_begin(d.payload);
    if (!begin || begin->total_bytes > options_.max_document_bytes) {
      Session temp;
      temp.id = d.header.session;
      temp.peer = from;
      on_begin(temp, d.payload, now, out);
      return;
    }
  }
  Session* s = find_or_open(d.header.session, from, now, opens, type == MessageType::kBegin);
  if (s == nullptr && type == MessageType::kStop && d.payload.empty()) {
    // STOP always works: also from a sender the controller holds no session for.
    Session temp;
    temp.id = d.header.session;
    temp.peer = from;
    on_command(temp, type, d.payload, now, out);
    return;
  }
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
  s->wants_joints = (d.header.flags & kFlagJointState) != 0;
  switch (type) {
    case MessageType::kBegin: on_begin(*s, d.payload, now, out); break;
    case MessageType::kChunk: on_chunk(*s, d.payload, now, out); break;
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
    default: on_command(*s, type, d.payload, now, out); break;
  }
}

void Controller::on_begin(Session& s, std::span<const std::uint8_t> payload, Clock::time_point now,
                          std::vector<Outgoing>& out) {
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
    const std::string why = std::to_string(begin->total_bytes) + " bytes > limit " +
                            std::to_string(options_.max_document_bytes);
    set_error(LinkError::kTooLarge, why);
    reject(s, LinkError::kTooLarge, why, out);
    return;
  }
  s.uploading = true;
  s.expired = false;
  s.begin = *begin;
  release(s.buffer);  // allocated as the chunks arrive
  release(s.held);
  s.last_progress = now;
  s.held_count = 0;
  s.contiguous = 0;
  s.unacked = 0;
  s.prefix_crc = 0;
  s.crc_chunks = 0;
  s.has_result = false;
  s.ack_pending = true;
  flush(out);
}

void Controller::on_chunk(Session& s, std::span<const std::uint8_t> payload, Clock::time_point now,
                          std::vector<Outgoing>& out) {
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
  // Only inside the sender's window: memory follows what arrived, not what BEGIN declared.
  if (chunk->index >= s.contiguous && chunk->index - s.contiguous >= kMaxChunksAhead) { ++counters_.chunk_ahead; return; }
  ++counters_.chunks;
  s.ack_pending = true;
  if (chunk->index < s.held.size() && s.held[chunk->index]) { ++counters_.duplicate_chunks; return; }
  const std::size_t end = offset + expected;
  if (end > s.buffer.size()) {
    if (end > s.buffer.capacity())  // geometric growth, never past the declared size
      s.buffer.reserve(std::min<std::size_t>(s.begin.total_bytes, std::max(end, 2 * s.buffer.capacity())));
    s.buffer.resize(end);
  }
  if (chunk->index >= s.held.size()) s.held.resize(chunk->index + 1, false);
  s.last_progress = now;
  std::copy(chunk->data.begin(), chunk->data.end(), s.buffer.begin() + static_cast<std::ptrdiff_t>(offset));
  s.held[chunk->index] = true;
  ++s.held_count;
  while (s.contiguous < s.held.size() && s.held[s.contiguous]) ++s.contiguous;
  if (s.contiguous > s.crc_chunks) {
    const std::size_t from = std::size_t{s.crc_chunks} * s.begin.chunk_bytes;
    const std::size_t to = std::min<std::size_t>(std::size_t{s.contiguous} * s.begin.chunk_bytes, s.begin.total_bytes);
    s.prefix_crc = crc32(std::span(s.buffer).subspan(from, to - from), s.prefix_crc);
    s.crc_chunks = s.contiguous;
  }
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
        if (k < s.held.size() && s.held[k]) a.later |= std::uint64_t{1} << i;
      }
    }
    reply(s, MessageType::kAck, encode(a), out);
  }
}

void Controller::on_end(Session& s, std::span<const std::uint8_t> payload, std::vector<Outgoing>& out) {
  const auto end = decode_end(payload);
  if (!end) { ++counters_.bad_payload; return; }
  if (!s.uploading) {
    reject(s, LinkError::kIncomplete,
           s.expired ? "upload discarded: no new chunk for " + std::to_string(options_.upload_idle.count()) + " ms"
                     : std::string("END without BEGIN"),
           out);
    return;
  }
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
  r.document_crc = s.crc_chunks == s.begin.chunk_count ? s.prefix_crc : crc32(s.buffer);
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
    if (r.accepted && options_.store) {  // acknowledged only once stored
      try {
        options_.store(s.buffer);
      } catch (const std::exception& e) {
        r.accepted = false;
        r.error = LinkError::kNotStored;
        r.message = std::string("not stored: ") + e.what();
      }
    }
    if (r.accepted) {
      accepted_ = std::move(s.buffer);
      accepted_crc_ = r.document_crc;
      setpoints_ = std::move(info.setpoints);
      accepted_duration_ = setpoints_.empty() ? info.duration_s : setpoints_.back().t - setpoints_.front().t;
      next_setpoint_ = 0;
      progress_ = 0.0;
      // HOLD stays HOLD (only ARM leaves it).
      if (state_ == ControllerState::kIdle || state_ == ControllerState::kDone) state_ = ControllerState::kReady;
    }
  }
  if (r.message.size() > kMaxResultMessage) r.message.resize(kMaxResultMessage);
  if (!r.accepted) set_error(r.error, r.message);
  (r.accepted ? counters_.uploads_accepted : counters_.uploads_rejected) += 1;
  s.has_result = true;
  release(s.buffer);  // the partial-upload memory is released at the verdict
  release(s.held);
  reply(s, MessageType::kResult, encode(r), out);
}

void Controller::on_command(Session& s, MessageType type, std::span<const std::uint8_t> payload,
                            Clock::time_point now, std::vector<Outgoing>& out) {
  if (type != MessageType::kExecute && !payload.empty()) {
    ++counters_.bad_payload;  // commands other than EXECUTE carry nothing
    return;
  }
  switch (type) {
    case MessageType::kExecute: {
      std::optional<ExecutePayload> named;
      if (!payload.empty()) {
        named = decode_execute(payload);
        if (!named) {
          ++counters_.bad_payload;
          return;
        }
      }
      tick(now, out);  // a run that just ended is DONE before this EXECUTE is judged
      if (state_ == ControllerState::kHold) {
        set_error(LinkError::kHold, "EXECUTE refused in HOLD: send ARM first");
      } else if (accepted_.empty()) {
        set_error(LinkError::kNoTrajectory, "EXECUTE refused: no trajectory accepted");
      } else if (named && named->document_crc != accepted_crc_) {
        set_error(LinkError::kWrongTrajectory, "EXECUTE names crc32 " + hex(named->document_crc) +
                                                   ", the accepted trajectory is " + hex(accepted_crc_));
      } else if (named && named->run == s.last_run) {
        // A retransmitted EXECUTE of a run already started: answered, never restarted.
      } else if (state_ != ControllerState::kExecuting) {  // idempotent while executing
        state_ = ControllerState::kExecuting;
        set_error(LinkError::kNone, {});
        execute_start_ = now;
        last_heartbeat_ = now;
        progress_ = 0.0;
        next_setpoint_ = 0;
        run_session_ = s.id;
        ++counters_.runs_started;
        if (named) s.last_run = named->run;
      }
      break;
    }
    case MessageType::kStop:
      hold("STOP received: HOLD until ARM");
      break;
    case MessageType::kArm:
      if (state_ == ControllerState::kHold) {
        state_ = accepted_.empty() ? ControllerState::kIdle : ControllerState::kReady;
        set_error(LinkError::kNone, {});
      }
      break;
    case MessageType::kHeartbeat:
      last_heartbeat_ = now;
      break;
    default:
      break;
  }
  tick(now, out);
  reply_status(s, out);
}

void Controller::hold(std::string reason) {
  state_ = ControllerState::kHold;
  set_error(LinkError::kStopped, std::move(reason));
}

void Controller::hold(std::string reason, std::vector<Outgoing>& out) {
  hold(std::move(reason));
  if (const auto it = sessions_.find(run_session_); it != sessions_.end()) reply_status(*it->second, out);
}

void Controller::tick(Clock::time_point now) {
  std::vector<Outgoing> discard;
  tick(now, discard);
}

void Controller::tick(Clock::time_point now, std::vector<Outgoing>& out) {
  if (state_ == ControllerState::kExecuting) {
    if (now - last_heartbeat_ > options_.watchdog) {
      state_ = ControllerState::kHold;
      set_error(LinkError::kWatchdog, "watchdog: no HEARTBEAT or SETPOINT for more than " +
                                          std::to_string(options_.watchdog.count()) + " ms while executing");
      ++counters_.watchdog_trips;
    } else {
      const double elapsed = std::chrono::duration<double>(now - execute_start_).count();
      // The setpoints due by now, in order (a late loop catches up: none is skipped).
      if (!setpoints_.empty()) {
        const double t0 = setpoints_.front().t;
        for (; next_setpoint_ < setpoints_.size() && setpoints_[next_setpoint_].t - t0 <= elapsed; ++next_setpoint_) {
          const Setpoint& sp = setpoints_[next_setpoint_];
          const double lateness = elapsed - (sp.t - t0);
          counters_.stream_max_lateness_s = std::max(counters_.stream_max_lateness_s, lateness);
          if (lateness > std::chrono::duration<double>(options_.late_limit).count()) ++counters_.stream_late;
          ++counters_.stream_sent;
          if (options_.stream_to)
            out.push_back({*options_.stream_to,
                           encode_datagram({MessageType::kSetpoint, run_session_, ++sequence_}, encode(sp))});
        }
      }
      progress_ = accepted_duration_ > 0.0 ? std::min(1.0, elapsed / accepted_duration_) : 1.0;
      if (progress_ >= 1.0 && next_setpoint_ >= setpoints_.size()) {
        state_ = ControllerState::kDone;
        ++counters_.runs_done;
      }
    }
  }
  for (auto it = sessions_.begin(); it != sessions_.end();) {
    Session& s = *it->second;
    if (now - s.last_heard > options_.session_idle) {
      it = sessions_.erase(it);
      continue;
    }
    if (s.uploading && !s.has_result && now - s.last_progress > options_.upload_idle) {
      ++counters_.uploads_expired;  // chunks repeated, or none: the upload is not moving
      discard_upload(s);
    }
    ++it;
  }
}

Clock::time_point Controller::next_deadline() const {
  if (state_ != ControllerState::kExecuting) return Clock::time_point::max();
  auto at = [&](double seconds) { return execute_start_ + to_clock_duration(seconds); };
  Clock::time_point next = last_heartbeat_ + options_.watchdog + std::chrono::nanoseconds(1);
  next = std::min(next, at(accepted_duration_));
  if (next_setpoint_ < setpoints_.size())
    next = std::min(next, at(setpoints_[next_setpoint_].t - setpoints_.front().t));
  return next;
}

void Controller::serve(UdpSocket& socket, Clock::duration duration, const std::function<bool()>& stop) {
  constexpr auto kSlice = std::chrono::milliseconds(5);
  constexpr auto kPacedSlice = std::chrono::milliseconds(1);
  constexpr int kBatch = 256;  // datagrams drained before acks are flushed
  std::vector<std::uint8_t> buffer(kMaxDatagram + 1);
  std::vector<Outgoing> out;
  auto send_all = [&] {
    for (const Outgoing& o : out) socket.send_to(o.bytes, o.to);
    out.clear();
  };
  const Clock::time_point deadline = Clock::now() + duration;
  for (Clock::time_point now = Clock::now(); now < deadline; now = Clock::now()) {
    if (stop && stop()) return;
    if (state_ == ControllerState::kExecuting) {
      // The paced loop: emit what is due, answer what arrived, sleep to the next deadline.
      tick(now, out);
      send_all();
      for (int n = 0; n < kBatch; ++n) {
        const auto got = socket.receive(buffer, std::chrono::microseconds(0));
        if (!got) break;
        handle(std::span(buffer.data(), got->size), got->from, Clock::now(), out);
        send_all();
      }
      flush(out);
      tick(Clock::now(), out);
      send_all();
      sleep_until(std::min({next_deadline(), Clock::now() + kPacedSlice, deadline}));
      continue;
    }
    const auto wait = std::min<Clock::duration>(kSlice, deadline - now);
    auto got = socket.receive(buffer, std::chrono::duration_cast<std::chrono::microseconds>(wait));
    for (int n = 0; got && n < kBatch; ++n) {
      handle(std::span(buffer.data(), got->size), got->from, Clock::now(), out);
      send_all();
      if (state_ == ControllerState::kExecuting) break;  // to the paced loop
      got = socket.receive(buffer, std::chrono::microseconds(0));
    }
    if (got && state_ != ControllerState::kExecuting)
      handle(std::span(buffer.data(), got->size), got->from, Clock::now(), out);
    flush(out);
    tick(Clock::now(), out);
    send_all();
  }
}

}  // namespace aimpath::link
