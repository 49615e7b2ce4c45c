// The datagram format: CRC-32 against its published check value, encode/decode round trips
// with the byte offsets of docs/protocol.md, every kind of corruption, and a seeded
// mutation fuzz loop of the parser and decoders (run under ASan+UBSan in CI).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "aimpath/link/crc32.hpp"
#include "aimpath/link/replay_window.hpp"
#include "aimpath/link/setpoint.hpp"
#include "aimpath/link/wire.hpp"

namespace aimpath::link {
namespace {

std::vector<std::uint8_t> bytes_of(std::string_view s) { return {s.begin(), s.end()}; }

TEST(LinkCrc32, MatchesTheStandardCheckValueAndChains) {
  // "123456789" -> 0xCBF43926 is CRC-32/ISO-HDLC's check value (zlib's crc32 gives it too).
  const auto digits = bytes_of("123456789");
  EXPECT_EQ(crc32(digits), 0xCBF43926u);
  EXPECT_EQ(crc32({}), 0u);
  const auto a = std::span(digits).first(4), b = std::span(digits).subspan(4);
  EXPECT_EQ(crc32(b, crc32(a)), crc32(digits));
}

TEST(LinkCrc32, SlicingBy8EqualsTheBytewiseDefinition) {
  // The reference: the bit-by-bit definition (reflected 0xEDB88320), on every length 0..70
  // and at every start offset 0..7 (the 8-byte steps and their tails, any alignment).
  auto reference = [](std::span<const std::uint8_t> b) {
    std::uint32_t c = 0xFFFFFFFFu;
    for (std::uint8_t x : b) {
      c ^= x;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
    }
    return ~c;
  };
  std::mt19937 rng(77);
  std::vector<std::uint8_t> data(80);
  for (auto& b : data) b = static_cast<std::uint8_t>(rng());
  for (std::size_t offset = 0; offset < 8; ++offset)
    for (std::size_t n = 0; offset + n <= 78; ++n) {
      const auto part = std::span(data).subspan(offset, n);
      ASSERT_EQ(crc32(part), reference(part)) << offset << " " << n;
    }
}

TEST(LinkWire, HeaderHasTheDocumentedLittleEndianLayout) {
  const std::vector<std::uint8_t> payload = {0xAA, 0xBB, 0xCC};
  const auto d = encode_datagram({MessageType::kChunk, 0x11223344u, 0x55667788u}, payload);
  ASSERT_EQ(d.size(), kHeaderBytes + 3);
  const std::vector<std::uint8_t> head(d.begin(), d.begin() + 20);
  const std::vector<std::uint8_t> expected = {'A', 'I', 'M', 'P', 1, 2, 0, 0, 0x44, 0x33, 0x22, 0x11,
                                              0x88, 0x77, 0x66, 0x55, 3, 0, 0, 0};
  EXPECT_EQ(head, expected);
  // CRC over bytes 0..19 then the payload, stored little endian at 20.
  std::vector<std::uint8_t> covered = head;
  covered.insert(covered.end(), payload.begin(), payload.end());
  const std::uint32_t crc = crc32(covered);
  EXPECT_EQ(d[20] | d[21] << 8 | d[22] << 16 | std::uint32_t{d[23]} << 24, crc);
}

TEST(LinkWire, RoundTripOfEveryPayload) {
  const std::vector<std::uint8_t> data = {1, 2, 3, 4, 5};
  const auto d = encode_datagram({MessageType::kChunk, 7, 9}, encode(ChunkPayload{42, data}));
  const auto parsed = parse_datagram(d);
  ASSERT_TRUE(parsed.datagram);
  EXPECT_EQ(parsed.datagram->header.type, MessageType::kChunk);
  EXPECT_EQ(parsed.datagram->header.session, 7u);
  EXPECT_EQ(parsed.datagram->header.sequence, 9u);
  const auto chunk = decode_chunk(parsed.datagram->payload);
  ASSERT_TRUE(chunk);
  EXPECT_EQ(chunk->index, 42u);
  EXPECT_EQ(std::vector<std::uint8_t>(chunk->data.begin(), chunk->data.end()), data);

  const BeginPayload begin{2500, 1000, 3, 0xDEADBEEFu};
  const auto b = decode_begin(encode(begin));
  ASSERT_TRUE(b);
  EXPECT_EQ(b->total_bytes, 2500u);
  EXPECT_EQ(b->chunk_count, 3u);
  EXPECT_EQ(b->document_crc, 0xDEADBEEFu);

  const AckPayload ack{10, 13, 0x8000000000000005ull};
  const auto a = decode_ack(encode(ack));
  ASSERT_TRUE(a);
  EXPECT_EQ(a->contiguous, 10u);
  EXPECT_EQ(a->received, 13u);
  EXPECT_EQ(a->later, 0x8000000000000005ull);

  EXPECT_EQ(decode_end(encode(EndPayload{0x01020304u}))->document_crc, 0x01020304u);

  ResultPayload result;
  result.accepted = false;
  result.error = LinkError::kInvalidDocument;
  result.document_crc = 5;
  result.total_bytes = 6;
  result.message = "samples[3].t: not increasing";
  const auto r = decode_result(encode(result));
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->accepted);
  EXPECT_EQ(r->error, LinkError::kInvalidDocument);
  EXPECT_EQ(r->message, result.message);

