#include "aimpath/link/sender.hpp"

#include <algorithm>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "aimpath/core/error.hpp"
#include "aimpath/link/crc32.hpp"

namespace aimpath::link {
namespace {

std::string seconds(std::chrono::milliseconds ms) {
  std::ostringstream s;
  s << static_cast<double>(ms.count()) / 1000.0 << " s";
  return s.str();
}

std::uint32_t random_session() {
  std::random_device device;
  std::uint32_t id = 0;
  for (int i = 0; i < 8 && id == 0; ++i) id = device();  // bounded; 0 is reserved
  return id == 0 ? 1 : id;
}

// Calls on(datagram) for every valid reply of this session from the controller until on
// returns true (-> true) or until `until` (-> false). Invalid replies are counted.
template <typename On>
bool await(UdpSocket& socket, const Endpoint& controller, std::uint32_t session, Clock::time_point until,
           UploadReport& report, std::vector<std::uint8_t>& buffer, On&& on) {
  // Bounded by time; the count guards against a flood of replies arriving forever.
  for (int n = 0; n < 1'000'000; ++n) {
    const auto now = Clock::now();
    const auto wait = until > now ? std::chrono::duration_cast<std::chrono::microseconds>(until - now)
                                  : std::chrono::microseconds(0);
    const auto got = socket.receive(buffer, wait);
    if (!got) return false;
    const ParseResult parsed = parse_datagram(std::span(buffer.data(), got->size));
    if (!parsed.datagram || !(got->from == controller) || parsed.datagram->header.session != session) {
      ++report.replies_dropped;
      continue;
    }
    if (on(*parsed.datagram)) return true;
  }
  return false;
}

}  // namespace

ControllerClient::ControllerClient(UdpSocket& socket, Endpoint controller, std::uint32_t session)
    : socket_(socket), controller_(controller), session_(session == 0 ? random_session() : session) {}

void ControllerClient::send(MessageType type, std::span<const std::uint8_t> payload, UploadReport& report) {
  socket_.send_to(encode_datagram({type, session_, ++sequence_, joint_state_ ? kFlagJointState : std::uint16_t{0}}, payload),
                  controller_);
  ++report.datagrams_sent;
}

UploadReport ControllerClient::upload(std::span<const std::uint8_t> document, const SendOptions& options) {
  if (document.empty()) throw InputError("upload: the document is empty");
  if (document.size() > 0xFFFFFFFFu) throw InputError("upload: the document exceeds 4 GiB");
  if (options.chunk_bytes == 0 || options.chunk_bytes > kMaxPayload - 4)
    throw std::invalid_argument("upload: chunk_bytes must be 1..1396");
  if (options.window == 0 || options.window > 4096) throw std::invalid_argument("upload: window must be 1..4096");
  if (options.retransmit.count() <= 0) throw std::invalid_argument("upload: retransmit must be > 0");

  const std::string who = "controller " + controller_.to_string();
  const auto deadline = Clock::now() + options.timeout;
  UploadReport report;
  report.document_crc = crc32(document);
  BeginPayload begin;
  begin.total_bytes = static_cast<std::uint32_t>(document.size());
  begin.chunk_bytes = static_cast<std::uint32_t>(options.chunk_bytes);
  begin.chunk_count = static_cast<std::uint32_t>((document.size() + options.chunk_bytes - 1) / options.chunk_bytes);
  begin.document_crc = report.document_crc;
  report.chunks = begin.chunk_count;
  const std::uint32_t n = begin.chunk_count;

  std::vector<std::uint8_t> buffer(kMaxDatagram + 1);
  std::vector<bool> acked(n, false), sent(n, false);
  std::vector<Clock::time_point> sent_at(n);
  std::uint32_t base = 0, acked_count = 0;
  std::optional<ResultPayload> rejection;

  auto apply_ack = [&](const AckPayload& a) {
    const std::uint32_t contiguous = std::min(a.contiguous, n);
    for (std::uint32_t i = base; i < contiguous; ++i)
      if (!acked[i]) { acked[i] = true; ++acked_count; }
    for (std::uint32_t i = 0; i < 64; ++i) {
      const std::uint64_t k = std::uint64_t{contiguous} + 1 + i;
      if (k < n && (a.later >> i & 1u) && !acked[k]) { acked[k] = true; ++acked_count; }
    }
    while (base < n && acked[base]) ++base;
  };
  // Replies during BEGIN and the chunks: ACKs, or a RESULT that refuses the upload.
  auto on_data_reply = [&](const Datagram& d) {
    if (d.header.type == MessageType::kAck) {
      if (auto a = decode_ack(d.payload)) { apply_ack(*a); return true; }
    } else if (d.header.type == MessageType::kResult) {
      if (auto r = decode_result(d.payload); r && !r->accepted) { rejection = r; return true; }
    }
    ++report.replies_dropped;
    return false;
  };
  auto refused = [&](const ResultPayload& r) {
    return ControllerRefused(who + " rejected the trajectory: " + to_string(r.error) +
                                 (r.message.empty() ? "" : ": " + r.message),
                             r.error);
  };

  // BEGIN until the first ACK.
  const auto begin_bytes = encode(begin);
  bool begun = false;
  for (int attempt = 0; !begun && Clock::now() < deadline; ++attempt) {
    if (attempt > 0) ++report.retransmissions;
    send(MessageType::kBegin, begin_bytes, report);
    begun = await(socket_, controller_, session_, std::min(deadline, Clock::now() + options.retransmit), report,
                  buffer, on_data_reply);
    if (rejection) throw refused(*rejection);
  }
  if (!begun) throw ProcessingError(who + " did not answer the upload's BEGIN within " + seconds(options.timeout));

  // Chunks: a window of chunks in flight, each resent after `retransmit` until acknowledged.
  while (acked_count < n) {
    const auto now = Clock::now();
    if (now >= deadline)
      throw ProcessingError(who + " acknowledged " + std::to_string(acked_count) + " of " + std::to_string(n) +
                            " chunks within " + seconds(options.timeout));
    const std::uint32_t end = static_cast<std::uint32_t>(std::min<std::uint64_t>(n, std::uint64_t{base} + options.window));
    for (std::uint32_t i = base; i < end; ++i) {
      if (acked[i] || (sent[i] && now - sent_at[i] < options.retransmit)) continue;
      if (sent[i]) ++report.retransmissions;
      const std::size_t offset = std::size_t{i} * options.chunk_bytes;
      const std::size_t size = std::min(options.chunk_bytes, document.size() - offset);
      send(MessageType::kChunk, encode(ChunkPayload{i, document.subspan(offset, size)}), report);
      sent[i] = true;
      sent_at[i] = now;
    }
    // Wait for the next ACK (or the retransmission time), then take every reply queued.
    await(socket_, controller_, session_, std::min(deadline, Clock::now() + options.retransmit), report, buffer,
          on_data_reply);
    await(socket_, controller_, session_, Clock::now(), report, buffer, [&](const Datagram& d) {
      on_data_reply(d);
      return false;
    });
    if (rejection) throw refused(*rejection);
  }

  // END until the verdict.
  std::optional<ResultPayload> verdict;
  const auto end_bytes = encode(EndPayload{report.document_crc});
  for (int attempt = 0; !verdict && Clock::now() < deadline; ++attempt) {
    if (attempt > 0) ++report.retransmissions;
    send(MessageType::kEnd, end_bytes, report);
    await(socket_, controller_, session_, std::min(deadline, Clock::now() + options.retransmit), report, buffer,
          [&](const Datagram& d) {
            if (d.header.type != MessageType::kResult) return false;  // late ACKs
            verdict = decode_result(d.payload);
            return verdict.has_value();
          });
  }
  if (!verdict)
    throw ProcessingError(who + " received every chunk but gave no verdict within " + seconds(options.timeout));
  if (!verdict->accepted) throw refused(*verdict);
  if (verdict->document_crc != report.document_crc || verdict->total_bytes != begin.total_bytes)
    throw ProcessingError(who + " accepted a document that differs from the one sent (crc32 or size)");
  return report;
}

bool ControllerClient::send_setpoint(const Setpoint& setpoint) {
  return socket_.send_to(encode_datagram({MessageType::kSetpoint, session_, ++sequence_}, encode(setpoint)),
                         controller_);
}

StreamReport ControllerClient::stream(std::span<const Setpoint> setpoints, Clock::time_point start,
                                      const StreamOptions& options, const std::function<bool()>& stop) {
  const std::uint32_t first = sequence_ + 1;
  sequence_ += static_cast<std::uint32_t>(setpoints.size());
  return stream_setpoints(socket_, controller_, session_, first, setpoints, start, options, stop);
}

ExecutionReport ControllerClient::execute(std::uint32_t document_crc, const ExecuteOptions& options,
                                          const std::function<void(const StatusPayload&)>& on_status) {
  if (options.timeout.count() <= 0 || options.heartbeat.count() <= 0 || options.retransmit.count() <= 0)
    throw std::invalid_argument("execute: timeout, heartbeat and retransmit must be > 0");
  const std::string who = "controller " + controller_.to_string();
  const auto start = Clock::now();
  const auto deadline = start + options.timeout;
  ExecutionReport report;
  UploadReport counts;
  std::vector<std::uint8_t> buffer(kMaxDatagram + 1);
  if (++run_ == 0) ++run_;
  const auto execute_bytes = encode(ExecutePayload{document_crc, run_});

  // One request/answer exchange: send until a STATUS comes back (or the deadline).
  auto exchange = [&](MessageType type, std::span<const std::uint8_t> payload) -> std::optional<StatusPayload> {
    std::optional<StatusPayload> status;
    for (int attempt = 0; !status && Clock::now() < deadline; ++attempt) {
      send(type, payload, counts);
      await(socket_, controller_, session_, std::min(deadline, Clock::now() + options.retransmit), counts, buffer,
            [&](const Datagram& d) {
              if (d.header.type == MessageType::kStatus) status = decode_status(d.payload, d.header.flags);
              return status.has_value();
            });
    }
    return status;
  };
  auto reason = [](const StatusPayload& s) {
    return std::string(to_string(s.last_error)) + (s.message.empty() ? "" : ": " + s.message);
  };
  auto give_up = [&](const std::string& what) {
    // Best effort: the arm must not go on unsupervised (the watchdog would hold it too).
    send(MessageType::kStop, {}, counts);
    return ProcessingError(what);
  };

  auto status = exchange(MessageType::kExecute, execute_bytes);
  if (!status) throw give_up(who + " did not answer EXECUTE within " + seconds(options.timeout));
  if (on_status) on_status(*status);
  if (status->state != ControllerState::kExecuting && status->state != ControllerState::kDone)
    throw ControllerRefused(who + " did not start the trajectory (" + to_string(status->state) + "): " + reason(*status),
                            status->last_error);
  // Heartbeats until DONE. Bounded by the deadline (and the count, a guard).
  for (std::uint64_t n = 0; status->state == ControllerState::kExecuting && n < 100'000'000; ++n) {
    const auto next = Clock::now() + options.heartbeat;
    if (next >= deadline)
      throw give_up(who + " did not finish the trajectory within " + seconds(options.timeout) + " (progress " +
                    std::to_string(static_cast<int>(std::clamp(status->progress, 0.0, 1.0) * 100.0)) + " %)");
    sleep_until(next);
    status = exchange(MessageType::kHeartbeat, {});
    if (!status) throw give_up(who + " stopped answering during the trajectory (timeout " + seconds(options.timeout) + ")");
    ++report.heartbeats;
    if (on_status) on_status(*status);
  }
  if (status->state != ControllerState::kDone)
    throw ProcessingError(who + " ended the trajectory in " + to_string(status->state) + ": " + reason(*status));
  report.final_status = *status;
  report.elapsed_s = std::chrono::duration<double>(Clock::now() - start).count();
  return report;
}

StatusPayload ControllerClient::command(MessageType type, const SendOptions& options) {
  if (type != MessageType::kExecute && type != MessageType::kStop && type != MessageType::kArm &&
      type != MessageType::kHeartbeat)
    throw std::invalid_argument("command: not a command message type");
  const auto deadline = Clock::now() + options.timeout;
  UploadReport report;
  std::vector<std::uint8_t> buffer(kMaxDatagram + 1);
  std::optional<StatusPayload> status;
  for (int attempt = 0; !status && Clock::now() < deadline; ++attempt) {
    send(type, {}, report);
    await(socket_, controller_, session_, std::min(deadline, Clock::now() + options.retransmit), report, buffer,
          [&](const Datagram& d) {
            if (d.header.type == MessageType::kStatus) status = decode_status(d.payload, d.header.flags);
            return status.has_value();
          });
  }
  if (!status)
    throw ProcessingError("controller " + controller_.to_string() + " did not answer within " +
                          seconds(options.timeout));
  return *status;
}

}  // namespace aimpath::link
