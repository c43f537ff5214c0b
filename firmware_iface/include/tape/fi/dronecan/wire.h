// DroneCAN (UAVCAN v0) wire basics: the 29-bit CAN ID layouts, the tail byte and the transfer CRC
// (shared/DRONECAN.md). Everything here is constexpr, O(1) (the CRC O(bytes)), allocation-free.
#pragma once

#include <cstddef>
#include <cstdint>

namespace tape::fi::dronecan {

inline constexpr std::uint8_t kMaxNodeId = 127;
inline constexpr std::uint8_t kPriorityHigh = 8;    // presets used by common stacks: 0, 8, 16, 24, 31
inline constexpr std::uint8_t kPriorityMedium = 16;
inline constexpr std::uint8_t kPriorityLow = 24;
inline constexpr std::size_t kMaxTransferPayload = 1023;  // protocol limit

// ---- CAN ID ----------------------------------------------------------------------------------

enum class FrameKind : std::uint8_t { Message, Service, Anonymous };

struct CanId {
  FrameKind kind = FrameKind::Message;
  std::uint8_t priority = 0;        // 0 (highest) … 31
  std::uint16_t type_id = 0;        // message: 16 bits; service: 8 bits; anonymous: low 2 bits only
  std::uint8_t source = 0;          // 1..127 (0 for anonymous)
  // service only
  bool request = false;
  std::uint8_t destination = 0;
  // anonymous only
  std::uint16_t discriminator = 0;  // 14 bits
};

constexpr std::uint32_t message_id(std::uint8_t priority, std::uint16_t type_id, std::uint8_t source) {
  return (static_cast<std::uint32_t>(priority & 0x1Fu) << 24) | (static_cast<std::uint32_t>(type_id) << 8) |
         (source & 0x7Fu);
}
constexpr std::uint32_t service_id(std::uint8_t priority, std::uint8_t type_id, bool request,
                                   std::uint8_t destination, std::uint8_t source) {
  return (static_cast<std::uint32_t>(priority & 0x1Fu) << 24) | (static_cast<std::uint32_t>(type_id) << 16) |
         (request ? 1u << 15 : 0u) | (static_cast<std::uint32_t>(destination & 0x7Fu) << 8) | 0x80u |
         (source & 0x7Fu);
}
constexpr std::uint32_t anonymous_id(std::uint8_t priority, std::uint16_t discriminator, std::uint16_t type_id) {
  return (static_cast<std::uint32_t>(priority & 0x1Fu) << 24) |
         (static_cast<std::uint32_t>(discriminator & 0x3FFFu) << 10) | (static_cast<std::uint32_t>(type_id & 0x3u) << 8);
}

constexpr CanId parse_id(std::uint32_t id) {
  CanId c;
  c.priority = static_cast<std::uint8_t>((id >> 24) & 0x1F);
  c.source = static_cast<std::uint8_t>(id & 0x7F);
  if (id & 0x80u) {
    c.kind = FrameKind::Service;
    c.type_id = static_cast<std::uint16_t>((id >> 16) & 0xFF);
    c.request = (id >> 15) & 1u;
    c.destination = static_cast<std::uint8_t>((id >> 8) & 0x7F);
  } else if (c.source == 0) {
    c.kind = FrameKind::Anonymous;
    c.discriminator = static_cast<std::uint16_t>((id >> 10) & 0x3FFF);
    c.type_id = static_cast<std::uint16_t>((id >> 8) & 0x3);
  } else {
    c.kind = FrameKind::Message;
    c.type_id = static_cast<std::uint16_t>((id >> 8) & 0xFFFF);
  }
  return c;
}

// ---- tail byte ---------------------------------------------------------------------------------

struct Tail {
  bool start = false;
  bool end = false;
  bool toggle = false;
  std::uint8_t transfer_id = 0;  // 0..31
};
constexpr std::uint8_t make_tail(bool start, bool end, bool toggle, std::uint8_t tid) {
  return static_cast<std::uint8_t>((start ? 0x80u : 0u) | (end ? 0x40u : 0u) | (toggle ? 0x20u : 0u) | (tid & 0x1Fu));
}
constexpr Tail parse_tail(std::uint8_t b) {
  return Tail{(b & 0x80u) != 0, (b & 0x40u) != 0, (b & 0x20u) != 0, static_cast<std::uint8_t>(b & 0x1Fu)};
}

// ---- transfer CRC: CRC-16-CCITT-FALSE (poly 0x1021, init 0xFFFF), seeded with the signature ------

namespace detail {
struct CrcTable {
  std::uint16_t t[256];
  constexpr CrcTable() : t{} {
    for (unsigned i = 0; i < 256; ++i) {
      std::uint16_t c = static_cast<std::uint16_t>(i << 8);
      for (int k = 0; k < 8; ++k) c = static_cast<std::uint16_t>((c & 0x8000u) ? (c << 1) ^ 0x1021u : c << 1);
      t[i] = c;
    }
  }
};
inline constexpr CrcTable kCrcTable{};
}  // namespace detail

inline constexpr std::uint16_t kCrcInit = 0xFFFF;

constexpr std::uint16_t crc_add(std::uint16_t crc, const std::uint8_t* data, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i)
    crc = static_cast<std::uint16_t>((crc << 8) ^ detail::kCrcTable.t[((crc >> 8) ^ data[i]) & 0xFFu]);
  return crc;
}
// The CRC state after the 8 signature bytes, least significant first: the per-type seed.
constexpr std::uint16_t crc_seed(std::uint64_t signature) {
  std::uint16_t crc = kCrcInit;
  for (int i = 0; i < 8; ++i) {
    const std::uint8_t b = static_cast<std::uint8_t>(signature >> (8 * i));
    crc = crc_add(crc, &b, 1);
  }
  return crc;
}

}  // namespace tape::fi::dronecan
