// The setpoint stream's fixed layout (message type kSetpoint): one tool setpoint and the
// arm's joint positions per datagram, a constant 176 bytes (24 header + 152 payload), so a
// MATLAB/Simulink "UDP Receive" block with a fixed message size can decode it with
// byte-unpack. Payload layout (little endian; offsets from the start of the payload, add
// 24 for the datagram):
//   0 u32 index   4 u16 joint_count (0..kMaxSetpointJoints)   6 u16 reserved (0)
//   8 f64 t [s]   16 f64 p[3] [m, vehicle frame]   40 f64 a[3]   64 f64 n[3]
//  88 f64 q[8] [rad or m]; slots >= joint_count are 0.
// Tool frame a (approach) and n (travel) as in design.md; o = a x n is not sent.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace aimpath::link {

inline constexpr std::size_t kMaxSetpointJoints = 8;
inline constexpr std::size_t kSetpointPayloadBytes = 152;

struct Setpoint {
  std::uint32_t index = 0;
  std::uint16_t joint_count = 0;
  double t = 0.0;
  std::array<double, 3> p_VT{};
  std::array<double, 3> a_V{};
  std::array<double, 3> n_V{};
  std::array<double, kMaxSetpointJoints> q{};
};

/// The 152-byte payload. Slots of q at and beyond joint_count are written as 0.
/// Throws std::invalid_argument if joint_count > kMaxSetpointJoints.
std::vector<std::uint8_t> encode(const Setpoint& setpoint);

/// std::nullopt unless exactly 152 bytes, joint_count <= 8 and every used value finite.
std::optional<Setpoint> decode_setpoint(std::span<const std::uint8_t> payload);

}  // namespace aimpath::link
