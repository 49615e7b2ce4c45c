// The reference controller's protocol logic, driven without sockets and with explicit
// time: uploads in any order, every rejection path, garbage, bounded sessions and memory,
// and the watchdog with its re-arm.
#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <stdexcept>

#include "aimpath/link/controller.hpp"
#include "aimpath/link/crc32.hpp"

namespace aimpath::link {
namespace {

using namespace std::chrono_literals;

std::vector<std::uint8_t> random_document(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<std::uint8_t> d(n);
  for (auto& b : d) b = static_cast<std::uint8_t>(rng());
  return d;
}

// Builds a sender's datagrams for one session and feeds them to a controller.
struct Peer {
  Peer(Controller& c, std::uint32_t id) : controller(c), session(id) {}
  Controller& controller;
  std::uint32_t session;
  Endpoint from = loopback(40000);
  std::uint32_t sequence = 0;
  Clock::time_point now = Clock::time_point{} + 1h;
  std::vector<Outgoing> out;

  std::vector<std::uint8_t> datagram(MessageType type, const std::vector<std::uint8_t>& payload) {
    return encode_datagram({type, session, ++sequence}, payload);
  }
  void feed(const std::vector<std::uint8_t>& d) { controller.handle(d, from, now, out); }
  void send(MessageType type, const std::vector<std::uint8_t>& payload = {}) { feed(datagram(type, payload)); }
  void begin(const std::vector<std::uint8_t>& doc, std::uint32_t chunk, std::uint32_t crc) {
    send(MessageType::kBegin,
         encode(BeginPayload{static_cast<std::uint32_t>(doc.size()), chunk,
                             static_cast<std::uint32_t>((doc.size() + chunk - 1) / chunk), crc}));
  }
  void chunk(const std::vector<std::uint8_t>& doc, std::uint32_t chunk_bytes, std::uint32_t i) {
    const std::size_t at = std::size_t{i} * chunk_bytes;
    const std::size_t n = std::min<std::size_t>(chunk_bytes, doc.size() - at);
    send(MessageType::kChunk, encode(ChunkPayload{i, std::span(doc).subspan(at, n)}));
  }
  // The last reply of type, decoded by parse_datagram; fails the test if none.
  std::optional<Datagram> last(MessageType type) {
    for (auto it = out.rbegin(); it != out.rend(); ++it) {
      const auto r = parse_datagram(it->bytes);
      if (r.datagram && r.datagram->header.type == type) return r.datagram;
    }
    return std::nullopt;
  }
  ResultPayload result() {
    const auto d = last(MessageType::kResult);
    EXPECT_TRUE(d);
    return d ? *decode_result(d->payload) : ResultPayload{};
  }
  StatusPayload status() {
    const auto d = last(MessageType::kStatus);
    EXPECT_TRUE(d);
    return d ? *decode_status(d->payload) : StatusPayload{};
  }
  void upload(const std::vector<std::uint8_t>& doc, std::uint32_t chunk_bytes) {
    const std::uint32_t crc = crc32(doc);
    begin(doc, chunk_bytes, crc);
    const auto n = static_cast<std::uint32_t>((doc.size() + chunk_bytes - 1) / chunk_bytes);
    for (std::uint32_t i = 0; i < n; ++i) chunk(doc, chunk_bytes, i);
    send(MessageType::kEnd, encode(EndPayload{crc}));
  }
};

TEST(LinkController, ChunksInAnyOrderReassembleTheIdenticalDocument) {
  Controller c;
  Peer p(c, 11);
  const auto doc = random_document(5000, 1);
  p.begin(doc, 1000, crc32(doc));
  ASSERT_TRUE(p.last(MessageType::kAck));
  for (std::uint32_t i : {4u, 2u, 0u, 3u, 1u}) p.chunk(doc, 1000, i);
  c.flush(p.out);
  const auto ack = decode_ack(p.last(MessageType::kAck)->payload);
  EXPECT_EQ(ack->contiguous, 5u);
  EXPECT_EQ(ack->received, 5u);
  p.send(MessageType::kEnd, encode(EndPayload{crc32(doc)}));
  const auto r = p.result();
  EXPECT_TRUE(r.accepted) << r.message;
  EXPECT_EQ(r.document_crc, crc32(doc));
  EXPECT_EQ(c.accepted_document(), doc);
  EXPECT_EQ(c.state(), ControllerState::kReady);
  EXPECT_EQ(c.buffered_bytes(), 0u);  // released at the verdict
  // A retransmitted END (the RESULT was lost) gets the same verdict, once counted.
  p.send(MessageType::kEnd, encode(EndPayload{crc32(doc)}));
  EXPECT_TRUE(p.result().accepted);
  EXPECT_EQ(c.accepted_count(), 1u);
}

TEST(LinkController, SelectiveAckReportsHeldChunksBeyondAGap) {
  Controller c;
  Peer p(c, 12);
  const auto doc = random_document(1000, 2);
  p.begin(doc, 100, crc32(doc));
  for (std::uint32_t i : {0u, 1u, 3u, 5u}) p.chunk(doc, 100, i);
  c.flush(p.out);
  const auto ack = decode_ack(p.last(MessageType::kAck)->payload);
  EXPECT_EQ(ack->contiguous, 2u);
  EXPECT_EQ(ack->received, 4u);
  EXPECT_EQ(ack->later, 0b101u);  // bit 0 = chunk 3, bit 2 = chunk 5
}

TEST(LinkController, DuplicateAndStaleSequencesAreDroppedAndCounted) {
  Controller c;
  Peer p(c, 13);
  const auto doc = random_document(300, 3);
  p.begin(doc, 100, crc32(doc));
  const auto d = p.datagram(MessageType::kChunk, encode(ChunkPayload{0, std::span(doc).first(100)}));
  p.feed(d);
  p.feed(d);  // the network duplicated it
  EXPECT_EQ(c.counters().duplicate, 1u);
  EXPECT_EQ(c.counters().chunks, 1u);
  p.chunk(doc, 100, 0);  // the sender retransmitted it (new sequence)
  EXPECT_EQ(c.counters().duplicate_chunks, 1u);
  p.sequence = 200;
  p.send(MessageType::kHeartbeat);
  const auto old = encode_datagram({MessageType::kHeartbeat, 13, 100}, {});
  p.feed(old);
  EXPECT_EQ(c.counters().stale, 1u);
}

TEST(LinkController, EndBeforeEveryChunkIsRefused) {
  Controller c;
  Peer p(c, 14);
  const auto doc = random_document(300, 4);
  p.begin(doc, 100, crc32(doc));
  p.chunk(doc, 100, 0);
  p.chunk(doc, 100, 2);
  p.send(MessageType::kEnd, encode(EndPayload{crc32(doc)}));
  EXPECT_FALSE(p.result().accepted);
  EXPECT_EQ(p.result().error, LinkError::kIncomplete);
  EXPECT_TRUE(c.accepted_document().empty());
  EXPECT_EQ(c.state(), ControllerState::kIdle);
}

TEST(LinkController, ChecksumMismatchIsRefused) {
  Controller c;
  Peer p(c, 15);
  const auto doc = random_document(250, 5);
  p.begin(doc, 100, crc32(doc) ^ 1u);  // the sender's claim differs from what arrives
  for (std::uint32_t i = 0; i < 3; ++i) p.chunk(doc, 100, i);
  p.send(MessageType::kEnd, encode(EndPayload{crc32(doc) ^ 1u}));
  EXPECT_EQ(p.result().error, LinkError::kChecksumMismatch);
  EXPECT_TRUE(c.accepted_document().empty());
}

TEST(LinkController, ValidatorRejectionIsReportedWithItsMessage) {
  ControllerOptions o;
  o.validate = [](std::span<const std::uint8_t>) -> DocumentInfo {
    throw std::runtime_error("doc: samples[2].t: not strictly increasing");
  };
  Controller c(o);
  Peer p(c, 16);
  p.upload(random_document(500, 6), 200);
  const auto r = p.result();
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.error, LinkError::kInvalidDocument);
  EXPECT_EQ(r.message, "doc: samples[2].t: not strictly increasing");
  EXPECT_EQ(c.state(), ControllerState::kIdle);
  EXPECT_EQ(c.counters().uploads_rejected, 1u);
}

TEST(LinkController, GarbageNeverChangesStateAndIsCounted) {
  Controller c;
  Peer p(c, 17);
  std::mt19937 rng(7);
  constexpr int kGarbage = 5000;
  for (int i = 0; i < kGarbage; ++i) {
    std::vector<std::uint8_t> g(rng() % 200);
    for (auto& b : g) b = static_cast<std::uint8_t>(rng());
    if (i % 2 && g.size() >= 4) { g[0] = 'A'; g[1] = 'I'; g[2] = 'M'; g[3] = 'P'; }  // past the magic
    p.feed(g);
  }
  // Valid datagrams that must not act: chunks of no session, the controller's own types,
  // and an inconsistent BEGIN (answered with a refusal, nothing allocated).
  const std::vector<std::uint8_t> data(10, 1);
  p.session = 999;
  p.send(MessageType::kChunk, encode(ChunkPayload{0, data}));
  p.send(MessageType::kStatus, encode(StatusPayload{}));
  p.send(MessageType::kBegin, encode(BeginPayload{100, 10, 3, 0}));
  EXPECT_EQ(c.counters().datagrams, kGarbage + 3u);
  EXPECT_EQ(c.counters().dropped(), kGarbage + 3u);
  EXPECT_EQ(c.counters().unknown_session, 1u);
  EXPECT_EQ(c.counters().wrong_direction, 1u);
  EXPECT_EQ(c.state(), ControllerState::kIdle);
  EXPECT_TRUE(c.accepted_document().empty());
  EXPECT_EQ(c.buffered_bytes(), 0u);
  EXPECT_EQ(p.result().error, LinkError::kBadBegin);
}

// The bound derived from the arm's largest document: one of exactly that size goes
// through, one declaring a byte more is refused at BEGIN with nothing held.
TEST(LinkController, TheUploadBoundIsTheArmsLargestDocument) {
  ControllerOptions o;
  o.max_document_bytes = max_document_bytes(5, 20);
  Controller c(o);
  Peer a(c, 1);
  const auto doc = random_document(o.max_document_bytes, 21);
  a.upload(doc, 1000);
  EXPECT_TRUE(a.result().accepted);
  EXPECT_EQ(c.accepted_document(), doc);
  Peer b(c, 2);
  b.from = loopback(40001);
  const auto big = random_document(o.max_document_bytes + 1, 22);
  b.begin(big, 1000, crc32(big));
  EXPECT_EQ(b.result().error, LinkError::kTooLarge);
  EXPECT_EQ(c.buffered_bytes(), 0u);
  // The default is the bound for the stream's most joints.
  EXPECT_EQ(ControllerOptions{}.max_document_bytes, max_document_bytes(kMaxSetpointJoints, kDefaultMaxSamples));
  EXPECT_THROW(max_document_bytes(kMaxSetpointJoints + 1, 10), std::invalid_argument);
  EXPECT_THROW(max_document_bytes(5, 0), std::invalid_argument);
}

// STATUS carries the encoders' joints to a sender that asks (kFlagJointState) once the
// controller knows them; a sender that does not ask gets the STATUS it always got.
TEST(LinkController, StatusCarriesTheJointStateToSendersThatAsk) {
  Controller c;
  Peer old_sender(c, 1), asks(c, 2);
  asks.from = loopback(40001);
  asks.feed(encode_datagram({MessageType::kHeartbeat, asks.session, ++asks.sequence, kFlagJointState}, {}));
  auto d = asks.last(MessageType::kStatus);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->header.flags, 0u);  // nothing known yet: the plain STATUS
  const std::vector<double> q = {0.1, -0.9, 1.5, 0.0, 0.9}, qd = {0.0, 0.01, -0.02, 0.0, 0.5};
  c.set_joint_state(q, qd);
  asks.out.clear();
  asks.feed(encode_datagram({MessageType::kHeartbeat, asks.session, ++asks.sequence, kFlagJointState}, {}));
  d = asks.last(MessageType::kStatus);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->header.flags, kFlagJointState);
  const auto s = decode_status(d->payload, d->header.flags);
  ASSERT_TRUE(s && s->joints);
  EXPECT_EQ(s->joints->joint_count, 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(s->joints->q[i], q[i]);
    EXPECT_EQ(s->joints->qd[i], qd[i]);
  }
  EXPECT_EQ(s->joints->q[5], 0.0);
  old_sender.send(MessageType::kHeartbeat);
  d = old_sender.last(MessageType::kStatus);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->header.flags, 0u);
  EXPECT_EQ(d->payload.size(), 20u);
  EXPECT_FALSE(decode_status(d->payload)->joints);
  EXPECT_THROW(c.set_joint_state(std::vector<double>(9, 0.0), std::vector<double>(9, 0.0)), std::invalid_argument);
  EXPECT_THROW(c.set_joint_state(q, std::vector<double>(4, 0.0)), std::invalid_argument);
}

