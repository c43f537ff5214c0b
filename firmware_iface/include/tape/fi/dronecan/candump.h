// The `candump -L` log line format (can-utils), read and written without allocation:
//   (1700000000.123456) vcan0 0804060A#00000000000000C0
// timestamp in seconds with 1..9 fractional digits, interface name (1..15 printable ASCII characters), 8 hex digits
// of a 29-bit extended ID, '#', 0..8 data bytes as hex pairs. Leading/trailing blanks and a final
// '\r' are tolerated. Everything else is refused with a reason: standard 11-bit IDs, remote frames
// ('R'), CAN FD ('##'), error frames (CAN_ERR_FLAG in the ID), odd or too many hex digits, garbage.
// Time: O(line length). Memory: none beyond the caller's structs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "tape/hal/can_bus.h"
#include "tape/rt/time.h"

namespace tape::fi::dronecan {

struct LogFrame {
  rt::Nanos timestamp = 0;
  char iface[16] = {};
  hal::CanFrame frame;  // frame.timestamp == timestamp
};

// True and `out` filled, or false and `*why` (a static string) naming what is wrong.
bool parse_candump_line(std::string_view line, LogFrame& out, const char** why);
// Writes the line (no newline) into buf; returns its length, 0 if cap is too small (needs ≤ 64).
std::size_t format_candump_line(const LogFrame& f, char* buf, std::size_t cap);

}  // namespace tape::fi::dronecan