  StatusPayload status;
  status.state = ControllerState::kHold;
  status.last_error = LinkError::kWatchdog;
  status.document_crc = 77;
  status.dropped = 3;
  status.progress = 0.25;
  const auto s = decode_status(encode(status));
  ASSERT_TRUE(s);
  EXPECT_EQ(s->state, ControllerState::kHold);
  EXPECT_EQ(s->last_error, LinkError::kWatchdog);
  EXPECT_EQ(s->dropped, 3u);
  EXPECT_EQ(s->progress, 0.25);
  EXPECT_EQ(s->message, "");
  status.state = ControllerState::kDone;
  status.message = "watchdog: no HEARTBEAT or SETPOINT for more than 50 ms while executing";
  const auto encoded = encode(status);
  EXPECT_EQ(encoded.size(), 20 + status.message.size());  // the reason follows the 20 fixed bytes
  EXPECT_EQ(decode_status(encoded)->message, status.message);
  EXPECT_EQ(decode_status(encoded)->state, ControllerState::kDone);

  const auto x = encode(ExecutePayload{0xA1B2C3D4u, 9});
  const std::vector<std::uint8_t> x_bytes = {0xD4, 0xC3, 0xB2, 0xA1, 9, 0, 0, 0};
  EXPECT_EQ(x, x_bytes);
  EXPECT_EQ(decode_execute(x)->document_crc, 0xA1B2C3D4u);
  EXPECT_EQ(decode_execute(x)->run, 9u);
}

// The joint state rides in a STATUS only when the header says so: the flag is at bytes
// 6..7, the 132-byte block after the 20 fixed bytes and before the reason; a STATUS
// without the flag is byte for byte what it was, so senders that never ask read it as
// before.
TEST(LinkWire, StatusCarriesTheJointStateOnlyWhenFlagged) {
  StatusPayload status;
  status.state = ControllerState::kExecuting;
  status.progress = 0.5;
  status.message = "reason";
  const auto plain = encode(status);
  ASSERT_EQ(plain.size(), 20u + 6u);
  JointState j;
  j.joint_count = 5;
  for (int i = 0; i < 5; ++i) {
    j.q[i] = 0.1 * (i + 1) - 0.25;
    j.qd[i] = -0.01 * i;
  }
  status.joints = j;
  const auto flagged = encode(status);
  ASSERT_EQ(flagged.size(), 20u + kJointStateBytes + 6u);
  EXPECT_TRUE(std::equal(plain.begin(), plain.begin() + 20, flagged.begin()));  // the fixed part unchanged
  EXPECT_EQ(get_u16(flagged, 20), 5u);
  EXPECT_EQ(get_f64(flagged, 24 + 8 * 2), j.q[2]);
  EXPECT_EQ(get_f64(flagged, 24 + 64 + 8 * 4), j.qd[4]);
  const auto d = encode_datagram({MessageType::kStatus, 7, 1, kFlagJointState}, flagged);
  EXPECT_EQ(d[6] | d[7] << 8, kFlagJointState);
  const auto parsed = parse_datagram(d);
  ASSERT_TRUE(parsed.datagram);
  EXPECT_EQ(parsed.datagram->header.flags, kFlagJointState);
  const auto back = decode_status(parsed.datagram->payload, parsed.datagram->header.flags);
  ASSERT_TRUE(back && back->joints);
  EXPECT_EQ(back->joints->joint_count, 5u);
  EXPECT_EQ(back->joints->q, j.q);
  EXPECT_EQ(back->joints->qd, j.qd);
  EXPECT_EQ(back->message, "reason");
  const auto old = decode_status(plain);
  ASSERT_TRUE(old);
  EXPECT_FALSE(old->joints);
  EXPECT_EQ(old->message, "reason");
  // Flagged but too short for the block, a joint count of 0 or 9, a value not finite.
  EXPECT_FALSE(decode_status(plain, kFlagJointState));
  for (std::uint16_t count : {0, 9}) {
    auto bad = flagged;
    bad[20] = static_cast<std::uint8_t>(count);
    EXPECT_FALSE(decode_status(bad, kFlagJointState)) << count;
  }
  status.joints->q[1] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(decode_status(encode(status), kFlagJointState));
}

TEST(LinkWire, InconsistentPayloadsAreRefused) {
  EXPECT_FALSE(decode_begin(encode(BeginPayload{2500, 1000, 2, 0})));  // ceil(2500/1000) = 3
  EXPECT_FALSE(decode_begin(encode(BeginPayload{0, 1000, 0, 0})));
  EXPECT_FALSE(decode_begin(encode(BeginPayload{10, 0, 0, 0})));
  EXPECT_FALSE(decode_begin(encode(BeginPayload{5000, kMaxPayload, 4, 0})));  // chunk > datagram
  EXPECT_FALSE(decode_chunk(std::vector<std::uint8_t>{1, 0, 0, 0}));          // no data
  EXPECT_FALSE(decode_ack(std::vector<std::uint8_t>(15)));
  StatusPayload status;
  status.progress = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(decode_status(encode(status)));
  auto bad_state = encode(StatusPayload{});
  bad_state[0] = 9;
  EXPECT_FALSE(decode_status(bad_state));
  EXPECT_FALSE(decode_status(std::vector<std::uint8_t>(20 + kMaxResultMessage + 1)));  // reason too long
  EXPECT_FALSE(decode_execute(encode(ExecutePayload{1, 0})));  // run 0 is reserved
  EXPECT_FALSE(decode_execute(std::vector<std::uint8_t>(7)));
  EXPECT_FALSE(decode_execute({}));
}

TEST(LinkWire, EveryCorruptionKindIsRejected) {
  const std::vector<std::uint8_t> payload(100, 0x5A);
  const auto good = encode_datagram({MessageType::kChunk, 1, 1}, payload);
  ASSERT_TRUE(parse_datagram(good).datagram);
  auto expect = [](std::vector<std::uint8_t> d, ParseError e) {
    const auto r = parse_datagram(d);
    EXPECT_FALSE(r.datagram);
    EXPECT_EQ(r.error, e) << to_string(e);
  };
  expect(std::vector<std::uint8_t>(good.begin(), good.begin() + 23), ParseError::kTooShort);
  expect({}, ParseError::kTooShort);
  auto magic = good; magic[0] ^= 1; expect(magic, ParseError::kBadMagic);
  auto version = good; version[4] = 2; expect(version, ParseError::kBadVersion);
  auto type = good; type[5] = 200; expect(type, ParseError::kBadType);
  auto truncated = good; truncated.pop_back(); expect(truncated, ParseError::kBadLength);
  auto extended = good; extended.push_back(0); expect(extended, ParseError::kBadLength);
  auto huge = good; huge[18] = 0xFF; expect(huge, ParseError::kBadLength);  // length field 16 MiB
  auto payload_bit = good; payload_bit[60] ^= 0x10; expect(payload_bit, ParseError::kBadCrc);
  auto seq_bit = good; seq_bit[12] ^= 0x01; expect(seq_bit, ParseError::kBadCrc);
  auto crc_bit = good; crc_bit[21] ^= 0x80; expect(crc_bit, ParseError::kBadCrc);
  std::vector<std::uint8_t> oversize(kMaxPayload + 1, 0);
  EXPECT_THROW(encode_datagram({MessageType::kChunk, 1, 1}, oversize), std::length_error);
}

// Seeded mutation fuzzing: bit flips, byte overwrites, truncation, extension and splices of
// valid datagrams of every type. The parser and every decoder must neither crash nor read
// out of bounds (ASan), and a mutated datagram that still parses must have a valid CRC.
TEST(LinkWire, SeededMutationFuzzOfParserAndDecoders) {
  std::mt19937 rng(20261215);
  std::vector<std::vector<std::uint8_t>> seeds;
  seeds.push_back(encode_datagram({MessageType::kBegin, 3, 1}, encode(BeginPayload{3000, 1396, 3, 9})));
  const std::vector<std::uint8_t> data(300, 7);
  seeds.push_back(encode_datagram({MessageType::kChunk, 3, 2}, encode(ChunkPayload{1, data})));
  seeds.push_back(encode_datagram({MessageType::kAck, 3, 3}, encode(AckPayload{1, 2, 5})));
  seeds.push_back(encode_datagram({MessageType::kEnd, 3, 4}, encode(EndPayload{9})));
  ResultPayload result;
  result.message = "ok";
  seeds.push_back(encode_datagram({MessageType::kResult, 3, 5}, encode(result)));
  seeds.push_back(encode_datagram({MessageType::kStatus, 3, 6}, encode(StatusPayload{})));
  StatusPayload with_joints;
  with_joints.joints = JointState{5, {0.1, -0.2, 0.3}, {0.01}};
  seeds.push_back(encode_datagram({MessageType::kStatus, 3, 9, kFlagJointState}, encode(with_joints)));
  seeds.push_back(encode_datagram({MessageType::kSetpoint, 3, 7}, encode(Setpoint{})));
  seeds.push_back(encode_datagram({MessageType::kHeartbeat, 3, 8}, {}));

  constexpr int kMutations = 200'000;  // ~1 s under ASan
  int parsed_ok = 0;
  for (int i = 0; i < kMutations; ++i) {
    auto d = seeds[rng() % seeds.size()];
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      switch (rng() % 5) {
        case 0: if (!d.empty()) d[rng() % d.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8)); break;
        case 1: if (!d.empty()) d[rng() % d.size()] = static_cast<std::uint8_t>(rng()); break;
        case 2: d.resize(rng() % (d.size() + 1)); break;
        case 3: d.resize(d.size() + rng() % 64, static_cast<std::uint8_t>(rng())); break;
        case 4: {
          const auto& other = seeds[rng() % seeds.size()];
          const std::size_t at = rng() % (d.size() + 1);
          d.resize(at);
          d.insert(d.end(), other.begin() + static_cast<std::ptrdiff_t>(rng() % other.size()), other.end());
          break;
        }
      }
    }
    const auto r = parse_datagram(d);
    if (!r.datagram) continue;
    ++parsed_ok;
    const auto p = r.datagram->payload;
    ASSERT_EQ(p.size() + kHeaderBytes, d.size());
    (void)decode_begin(p);
    (void)decode_chunk(p);
    (void)decode_ack(p);
    (void)decode_end(p);
    (void)decode_result(p);
    (void)decode_status(p);
    (void)decode_status(p, r.datagram->header.flags);
    (void)decode_execute(p);
    (void)decode_setpoint(p);
  }
  // Survivors are unmutated or edits that restored the bytes (e.g. a truncate+splice of
  // the same datagram); a random mutation passing CRC-32 has odds 2^-32.
  EXPECT_LT(parsed_ok, kMutations / 2);
}

