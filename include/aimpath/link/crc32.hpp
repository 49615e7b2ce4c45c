// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, init and final XOR 0xFFFFFFFF): the
// same value as zlib's crc32() and MATLAB's/Simulink's usual "CRC-32". Used by the link
// protocol (docs/protocol.md) for every datagram and for the whole uploaded document.
#pragma once

#include <cstdint>
#include <span>

namespace aimpath::link {

/// CRC-32 of bytes, continuing from crc (0 to start): crc32(b, crc32(a)) == crc32(a ++ b).
/// crc32("123456789") == 0xCBF43926.
std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);

}  // namespace aimpath::link