// An encoder that reads no number (NaN, ±inf, in q or in qd) makes the joint state unknown:
// the STATUS a sender asked joints of is the plain one, not a 0 standing for the joint;
// the next finite reading brings the joints back.
TEST(LinkController, NonFiniteEncoderValuesReportNoJointState) {
  Controller c;
  Peer asks(c, 2);
  asks.from = loopback(40001);
  const auto status = [&] {
    asks.out.clear();
    asks.feed(encode_datagram({MessageType::kHeartbeat, asks.session, ++asks.sequence, kFlagJointState}, {}));
    return asks.last(MessageType::kStatus);
  };
  const std::vector<double> q = {0.1, -0.9, 1.5, 0.0, 0.9}, qd(5, 0.0);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (std::size_t joint : {0u, 4u})
    for (double bad : {nan, inf, -inf})
      for (bool in_q : {true, false}) {
        c.set_joint_state(q, qd);
        auto d = status();
        ASSERT_TRUE(d);
        ASSERT_EQ(d->header.flags, kFlagJointState);
        std::vector<double> bq = q, bqd = qd;
        (in_q ? bq : bqd)[joint] = bad;
        c.set_joint_state(bq, bqd);
        EXPECT_FALSE(c.joint_state()) << joint << " " << bad << " " << in_q;
        d = status();
        ASSERT_TRUE(d);
        EXPECT_EQ(d->header.flags, 0u) << joint << " " << bad << " " << in_q;
        EXPECT_EQ(d->payload.size(), 20u);
        const auto s = decode_status(d->payload, d->header.flags);
        ASSERT_TRUE(s);
        EXPECT_FALSE(s->joints);
      }
  c.set_joint_state(q, qd);
  const auto d = status();
  ASSERT_TRUE(d);
  const auto s = decode_status(d->payload, d->header.flags);
  ASSERT_TRUE(s && s->joints);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(s->joints->q[i], q[i]);
}

