// DSDL serialization (see tape/fi/dronecan/codec.h).
#include "tape/fi/dronecan/codec.h"

#include <cmath>
#include <cstring>

namespace tape::fi::dronecan {

const DataType* find_message_type(std::uint16_t id) {
  for (const DataType* t : kKnownTypes)
    if (t->id == id) return t;
  return nullptr;
}

const DataType* find_message_type(const char* name) {
  if (name == nullptr) return nullptr;
  const std::size_t n = std::strlen(name);
  for (const DataType* t : kKnownTypes) {
    if (std::strcmp(t->name, name) == 0) return t;
    const std::size_t tn = std::strlen(t->name);
    // a suffix after a dot: "NodeStatus", "esc.Status", "equipment.esc.Status", …
    if (n < tn && t->name[tn - n - 1] == '.' && std::strcmp(t->name + tn - n, name) == 0 &&
        std::strcmp(name, "Status") != 0)
      return t;
  }
  return nullptr;
}

// ---- float16 -------------------------------------------------------------------------------------

std::uint16_t float_to_half(float f) {
  std::uint32_t x;
  std::memcpy(&x, &f, 4);
  const std::uint16_t sign = static_cast<std::uint16_t>((x >> 16) & 0x8000u);
  const std::uint32_t exp = (x >> 23) & 0xFFu;
  std::uint32_t mant = x & 0x7FFFFFu;
  if (exp == 0xFF) return static_cast<std::uint16_t>(sign | 0x7C00u | (mant ? 0x200u : 0u));  // inf / qNaN
  const int e = static_cast<int>(exp) - 127 + 15;
  if (e >= 31) return static_cast<std::uint16_t>(sign | 0x7C00u);
  if (e <= 0) {
    if (e < -10) return sign;  // below half the smallest subnormal: ±0
    mant |= 0x800000u;
    const unsigned shift = static_cast<unsigned>(14 - e);
    std::uint32_t h = mant >> shift;
    const std::uint32_t rem = mant & ((1u << shift) - 1u);
    const std::uint32_t half = 1u << (shift - 1);
    if (rem > half || (rem == half && (h & 1u))) ++h;
    return static_cast<std::uint16_t>(sign | h);
  }
  std::uint32_t h = (static_cast<std::uint32_t>(e) << 10) | (mant >> 13);
  const std::uint32_t rem = mant & 0x1FFFu;
  if (rem > 0x1000u || (rem == 0x1000u && (h & 1u))) ++h;  // a carry may reach inf: correct
  return static_cast<std::uint16_t>(sign | h);
}

float half_to_float(std::uint16_t h) {
  const bool neg = (h & 0x8000u) != 0;
  const unsigned exp = (h >> 10) & 0x1Fu;
  const unsigned mant = h & 0x3FFu;
  float v;
  if (exp == 0) {
    v = std::ldexp(static_cast<float>(mant), -24);
  } else if (exp == 31) {
    v = mant ? std::nanf("") : HUGE_VALF;
  } else {
    const std::uint32_t bits = ((exp - 15u + 127u) << 23) | (mant << 13);
    std::memcpy(&v, &bits, 4);
  }
  return neg ? -v : v;
}

std::uint16_t float_to_half_saturated(float f) {
  if (std::isfinite(f)) {
    if (f > 65504.0f) f = 65504.0f;
    if (f < -65504.0f) f = -65504.0f;
  }
  return float_to_half(f);
}

// ---- bit stream ------------------------------------------------------------------------------------

bool BitWriter::put(std::uint64_t v, unsigned bits) {
  if (bits == 0 || bits > 64 || pos_ + bits > cap_bits_) return false;
  if (((pos_ | bits) & 7u) == 0) {  // byte-aligned whole bytes: the bit copy is a byte copy
    for (unsigned i = 0; i < bits / 8; ++i) buf_[pos_ / 8 + i] = static_cast<std::uint8_t>(v >> (8 * i));
    pos_ += bits;
    return true;
  }
  std::uint8_t b[8];
  for (int i = 0; i < 8; ++i) b[i] = static_cast<std::uint8_t>(v >> (8 * i));
  if (bits % 8) b[bits / 8] = static_cast<std::uint8_t>(b[bits / 8] << (8 - bits % 8));
  for (unsigned i = 0; i < bits; ++i) {
    const unsigned bit = (b[i / 8] >> (7 - i % 8)) & 1u;
    const std::size_t o = pos_ + i;
    const std::uint8_t m = static_cast<std::uint8_t>(0x80u >> (o % 8));
    buf_[o / 8] = static_cast<std::uint8_t>(bit ? (buf_[o / 8] | m) : (buf_[o / 8] & ~m));
  }
  pos_ += bits;
  return true;
}

bool BitReader::get(std::uint64_t& v, unsigned bits) {
  v = 0;
  if (bits == 0 || bits > 64 || pos_ + bits > len_bits_) return false;
  if (((pos_ | bits) & 7u) == 0) {
    for (unsigned i = 0; i < bits / 8; ++i) v |= static_cast<std::uint64_t>(buf_[pos_ / 8 + i]) << (8 * i);
    pos_ += bits;
    return true;
  }
  std::uint8_t b[8] = {};
  for (unsigned i = 0; i < bits; ++i) {
    const std::size_t o = pos_ + i;
    if ((buf_[o / 8] >> (7 - o % 8)) & 1u) b[i / 8] = static_cast<std::uint8_t>(b[i / 8] | (0x80u >> (i % 8)));
  }
  if (bits % 8) b[bits / 8] = static_cast<std::uint8_t>(b[bits / 8] >> (8 - bits % 8));
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(b[i]) << (8 * i);
  pos_ += bits;
  return true;
}

bool BitReader::get_signed(std::int64_t& v, unsigned bits) {
  std::uint64_t u;
  if (!get(u, bits)) {
    v = 0;
    return false;
  }
  if (bits < 64 && (u >> (bits - 1)) & 1u) u |= ~0ull << bits;  // sign-extend
  v = static_cast<std::int64_t>(u);
  return true;
}

bool BitReader::get_f16(float& v) {
  std::uint64_t u;
  const bool ok = get(u, 16);
  v = half_to_float(static_cast<std::uint16_t>(u));
  return ok;
}

// ---- messages ----------------------------------------------------------------------------------------

namespace {
std::uint64_t sat_u(std::uint64_t v, unsigned bits) {
  const std::uint64_t max = bits >= 64 ? ~0ull : (1ull << bits) - 1;
  return v > max ? max : v;
}
std::int64_t sat_s(std::int64_t v, unsigned bits) {
  const std::int64_t max = (std::int64_t{1} << (bits - 1)) - 1, min = -max - 1;
  return v > max ? max : (v < min ? min : v);
}
// The writer's output buffer must start zeroed only for readability; put() sets every bit it covers,
// and the padding bits of the last byte are cleared here.
void clear(std::uint8_t* buf, std::size_t n) { std::memset(buf, 0, n); }
}  // namespace

bool encode(const NodeStatus& m, std::uint8_t* buf, std::size_t cap, std::size_t& len) {
  if (cap < 7) return false;
  clear(buf, 7);
  BitWriter w(buf, cap);
  w.put(m.uptime_sec, 32);
  w.put(sat_u(m.health, 2), 2);
  w.put(sat_u(m.mode, 3), 3);
  w.put(sat_u(m.sub_mode, 3), 3);
  w.put(m.vendor_specific_status_code, 16);
  len = w.bytes();
  return true;
}

bool decode(const std::uint8_t* p, std::size_t len, NodeStatus& m) {
  if (len != 7) return false;
  BitReader r(p, len);
  std::uint64_t v;
  r.get(v, 32), m.uptime_sec = static_cast<std::uint32_t>(v);
  r.get(v, 2), m.health = static_cast<std::uint8_t>(v);
  r.get(v, 3), m.mode = static_cast<std::uint8_t>(v);
  r.get(v, 3), m.sub_mode = static_cast<std::uint8_t>(v);
  r.get(v, 16), m.vendor_specific_status_code = static_cast<std::uint16_t>(v);
  return true;
}

bool encode(const EscRawCommand& m, std::uint8_t* buf, std::size_t cap, std::size_t& len) {
  if (m.count > EscRawCommand::kMax) return false;
  const std::size_t need = (m.count * 14u + 7u) / 8u;
  if (cap < need) return false;
  clear(buf, need);
  BitWriter w(buf, cap);
  for (std::size_t i = 0; i < m.count; ++i) w.put_signed(sat_s(m.cmd[i], 14), 14);
  len = w.bytes();
  return true;
}

bool decode(const std::uint8_t* p, std::size_t len, EscRawCommand& m) {
  const std::size_t n = len * 8 / 14;
  if (n > EscRawCommand::kMax || (n * 14 + 7) / 8 != len) return false;
  BitReader r(p, len);
  m.count = static_cast<std::uint8_t>(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::int64_t v;
    r.get_signed(v, 14);
    m.cmd[i] = static_cast<std::int16_t>(v);
  }
  return true;
}

bool encode(const EscStatus& m, std::uint8_t* buf, std::size_t cap, std::size_t& len) {
  if (cap < 14) return false;
  clear(buf, 14);
  BitWriter w(buf, cap);
  w.put(m.error_count, 32);
  w.put_f16(m.voltage);
  w.put_f16(m.current);
  w.put_f16(m.temperature);
  w.put_signed(sat_s(m.rpm, 18), 18);
  w.put(sat_u(m.power_rating_pct, 7), 7);
  w.put(sat_u(m.esc_index, 5), 5);
  len = w.bytes();
  return true;
}

bool decode(const std::uint8_t* p, std::size_t len, EscStatus& m) {
  if (len != 14) return false;
  BitReader r(p, len);
  std::uint64_t v;
  std::int64_t s;
  r.get(v, 32), m.error_count = static_cast<std::uint32_t>(v);
  r.get_f16(m.voltage);
  r.get_f16(m.current);
  r.get_f16(m.temperature);
  r.get_signed(s, 18), m.rpm = static_cast<std::int32_t>(s);
  r.get(v, 7), m.power_rating_pct = static_cast<std::uint8_t>(v);
  r.get(v, 5), m.esc_index = static_cast<std::uint8_t>(v);
  return true;
}

bool encode(const ActuatorArrayCommand& m, std::uint8_t* buf, std::size_t cap, std::size_t& len) {
  if (m.count > ActuatorArrayCommand::kMax || cap < m.count * 4u) return false;
  BitWriter w(buf, cap);
  for (std::size_t i = 0; i < m.count; ++i) {
    w.put(m.commands[i].actuator_id, 8);
    w.put(m.commands[i].command_type, 8);
    w.put_f16(m.commands[i].command_value);
  }
  len = w.bytes();
  return true;
}

bool decode(const std::uint8_t* p, std::size_t len, ActuatorArrayCommand& m) {
  if (len % 4 != 0 || len / 4 > ActuatorArrayCommand::kMax) return false;
  BitReader r(p, len);
  m.count = static_cast<std::uint8_t>(len / 4);
  for (std::size_t i = 0; i < m.count; ++i) {
    std::uint64_t v;
    r.get(v, 8), m.commands[i].actuator_id = static_cast<std::uint8_t>(v);
    r.get(v, 8), m.commands[i].command_type = static_cast<std::uint8_t>(v);
    r.get_f16(m.commands[i].command_value);
  }
  return true;
}

bool encode(const ActuatorStatus& m, std::uint8_t* buf, std::size_t cap, std::size_t& len) {
  if (cap < 8) return false;
  clear(buf, 8);
  BitWriter w(buf, cap);
  w.put(m.actuator_id, 8);
  w.put_f16(m.position);
  w.put_f16(m.force);
  w.put_f16(m.speed);
  w.put(0, 1);  // void1
  w.put(sat_u(m.power_rating_pct, 7), 7);
  len = w.bytes();
  return true;
}

bool decode(const std::uint8_t* p, std::size_t len, ActuatorStatus& m) {
  if (len != 8) return false;
  BitReader r(p, len);
  std::uint64_t v;
  r.get(v, 8), m.actuator_id = static_cast<std::uint8_t>(v);
  r.get_f16(m.position);
  r.get_f16(m.force);
  r.get_f16(m.speed);
  r.get(v, 1);
  r.get(v, 7), m.power_rating_pct = static_cast<std::uint8_t>(v);
  return true;
}

}  // namespace tape::fi::dronecan
