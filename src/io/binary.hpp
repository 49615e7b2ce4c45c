// Internal to the io stage: binary scalars of any width and either byte order.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

namespace aimpath::io::detail {

enum class Scalar { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kInt64, kUint64, kFloat32, kFloat64 };

constexpr std::size_t scalar_size(Scalar t) {
  switch (t) {
    case Scalar::kInt8: case Scalar::kUint8: return 1;
    case Scalar::kInt16: case Scalar::kUint16: return 2;
    case Scalar::kInt32: case Scalar::kUint32: case Scalar::kFloat32: return 4;
    default: return 8;
  }
}

constexpr bool scalar_is_integer(Scalar t) { return t != Scalar::kFloat32 && t != Scalar::kFloat64; }

inline std::uint16_t byte_swap(std::uint16_t v) { return __builtin_bswap16(v); }
inline std::uint32_t byte_swap(std::uint32_t v) { return __builtin_bswap32(v); }
inline std::uint64_t byte_swap(std::uint64_t v) { return __builtin_bswap64(v); }

template <typename U>
U load_bits(const char* p, bool swap) {
  U u;
  std::memcpy(&u, p, sizeof(U));
  if constexpr (sizeof(U) > 1) {
    if (swap) u = byte_swap(u);
  }
  return u;
}

/// True when data in the given byte order must be swapped on this machine.
inline bool needs_swap(bool data_big_endian) {
  return data_big_endian != (std::endian::native == std::endian::big);
}

/// The scalar at p as a double (64-bit integers round).
inline double load_double(const char* p, Scalar t, bool swap) {
  switch (t) {
    case Scalar::kInt8: return static_cast<std::int8_t>(load_bits<std::uint8_t>(p, swap));
    case Scalar::kUint8: return load_bits<std::uint8_t>(p, swap);
    case Scalar::kInt16: return static_cast<std::int16_t>(load_bits<std::uint16_t>(p, swap));
    case Scalar::kUint16: return load_bits<std::uint16_t>(p, swap);
    case Scalar::kInt32: return static_cast<std::int32_t>(load_bits<std::uint32_t>(p, swap));
    case Scalar::kUint32: return load_bits<std::uint32_t>(p, swap);
    case Scalar::kInt64: return static_cast<double>(static_cast<std::int64_t>(load_bits<std::uint64_t>(p, swap)));
    case Scalar::kUint64: return static_cast<double>(load_bits<std::uint64_t>(p, swap));
    case Scalar::kFloat32: return std::bit_cast<float>(load_bits<std::uint32_t>(p, swap));
    case Scalar::kFloat64: return std::bit_cast<double>(load_bits<std::uint64_t>(p, swap));
  }
  return 0.0;
}

/// The integer scalar at p; a uint64 above INT64_MAX becomes INT64_MAX (out of any range).
inline std::int64_t load_int(const char* p, Scalar t, bool swap) {
  switch (t) {
    case Scalar::kInt8: return static_cast<std::int8_t>(load_bits<std::uint8_t>(p, swap));
    case Scalar::kUint8: return load_bits<std::uint8_t>(p, swap);
    case Scalar::kInt16: return static_cast<std::int16_t>(load_bits<std::uint16_t>(p, swap));
    case Scalar::kUint16: return load_bits<std::uint16_t>(p, swap);
    case Scalar::kInt32: return static_cast<std::int32_t>(load_bits<std::uint32_t>(p, swap));
    case Scalar::kUint32: return load_bits<std::uint32_t>(p, swap);
    case Scalar::kInt64: return static_cast<std::int64_t>(load_bits<std::uint64_t>(p, swap));
    case Scalar::kUint64: {
      const std::uint64_t u = load_bits<std::uint64_t>(p, swap);
      return u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())
                 ? std::numeric_limits<std::int64_t>::max()
                 : static_cast<std::int64_t>(u);
    }
    default: return 0;  // floats are rejected where an integer is required
  }
}

}  // namespace aimpath::io::detail
