#pragma once
// CRC16 of the RoboClaw packet serial protocol: CCITT polynomial 0x1021, initial value 0, no
// reflection, no final XOR (the "XMODEM" variant). It covers every byte of a packet (address,
// command, data) in both directions; a reply's CRC also covers the address and command sent.
#include <cstddef>
#include <cstdint>

namespace ceac::hw::roboclaw {

/// Continues a CRC over `n` more bytes (start with crc = 0).
constexpr uint16_t crc16_update(uint16_t crc, const uint8_t* data, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    crc = static_cast<uint16_t>(crc ^ (static_cast<uint16_t>(data[i]) << 8));
    for (int bit = 0; bit < 8; ++bit)
      crc = (crc & 0x8000) ? static_cast<uint16_t>((crc << 1) ^ 0x1021)
                           : static_cast<uint16_t>(crc << 1);
  }
  return crc;
}

constexpr uint16_t crc16(const uint8_t* data, size_t n) { return crc16_update(0, data, n); }

}  // namespace ceac::hw::roboclaw