// A sender on its own host (the controller keeps one partial upload per host).
Endpoint host(int n) { return parse_endpoint("10.0.0." + std::to_string(n) + ":40000"); }

TEST(LinkController, SessionsAndMemoryAreBounded) {
  ControllerOptions o;
  o.max_sessions = 2;
  o.max_document_bytes = 10'000;
  o.session_idle = 1s;
  Controller c(o);
  Peer a(c, 1), b{c, 2}, d{c, 3};
  a.from = host(1);
  b.from = host(2);
  d.from = host(3);
  const auto doc = random_document(10'000, 8);
  a.begin(doc, 1000, crc32(doc));
  b.begin(doc, 1000, crc32(doc));
  EXPECT_EQ(c.buffered_bytes(), 0u);  // nothing is allocated at BEGIN
  a.chunk(doc, 1000, 0);
  b.now += 10ms;  // b's upload is the more recent one
  b.chunk(doc, 1000, 0);
  EXPECT_EQ(c.buffered_bytes(), 2000u);
  // A third sender gets a session: the upload idle the longest (a's) gives way.
  d.now += 20ms;
  d.begin(doc, 1000, crc32(doc));
  EXPECT_EQ(c.session_count(), 2u);
  EXPECT_TRUE(d.last(MessageType::kAck));
  EXPECT_EQ(c.counters().uploads_evicted, 1u);
  EXPECT_EQ(c.counters().busy, 0u);
  EXPECT_LE(c.buffered_bytes(), 2 * o.max_document_bytes);
  // Too large for the controller: refused before any allocation.
  const auto big = random_document(10'001, 9);
  Peer e(c, 1);
  e.sequence = 100;
  e.begin(big, 1000, crc32(big));
  EXPECT_EQ(e.result().error, LinkError::kTooLarge);
  // Idle sessions are freed; then a new one fits.
  c.tick(a.now + 2s);
  EXPECT_EQ(c.session_count(), 0u);
  EXPECT_EQ(c.buffered_bytes(), 0u);
  d.now += 2s;
  d.upload(doc, 1000);
  EXPECT_TRUE(d.result().accepted);
  EXPECT_EQ(c.accepted_document(), doc);
}

// Four BEGINs of 40 bytes each declaring 64 MiB, kept alive by one repeated CHUNK each:
// they hold no memory beyond what arrived, expire, and never keep the operator out.
TEST(LinkController, DeclaredUploadsCannotBlockTheOperator) {
  ControllerOptions o;  // the defaults: 4 sessions, 64 MiB per document, uploads idle 1 s
  Controller c(o);
  const std::uint32_t declared = 64u << 20;
  const BeginPayload huge{declared, 1396, (declared + 1395) / 1396, 0x12345678};
  std::vector<Peer> attackers;
  attackers.reserve(4);
  for (int k = 0; k < 4; ++k) {
    attackers.emplace_back(c, 100 + k);
    attackers.back().from = host(10 + k);
  }
  const std::vector<std::uint8_t> filler(1396, 'x');
  for (Peer& p : attackers) {
    const auto begin = p.datagram(MessageType::kBegin, encode(huge));
    EXPECT_EQ(begin.size(), 40u);
    p.feed(begin);
    p.send(MessageType::kChunk, encode(ChunkPayload{0, filler}));
  }
  EXPECT_EQ(c.session_count(), 4u);
  EXPECT_EQ(c.buffered_bytes(), 4u * 1396u);  // what arrived, not 4 × 64 MiB
  // A chunk far past the first missing one (outside any sender's window) is not stored.
  attackers[0].send(MessageType::kChunk, encode(ChunkPayload{kMaxChunksAhead + 1, filler}));
  EXPECT_EQ(c.counters().chunk_ahead, 1u);
  EXPECT_EQ(c.buffered_bytes(), 4u * 1396u);

  // The operator's sender, from its own host, while all four are mid-upload: it gets in.
  Peer op(c, 7);
  op.from = host(1);
  op.now += 100ms;
  const auto doc = random_document(50'000, 4);
  op.upload(doc, 1000);
  EXPECT_TRUE(op.result().accepted) << op.result().message;
  EXPECT_EQ(c.counters().busy, 0u);

  // The same chunk repeated every 0.5 s is no progress: after upload_idle the uploads are
  // discarded although the sessions are heard from.
  for (int round = 1; round <= 4; ++round) {
    for (Peer& p : attackers) {
      p.now += 500ms;
      p.send(MessageType::kChunk, encode(ChunkPayload{0, filler}));
    }
    c.tick(attackers[0].now);
  }
  EXPECT_EQ(c.counters().uploads_expired + c.counters().uploads_evicted, 4u);
  EXPECT_EQ(c.buffered_bytes(), 0u);
}

TEST(LinkController, ANewUploadFromTheSameHostReplacesItsUnfinishedOne) {
  Controller c;
  const auto doc = random_document(20'000, 5);
  Peer killed(c, 1), again(c, 2), other(c, 3);
  killed.from = host(1);
  again.from = parse_endpoint("10.0.0.1:40001");  // a new process on that host
  other.from = host(2);
  killed.begin(doc, 1000, crc32(doc));
  for (std::uint32_t i = 0; i < 5; ++i) killed.chunk(doc, 1000, i);
  other.begin(doc, 1000, crc32(doc));
  other.chunk(doc, 1000, 0);
  again.upload(doc, 1000);
  EXPECT_TRUE(again.result().accepted);
  EXPECT_EQ(c.counters().uploads_replaced, 1u);
  EXPECT_EQ(c.session_count(), 2u);  // again's (judged) and other's, still in progress
  other.chunk(doc, 1000, 1);
  EXPECT_EQ(c.buffered_bytes(), 2000u);
}

TEST(LinkController, StopHoldsFromAnySenderEvenWithEverySessionMidUpload) {
  ControllerOptions o;
  o.max_sessions = 2;
  o.validate = [](std::span<const std::uint8_t>) { return DocumentInfo{10.0, {}}; };
  Controller c(o);
  const auto doc = random_document(5000, 6);
  Peer runner(c, 1), a(c, 2), b(c, 3), stopper(c, 4);
  runner.from = host(1);
  a.from = host(2);
  b.from = host(3);
  stopper.from = host(4);
  runner.upload(doc, 1000);
  runner.send(MessageType::kExecute);
  ASSERT_EQ(c.state(), ControllerState::kExecuting);
  a.begin(doc, 1000, crc32(doc));
  b.begin(doc, 1000, crc32(doc));
  stopper.send(MessageType::kStop);
  EXPECT_EQ(c.state(), ControllerState::kHold);
  EXPECT_EQ(stopper.status().state, ControllerState::kHold);
  EXPECT_EQ(stopper.status().last_error, LinkError::kStopped);
  // A controller without a session to give still obeys STOP.
  ControllerOptions none;
  none.max_sessions = 0;
  Controller locked(none);
  Peer p(locked, 9);
  p.send(MessageType::kStop);
  EXPECT_EQ(locked.state(), ControllerState::kHold);
  EXPECT_EQ(p.status().state, ControllerState::kHold);
}

TEST(LinkController, AcceptedOnlyOnceStored) {
  std::vector<std::vector<std::uint8_t>> stored;
  bool disk_full = true;
  ControllerOptions o;
  o.store = [&](std::span<const std::uint8_t> d) {
    if (disk_full) throw std::runtime_error("/nonexistent/dir/x.json: cannot create");
    stored.emplace_back(d.begin(), d.end());
  };
  Controller c(o);
  const auto doc = random_document(3000, 7);
  Peer p(c, 1);
  p.upload(doc, 1000);
  const ResultPayload refused = p.result();
  EXPECT_FALSE(refused.accepted);
  EXPECT_EQ(refused.error, LinkError::kNotStored);
  EXPECT_EQ(refused.message, "not stored: /nonexistent/dir/x.json: cannot create");
  EXPECT_EQ(c.accepted_count(), 0u);
  EXPECT_TRUE(c.accepted_document().empty());
  EXPECT_EQ(c.state(), ControllerState::kIdle);
  disk_full = false;
  Peer q(c, 2);
  q.upload(doc, 1000);
  EXPECT_TRUE(q.result().accepted);
  ASSERT_EQ(stored.size(), 1u);
  EXPECT_EQ(stored[0], doc);
  EXPECT_EQ(c.state(), ControllerState::kReady);
}

TEST(LinkController, WatchdogHoldsUntilExplicitReArm) {
  ControllerOptions o;
  o.watchdog = 50ms;
  o.validate = [](std::span<const std::uint8_t>) { return DocumentInfo{10.0, {}}; };
  Controller c(o);
  Peer p(c, 21);
  p.send(MessageType::kExecute);
  EXPECT_EQ(p.status().last_error, LinkError::kNoTrajectory);
  p.upload(random_document(400, 10), 100);
  ASSERT_TRUE(p.result().accepted);

  const auto t0 = p.now;
  p.send(MessageType::kExecute);
  EXPECT_EQ(p.status().state, ControllerState::kExecuting);
  // Heartbeats every 40 ms keep it running.
  for (int i = 1; i <= 5; ++i) {
    p.now = t0 + i * 40ms;
    p.send(MessageType::kHeartbeat);
    EXPECT_EQ(p.status().state, ControllerState::kExecuting);
  }
  EXPECT_NEAR(p.status().progress, 0.2 / 10.0, 1e-9);  // 200 ms of a 10 s trajectory
  // Silence: 50 ms is still inside the limit, 51 ms trips it.
  c.tick(t0 + 200ms + 50ms);
  EXPECT_EQ(c.state(), ControllerState::kExecuting);
  c.tick(t0 + 200ms + 51ms);
  EXPECT_EQ(c.state(), ControllerState::kHold);
  EXPECT_EQ(c.last_error(), LinkError::kWatchdog);
  EXPECT_EQ(c.counters().watchdog_trips, 1u);
  // HOLD ignores EXECUTE and heartbeats; only ARM leaves it.
  p.now = t0 + 300ms;
  p.send(MessageType::kHeartbeat);
  p.send(MessageType::kExecute);
  EXPECT_EQ(p.status().state, ControllerState::kHold);
  EXPECT_EQ(p.status().last_error, LinkError::kHold);
  p.send(MessageType::kArm);
  EXPECT_EQ(p.status().state, ControllerState::kReady);
  EXPECT_EQ(p.status().last_error, LinkError::kNone);
  p.send(MessageType::kExecute);
  EXPECT_EQ(p.status().state, ControllerState::kExecuting);
  // STOP holds, like the watchdog: only ARM leaves it.
  p.send(MessageType::kStop);
  EXPECT_EQ(p.status().state, ControllerState::kHold);
  EXPECT_EQ(p.status().last_error, LinkError::kStopped);
  p.send(MessageType::kExecute);
  EXPECT_EQ(p.status().state, ControllerState::kHold);
  p.send(MessageType::kArm);
  EXPECT_EQ(p.status().state, ControllerState::kReady);
}

TEST(LinkController, ExecutionFinishesAtTheDocumentsDuration) {
  ControllerOptions o;
  o.watchdog = 50ms;
  o.validate = [](std::span<const std::uint8_t>) { return DocumentInfo{0.1, {}}; };
  Controller c(o);
  Peer p(c, 22);
  p.upload(random_document(100, 11), 100);
  const auto t0 = p.now;
  p.send(MessageType::kExecute);
  p.now = t0 + 40ms;
  p.send(MessageType::kHeartbeat);
  EXPECT_NEAR(p.status().progress, 0.4, 1e-9);
  p.now = t0 + 80ms;
  p.send(MessageType::kHeartbeat);
  p.now = t0 + 120ms;
  p.send(MessageType::kHeartbeat);
  EXPECT_EQ(p.status().state, ControllerState::kDone);
  EXPECT_EQ(p.status().progress, 1.0);
  EXPECT_EQ(c.counters().runs_done, 1u);
}

// Setpoints every 1/128 s (exact in binary, so the due times are exact): EXECUTE plays them to the subscriber at their
// times, in order, none skipped even when a tick comes late; then DONE.
TEST(LinkController, ExecutePlaysTheSetpointsAtTheirTimesThenDone) {
  std::vector<Setpoint> trajectory(10);
  for (std::uint32_t i = 0; i < 10; ++i) {
    trajectory[i].index = i;
    trajectory[i].t = 0.5 + i / 128.0;  // t_0 need not be 0: the run starts at t_0
    trajectory[i].p_VT = {0.1 * i, 0.0, -1.0};
  }
  ControllerOptions o;
  o.watchdog = 1000ms;
  o.stream_to = loopback(45000);
  o.validate = [&](std::span<const std::uint8_t>) { return DocumentInfo{0.0, trajectory}; };
  Controller c(o);
  Peer p(c, 24);
  const auto doc = random_document(300, 14);
  p.upload(doc, 100);
  ASSERT_TRUE(p.result().accepted);
  EXPECT_EQ(c.trajectory().size(), 10u);
  EXPECT_EQ(c.next_deadline(), Clock::time_point::max());  // not executing

  const auto t0 = p.now;
  p.out.clear();
  p.send(MessageType::kExecute, encode(ExecutePayload{crc32(doc), 7}));
  auto setpoints_out = [&] {
    std::vector<Setpoint> got;
    for (const Outgoing& o2 : p.out) {
      const auto r = parse_datagram(o2.bytes);
      if (!r.datagram || r.datagram->header.type != MessageType::kSetpoint) continue;
      EXPECT_EQ(o2.to, loopback(45000));
      EXPECT_EQ(r.datagram->header.session, 24u);
      got.push_back(*decode_setpoint(r.datagram->payload));
    }
    p.out.clear();
    return got;
  };
  auto got = setpoints_out();  // at EXECUTE: the first is due at once
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].index, 0u);
  EXPECT_EQ(c.next_deadline(), t0 + 7812500ns);  // 1/128 s
  c.tick(t0 + 7ms, p.out);
  EXPECT_TRUE(setpoints_out().empty());
  c.tick(t0 + 25ms, p.out);  // a late tick: 1, 2 and 3 (due 7.8, 15.6, 23.4 ms) go out, in order
  got = setpoints_out();
  ASSERT_EQ(got.size(), 3u);
  for (std::uint32_t i = 0; i < 3; ++i) {
    EXPECT_EQ(got[i].index, i + 1);
    EXPECT_EQ(got[i].p_VT, trajectory[i + 1].p_VT);
  }
  EXPECT_EQ(c.counters().stream_late, 3u);  // 17.2, 9.4 and 1.6 ms late: all over 1 ms
  EXPECT_NEAR(c.progress(), 0.025 / (9 / 128.0), 1e-12);
  // A retransmission of the same EXECUTE (run 7) is answered but does not restart the run.
  p.now = t0 + 32ms;
  p.send(MessageType::kExecute, encode(ExecutePayload{crc32(doc), 7}));
  EXPECT_EQ(p.status().state, ControllerState::kExecuting);
  EXPECT_EQ(setpoints_out().size(), 1u);  // 4, due at 31.25 ms
  c.tick(t0 + 200ms, p.out);  // watchdog 1 s: still alive
  EXPECT_EQ(setpoints_out().size(), 5u);
  EXPECT_EQ(c.state(), ControllerState::kDone);
  EXPECT_EQ(c.progress(), 1.0);
  EXPECT_EQ(c.setpoints_emitted(), 10u);
  // The same run id again after the end: answered, DONE stays DONE.
  p.now = t0 + 300ms;
  p.send(MessageType::kExecute, encode(ExecutePayload{crc32(doc), 7}));
  EXPECT_EQ(p.status().state, ControllerState::kDone);
  EXPECT_EQ(c.counters().runs_started, 1u);
  // Another document's CRC is refused; a new run id runs it again.
  p.send(MessageType::kExecute, encode(ExecutePayload{crc32(doc) ^ 1u, 8}));
  EXPECT_EQ(p.status().state, ControllerState::kDone);
  EXPECT_EQ(p.status().last_error, LinkError::kWrongTrajectory);
  EXPECT_NE(p.status().message.find("EXECUTE names crc32"), std::string::npos);
  p.send(MessageType::kExecute, encode(ExecutePayload{crc32(doc), 8}));
  EXPECT_EQ(p.status().state, ControllerState::kExecuting);
  EXPECT_EQ(c.counters().runs_started, 2u);
}

TEST(LinkController, ValidationRefusalIsTheLastErrorInTheStatus) {
  ControllerOptions o;
  o.validate = [](std::span<const std::uint8_t>) -> DocumentInfo {
    throw std::runtime_error("received document: sample 3 (t = 0.030 s): joint 'elbow' position 3 rad outside");
  };
  Controller c(o);
  Peer p(c, 25);
  p.upload(random_document(200, 15), 100);
  EXPECT_FALSE(p.result().accepted);
  p.send(MessageType::kHeartbeat);
  EXPECT_EQ(p.status().state, ControllerState::kIdle);
  EXPECT_EQ(p.status().last_error, LinkError::kInvalidDocument);
  EXPECT_EQ(p.status().message, c.last_error_message());
  EXPECT_NE(p.status().message.find("joint 'elbow' position 3 rad outside"), std::string::npos);
}

TEST(LinkController, SetpointStreamCountsGapsAndFeedsTheWatchdog) {
  ControllerOptions o;
  o.watchdog = 50ms;
  o.validate = [](std::span<const std::uint8_t>) { return DocumentInfo{10.0, {}}; };
  Controller c(o);
  Peer p(c, 23);
  p.upload(random_document(100, 13), 100);
  const auto t0 = p.now;
  p.send(MessageType::kExecute);
  // 1 kHz setpoints for 200 ms, with indices 50..59 lost and one sent twice out of order.
  for (std::uint32_t k = 0; k < 200; ++k) {
    p.now = t0 + std::chrono::milliseconds(k + 1);
    if (k >= 50 && k < 60) continue;
    Setpoint sp;
    sp.index = k;
    sp.t = k * 1e-3;
    p.send(MessageType::kSetpoint, encode(sp));
  }
  Setpoint old;
  old.index = 10;
  p.send(MessageType::kSetpoint, encode(old));
  EXPECT_EQ(c.counters().setpoints, 190u);
  EXPECT_EQ(c.counters().setpoints_missed, 10u);
  EXPECT_EQ(c.counters().setpoints_late, 1u);
  EXPECT_EQ(c.last_setpoint()->index, 199u);
  c.tick(t0 + 240ms);  // no HEARTBEAT at all, but the stream was alive until 200 ms
  EXPECT_EQ(c.state(), ControllerState::kExecuting);
  c.tick(t0 + 260ms);
  EXPECT_EQ(c.state(), ControllerState::kHold);
}

// Stateful fuzz: uploads from many sessions whose datagrams are swapped, duplicated,
// dropped and mutated with the CRC recomputed (so the mutation reaches the protocol logic,
// past the CRC), interleaved with commands and idle time. Whatever happens, sessions and
// memory stay within their bounds and an accepted document is exactly the one sent.
TEST(LinkController, FuzzedValidDatagramsNeverBreakTheBoundsOrAcceptAForgery) {
  std::mt19937 rng(4242);
  const auto doc = random_document(3000, 12);
  const std::uint32_t crc = crc32(doc);
  ControllerOptions o;
  o.max_sessions = 3;
  o.max_document_bytes = 4000;
  Controller c(o);
  std::vector<Outgoing> out;
  auto now = Clock::time_point{} + 1h;
  auto mutate = [&](std::vector<std::uint8_t> d) {
    const std::size_t at = 5 + rng() % (d.size() - 5);  // past magic and version
    if (at < 20 || at >= 24) d[at] = static_cast<std::uint8_t>(rng());
    std::vector<std::uint8_t> payload(d.begin() + 24, d.end());
    if (!is_known_type(d[5])) return d;  // dropped as a bad type
    return encode_datagram({static_cast<MessageType>(d[5]), get_u32(d, 8), get_u32(d, 12)}, payload);
  };
  constexpr int kEpisodes = 2000;  // ~20k datagrams, ~1.5 s under ASan
  for (int e = 0; e < kEpisodes; ++e) {
    Peer p(c, static_cast<std::uint32_t>(1 + rng() % 64));  // ids recur: old sessions get stale traffic
    p.sequence = rng() % 1000;
    std::vector<std::vector<std::uint8_t>> stream;
    stream.push_back(p.datagram(MessageType::kBegin, encode(BeginPayload{3000, 500, 6, crc})));
    for (std::uint32_t i = 0; i < 6; ++i)
      stream.push_back(p.datagram(MessageType::kChunk, encode(ChunkPayload{i, std::span(doc).subspan(i * 500, 500)})));
    stream.push_back(p.datagram(MessageType::kEnd, encode(EndPayload{crc})));
    const MessageType commands[] = {MessageType::kExecute, MessageType::kHeartbeat, MessageType::kStop,
                                    MessageType::kArm};
    stream.push_back(p.datagram(commands[rng() % 4], {}));
    for (std::size_t i = 0; i + 1 < stream.size(); ++i)
      if (rng() % 10 == 0) std::swap(stream[i], stream[i + 1]);
    for (const auto& d : stream) {
      const int copies = rng() % 20 == 0 ? 0 : (rng() % 10 == 0 ? 2 : 1);
      for (int k = 0; k < copies; ++k) {
        c.handle(rng() % 8 == 0 ? mutate(d) : d, loopback(static_cast<std::uint16_t>(40000 + rng() % 3)), now, out);
        now += std::chrono::microseconds(rng() % 3000);
      }
    }
    c.flush(out);
    c.tick(now);
    out.clear();
    ASSERT_LE(c.session_count(), o.max_sessions);
    ASSERT_LE(c.buffered_bytes(), o.max_sessions * o.max_document_bytes);
    if (!c.accepted_document().empty()) {
      ASSERT_EQ(c.accepted_document(), doc);
    }
  }
  EXPECT_GT(c.counters().dropped(), 0u);
  EXPECT_GT(c.accepted_count(), 0u);  // the forgery check above was exercised
  EXPECT_GT(c.counters().uploads_rejected, 0u);
}

}  // namespace
}  // namespace aimpath::link
