// The link protocol's datagram: one fixed 24-byte little-endian header and a typed payload.
// Byte layouts, message types and the state machine: docs/protocol.md. Every field is
// encoded and decoded byte by byte (no memcpy of structs), so the layout is independent of
// the compiler's padding and the host's byte order.
//
//   offset size field
//        0    4 magic          0x504D4941 ("AIMP" in byte order)
//        4    1 version        kVersion
//        5    1 type           MessageType
//        6    2 flags          kFlagJointState, else 0
//        8    4 session id     chosen by the sender, != 0
//       12    4 sequence       per sender and session, +1 per datagram
//       16    4 payload length bytes after the header, <= kMaxPayload
//       20    4 crc32          CRC-32 of bytes 0..19 followed by the payload
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace aimpath::link {

inline constexpr std::uint32_t kMagic = 0x504D4941u;  // bytes 'A' 'I' 'M' 'P'
inline constexpr std::uint8_t kVersion = 1;
inline constexpr std::size_t kHeaderBytes = 24;
/// Largest payload: keeps every datagram under a 1500-byte Ethernet MTU with IPv4/UDP.
inline constexpr std::size_t kMaxPayload = 1400;
inline constexpr std::size_t kMaxDatagram = kHeaderBytes + kMaxPayload;

enum class MessageType : std::uint8_t {
  kBegin = 1,      // sender -> controller: start an upload (BeginPayload)
  kChunk = 2,      // sender -> controller: one chunk of the document (ChunkPayload)
  kAck = 3,        // controller -> sender: chunks received (AckPayload)
  kEnd = 4,        // sender -> controller: all chunks acknowledged, verify (EndPayload)
  kResult = 5,     // controller -> sender: upload accepted or rejected (ResultPayload)
  kExecute = 6,    // sender -> controller: start the accepted trajectory (none, or ExecutePayload)
  kStop = 7,       // sender -> controller: stop now, to HOLD (no payload)
  kArm = 8,        // sender -> controller: re-arm after HOLD (no payload)
  kHeartbeat = 9,  // sender -> controller: the link is alive (no payload)
  kStatus = 10,    // controller -> sender: state, progress, last error (StatusPayload)
  kSetpoint = 16,  // either way: one setpoint of the stream (link/setpoint.hpp)
};

/// True for the values listed in MessageType.
bool is_known_type(std::uint8_t type);

/// Header flag. On a sender's datagram: "answer with STATUS carrying the arm's joint
/// state" (a controller that does not know the flag ignores it, as every receiver ignores
/// unknown flags); on a STATUS: its payload carries a JointState after the 20 fixed bytes.
/// A STATUS without it is laid out as before, so senders that never ask are unaffected.
inline constexpr std::uint16_t kFlagJointState = 0x0001;

struct Header {
  MessageType type = MessageType::kHeartbeat;
  std::uint32_t session = 0;
  std::uint32_t sequence = 0;
  std::uint16_t flags = 0;  // kFlagJointState or 0; unknown bits are ignored
};

/// Why a datagram was rejected by parse_datagram.
enum class ParseError : std::uint8_t {
  kTooShort,       // fewer than kHeaderBytes
  kBadMagic,
  kBadVersion,
  kBadType,        // not a MessageType
  kBadLength,      // payload length field != bytes present, or > kMaxPayload
  kBadCrc,
  kBadPayload,     // the payload's size or content does not fit its type
};
const char* to_string(ParseError error);

/// A datagram that passed every header check; payload points into the parsed buffer.
struct Datagram {
  Header header;
  std::span<const std::uint8_t> payload;
};

/// Header + payload as one datagram, CRC filled in. Precondition: payload.size() <= kMaxPayload
/// (throws std::length_error otherwise; a programming error, not input).
std::vector<std::uint8_t> encode_datagram(const Header& header, std::span<const std::uint8_t> payload);

/// Checks magic, version, type, length and CRC, in that order. Never reads outside bytes.
/// Returns the error on failure (an expected outcome on a lossy link, not an exception).
struct ParseResult {
  std::optional<Datagram> datagram;
  ParseError error = ParseError::kTooShort;
};
ParseResult parse_datagram(std::span<const std::uint8_t> bytes);

// ---- Payloads (all little endian; sizes in docs/protocol.md) --------------------------

/// kBegin, 16 bytes.
struct BeginPayload {
  std::uint32_t total_bytes = 0;   // document size, >= 1
  std::uint32_t chunk_bytes = 0;   // every chunk but the last has exactly this many, 1..kMaxPayload-4
  std::uint32_t chunk_count = 0;   // ceil(total_bytes / chunk_bytes)
  std::uint32_t document_crc = 0;  // crc32 of the whole document
};
/// kChunk: 4-byte index then the data (1..kMaxPayload-4 bytes).
struct ChunkPayload {
  std::uint32_t index = 0;
  std::span<const std::uint8_t> data;
};
/// kAck, 16 bytes: chunks [0, contiguous) are all held; bit i of later says chunk
/// contiguous + 1 + i is held as well (selective acknowledgement of the next 64).
struct AckPayload {
  std::uint32_t contiguous = 0;
  std::uint32_t received = 0;  // chunks held in total
  std::uint64_t later = 0;
};
/// kEnd, 4 bytes.
struct EndPayload {
  std::uint32_t document_crc = 0;
};
/// kExecute: no payload (start whatever was accepted), or 8 bytes naming what to start:
/// the accepted document's CRC-32 (refused with kWrongTrajectory if it differs) and a
/// run id != 0 chosen by the sender: an EXECUTE repeating the session's last run id is
/// answered but does not start again (a retransmission after the run ended).
struct ExecutePayload {
  std::uint32_t document_crc = 0;
  std::uint32_t run = 0;
};

/// Controller errors, as sent in ResultPayload and StatusPayload.
enum class LinkError : std::uint8_t {
  kNone = 0,
  kBusy = 1,              // executing (STOP first), or no session free
  kTooLarge = 2,          // document larger than the controller accepts
  kBadBegin = 3,          // inconsistent BEGIN fields
  kChecksumMismatch = 4,  // the reassembled document's CRC differs from BEGIN's
  kInvalidDocument = 5,   // the document failed validation
  kIncomplete = 6,        // END before every chunk arrived
  kNoTrajectory = 7,      // EXECUTE with nothing accepted
  kHold = 8,              // EXECUTE while in HOLD (ARM first)
  kWatchdog = 9,          // heartbeats stopped while executing
  kUnknownSession = 10,   // a message for a session the controller does not hold
  kStopped = 11,          // STOP received (HOLD until ARM)
  kWrongTrajectory = 12,  // EXECUTE named a document other than the accepted one
  kNotStored = 13,        // valid, but the controller could not store it (not accepted)
};
inline constexpr LinkError kLastLinkError = LinkError::kNotStored;
const char* to_string(LinkError error);

/// kResult: 12 bytes then a UTF-8 message of up to kMaxResultMessage bytes.
inline constexpr std::size_t kMaxResultMessage = 256;
struct ResultPayload {
  bool accepted = false;
  LinkError error = LinkError::kNone;
  std::uint32_t document_crc = 0;  // of the reassembled document
  std::uint32_t total_bytes = 0;
  std::string message;
};

/// Controller states (docs/protocol.md, state machine).
/// DONE: the accepted trajectory ran to its end (it stays accepted; EXECUTE runs it again).
enum class ControllerState : std::uint8_t { kIdle = 0, kReady = 1, kExecuting = 2, kHold = 3, kDone = 4 };
const char* to_string(ControllerState state);

/// The arm's joints as the controller measures them (its encoders), in the order of its
/// arm model; slots >= joint_count are 0. 132 bytes: u16 joint_count (1..8), u16 0,
/// f64 q[8] (rad or m), f64 qd[8] (rad/s or m/s).
struct JointState {
  std::uint16_t joint_count = 0;
  std::array<double, 8> q{}, qd{};
};
inline constexpr std::size_t kJointStateBytes = 132;

/// kStatus: 20 bytes, then (only when the header has kFlagJointState) a JointState, then
/// the last error's reason, UTF-8, up to kMaxResultMessage bytes (a rejected upload's
/// validation message, "no heartbeat for 50 ms", …).
struct StatusPayload {
  ControllerState state = ControllerState::kIdle;
  LinkError last_error = LinkError::kNone;
  std::uint32_t document_crc = 0;  // of the accepted trajectory, 0 if none
  std::uint32_t dropped = 0;       // datagrams dropped so far (all reasons)
  double progress = 0.0;           // 0..1 of the accepted trajectory's duration
  std::optional<JointState> joints;  // when the STATUS carries them (kFlagJointState)
  std::string message;             // empty when last_error is kNone
};

std::vector<std::uint8_t> encode(const BeginPayload& p);
std::vector<std::uint8_t> encode(const ChunkPayload& p);
std::vector<std::uint8_t> encode(const AckPayload& p);
std::vector<std::uint8_t> encode(const EndPayload& p);
std::vector<std::uint8_t> encode(const ExecutePayload& p);
std::vector<std::uint8_t> encode(const ResultPayload& p);  // message truncated to kMaxResultMessage
/// Message truncated to kMaxResultMessage; with joints set the JointState goes after the 20
/// fixed bytes and the datagram's header must carry kFlagJointState.
std::vector<std::uint8_t> encode(const StatusPayload& p);

/// Decoders: std::nullopt when the size or a field's value does not fit the type.
std::optional<BeginPayload> decode_begin(std::span<const std::uint8_t> payload);
std::optional<ChunkPayload> decode_chunk(std::span<const std::uint8_t> payload);
std::optional<AckPayload> decode_ack(std::span<const std::uint8_t> payload);
std::optional<EndPayload> decode_end(std::span<const std::uint8_t> payload);
/// Also nullopt for an empty payload (the no-payload EXECUTE is handled by its caller).
std::optional<ExecutePayload> decode_execute(std::span<const std::uint8_t> payload);
std::optional<ResultPayload> decode_result(std::span<const std::uint8_t> payload);
/// flags: the datagram header's; with kFlagJointState the JointState is read (nullopt when
/// it is missing, its joint_count is not 1..8, or a value is not finite).
std::optional<StatusPayload> decode_status(std::span<const std::uint8_t> payload, std::uint16_t flags = 0);

// ---- Little-endian primitives (used by setpoint.cpp too) ------------------------------
void put_u16(std::vector<std::uint8_t>& out, std::uint16_t v);
void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v);
void put_u64(std::vector<std::uint8_t>& out, std::uint64_t v);
void put_f64(std::vector<std::uint8_t>& out, double v);  // IEEE 754 binary64
std::uint16_t get_u16(std::span<const std::uint8_t> in, std::size_t at);  // pre: at + 2 <= size
std::uint32_t get_u32(std::span<const std::uint8_t> in, std::size_t at);  // pre: at + 4 <= size
std::uint64_t get_u64(std::span<const std::uint8_t> in, std::size_t at);  // pre: at + 8 <= size
double get_f64(std::span<const std::uint8_t> in, std::size_t at);         // pre: at + 8 <= size

}  // namespace aimpath::link