TEST(LinkSetpoint, FixedLayoutRoundTripAndOffsets) {
  Setpoint s;
  s.index = 12;
  s.joint_count = 5;
  s.t = 0.125;
  s.p_VT = {1.0, -2.0, 3.5};
  s.a_V = {0.0, 0.0, -1.0};
  s.n_V = {1.0, 0.0, 0.0};
  s.q = {0.1, 0.2, 0.3, 0.4, 0.5, 9.0, 9.0, 9.0};
  const auto bytes = encode(s);
  ASSERT_EQ(bytes.size(), kSetpointPayloadBytes);
  EXPECT_EQ(get_u32(bytes, 0), 12u);
  EXPECT_EQ(get_u16(bytes, 4), 5u);
  EXPECT_EQ(get_f64(bytes, 8), 0.125);
  EXPECT_EQ(get_f64(bytes, 16 + 8 * 2), 3.5);   // p.z
  EXPECT_EQ(get_f64(bytes, 40 + 8 * 2), -1.0);  // a.z
  EXPECT_EQ(get_f64(bytes, 64), 1.0);           // n.x
  EXPECT_EQ(get_f64(bytes, 88 + 8 * 4), 0.5);   // q[4]
  EXPECT_EQ(get_f64(bytes, 88 + 8 * 5), 0.0);   // unused slot written as 0
  const auto back = decode_setpoint(bytes);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->p_VT, s.p_VT);
  EXPECT_EQ(back->q[4], 0.5);
  EXPECT_EQ(back->q[5], 0.0);
  EXPECT_EQ(encode_datagram({MessageType::kSetpoint, 1, 1}, bytes).size(), 176u);

  auto nan = s;
  nan.p_VT[1] = std::nan("");
  EXPECT_FALSE(decode_setpoint(encode(nan)));
  auto too_many = bytes;
  too_many[4] = 9;
  EXPECT_FALSE(decode_setpoint(too_many));
  EXPECT_FALSE(decode_setpoint(std::span(bytes).first(151)));
  s.joint_count = 9;
  EXPECT_THROW(encode(s), std::invalid_argument);
}

TEST(LinkReplayWindow, DuplicatesAndStaleAreRefusedReorderWithinWindowAccepted) {
  ReplayWindow w;
  using V = ReplayWindow::Verdict;
  EXPECT_EQ(w.accept(100), V::kNew);
  EXPECT_EQ(w.accept(100), V::kDuplicate);
  EXPECT_EQ(w.accept(103), V::kNew);
  EXPECT_EQ(w.accept(101), V::kNew);  // reordered, inside the window
  EXPECT_EQ(w.accept(101), V::kDuplicate);
  EXPECT_EQ(w.accept(102), V::kNew);
  EXPECT_EQ(w.accept(200), V::kNew);
  EXPECT_EQ(w.accept(137), V::kNew);    // 63 below the highest
  EXPECT_EQ(w.accept(136), V::kStale);  // 64 below
  EXPECT_EQ(w.accept(103), V::kStale);
  EXPECT_EQ(w.accept(1000), V::kNew);   // a jump clears the window
  EXPECT_EQ(w.accept(999), V::kNew);
  EXPECT_EQ(w.accept(200), V::kStale);
}

}  // namespace
}  // namespace aimpath::link
