#include "aimpath/link/setpoint.hpp"

#include <cmath>
#include <stdexcept>

#include "aimpath/link/wire.hpp"

namespace aimpath::link {

std::vector<std::uint8_t> encode(const Setpoint& s) {
  if (s.joint_count > kMaxSetpointJoints) throw std::invalid_argument("link: setpoint joint_count > 8");
  std::vector<std::uint8_t> out;
  out.reserve(kSetpointPayloadBytes);
  put_u32(out, s.index);
  put_u16(out, s.joint_count);
  put_u16(out, 0);
  put_f64(out, s.t);
  for (double v : s.p_VT) put_f64(out, v);
  for (double v : s.a_V) put_f64(out, v);
  for (double v : s.n_V) put_f64(out, v);
  for (std::size_t j = 0; j < kMaxSetpointJoints; ++j) put_f64(out, j < s.joint_count ? s.q[j] : 0.0);
  return out;
}

std::optional<Setpoint> decode_setpoint(std::span<const std::uint8_t> in) {
  if (in.size() != kSetpointPayloadBytes) return std::nullopt;
  Setpoint s;
  s.index = get_u32(in, 0);
  s.joint_count = get_u16(in, 4);
  if (s.joint_count > kMaxSetpointJoints) return std::nullopt;
  s.t = get_f64(in, 8);
  bool finite = std::isfinite(s.t);
  for (std::size_t i = 0; i < 3; ++i) {
    s.p_VT[i] = get_f64(in, 16 + 8 * i);
    s.a_V[i] = get_f64(in, 40 + 8 * i);
    s.n_V[i] = get_f64(in, 64 + 8 * i);
    finite = finite && std::isfinite(s.p_VT[i]) && std::isfinite(s.a_V[i]) && std::isfinite(s.n_V[i]);
  }
  for (std::size_t j = 0; j < kMaxSetpointJoints; ++j) {
    s.q[j] = get_f64(in, 88 + 8 * j);
    if (j < s.joint_count) finite = finite && std::isfinite(s.q[j]);
  }
  if (!finite) return std::nullopt;
  return s;
}

}  // namespace aimpath::link
