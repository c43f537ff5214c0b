// candump -L lines (see tape/fi/dronecan/candump.h).
#include "tape/fi/dronecan/candump.h"

#include <cstdio>

namespace tape::fi::dronecan {

namespace {
int hexval(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}
bool blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
bool fail(const char** why, const char* w) {
  if (why) *why = w;
  return false;
}
}  // namespace

bool parse_candump_line(std::string_view s, LogFrame& out, const char** why) {
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  if (s.empty()) return fail(why, "empty line");
  if (s.front() != '(') return fail(why, "expected '(timestamp)' at the start");
  std::size_t i = 1;
  std::int64_t sec = 0;
  int sec_digits = 0;
  while (i < s.size() && s[i] >= '0' && s[i] <= '9') {
    if (++sec_digits > 10) return fail(why, "timestamp out of range");
    sec = sec * 10 + (s[i] - '0');
    ++i;
  }
  if (sec_digits == 0 || i >= s.size() || s[i] != '.') return fail(why, "timestamp is not seconds.fraction");
  ++i;
  std::int64_t frac = 0;
  int frac_digits = 0;
  while (i < s.size() && s[i] >= '0' && s[i] <= '9') {
    if (++frac_digits > 9) return fail(why, "timestamp has more than 9 fractional digits");
    frac = frac * 10 + (s[i] - '0');
    ++i;
  }
  if (frac_digits == 0) return fail(why, "timestamp is not seconds.fraction");
  if (i >= s.size() || s[i] != ')') return fail(why, "expected ')' after the timestamp");
  ++i;
  for (int k = frac_digits; k < 9; ++k) frac *= 10;
  if (sec > 9'000'000'000) return fail(why, "timestamp out of range");
  out.timestamp = sec * rt::kSecond + frac;

  if (i >= s.size() || !blank(s[i])) return fail(why, "expected a blank after the timestamp");
  while (i < s.size() && blank(s[i])) ++i;
  std::size_t n = 0;
  while (i < s.size() && !blank(s[i])) {
    if (n >= sizeof out.iface - 1) return fail(why, "interface name longer than 15 characters");
    if (s[i] < 0x21 || s[i] > 0x7E) return fail(why, "interface name has a non-printable character");
    out.iface[n++] = s[i++];
  }
  out.iface[n] = '\0';
  if (n == 0) return fail(why, "missing interface name");
  while (i < s.size() && blank(s[i])) ++i;
  if (i >= s.size()) return fail(why, "missing frame after the interface name");

  const std::string_view fr = s.substr(i);
  const std::size_t hash = fr.find('#');
  if (hash == std::string_view::npos) return fail(why, "frame has no '#'");
  for (char c : fr)
    if (blank(c)) return fail(why, "unexpected text after the frame");
  if (hash == 3) return fail(why, "standard 11-bit ID: DroneCAN uses 29-bit extended IDs");
  if (hash != 8) return fail(why, "CAN ID must be 8 hex digits");
  std::uint32_t id = 0;
  for (std::size_t k = 0; k < 8; ++k) {
    const int v = hexval(fr[k]);
    if (v < 0) return fail(why, "CAN ID is not hexadecimal");
    id = (id << 4) | static_cast<std::uint32_t>(v);
  }
  if (id & 0x20000000u) return fail(why, "error frame (CAN_ERR_FLAG set)");
  if (id > hal::kCanExtIdMask) return fail(why, "CAN ID beyond 29 bits");
  std::string_view data = fr.substr(hash + 1);
  if (!data.empty() && data.front() == '#') return fail(why, "CAN FD frame (##): classic CAN only");
  if (!data.empty() && (data.front() == 'R' || data.front() == 'r')) return fail(why, "remote frame: no data");
  if (data.size() % 2) return fail(why, "odd number of hex digits in the data");
  if (data.size() > 16) return fail(why, "more than 8 data bytes");
  out.frame = hal::CanFrame{};
  out.frame.id = id;
  out.frame.dlc = static_cast<std::uint8_t>(data.size() / 2);
  for (std::size_t k = 0; k < out.frame.dlc; ++k) {
    const int hi = hexval(data[2 * k]), lo = hexval(data[2 * k + 1]);
    if (hi < 0 || lo < 0) return fail(why, "data is not hexadecimal");
    out.frame.data[k] = static_cast<std::uint8_t>(hi << 4 | lo);
  }
  out.frame.timestamp = out.timestamp;
  return true;
}

std::size_t format_candump_line(const LogFrame& f, char* buf, std::size_t cap) {
  char data[17];
  static const char kHex[] = "0123456789ABCDEF";
  const std::uint8_t dlc = f.frame.dlc <= 8 ? f.frame.dlc : 8;
  for (std::uint8_t k = 0; k < dlc; ++k) {
    data[2 * k] = kHex[f.frame.data[k] >> 4];
    data[2 * k + 1] = kHex[f.frame.data[k] & 0xF];
  }
  data[2 * dlc] = '\0';
  const rt::Nanos t = f.timestamp < 0 ? 0 : f.timestamp;
  const int n = std::snprintf(buf, cap, "(%lld.%06lld) %s %08X#%s", static_cast<long long>(t / rt::kSecond),
                              static_cast<long long>((t % rt::kSecond) / rt::kMicrosecond), f.iface,
                              static_cast<unsigned>(f.frame.id & hal::kCanExtIdMask), data);
  if (n < 0 || static_cast<std::size_t>(n) >= cap) return 0;
  return static_cast<std::size_t>(n);
}

}  // namespace tape::fi::dronecan
