// DSDL (UAVCAN v0) serialization of the five data types the TAPE flight computer speaks, and the
// bit stream under them (shared/DRONECAN.md §Serialization): fields packed back to back with no
// padding; an n-bit scalar is taken as its little-endian bytes, a partial last byte shifted to the
// top, and the bits copied most significant first. Integers are saturated to their field width
// (DSDL's default cast mode); float16 is IEEE 754 binary16, round to nearest even, finite values
// saturated to ±65504, infinities and NaN kept. The last field, a dynamic array of items of 8 bits
// or more, is tail-array optimised (no length prefix: the payload length says it).
//
// encode(): false only when an array holds more than its DSDL maximum. decode(): false when the
// payload length does not fit the type (a fixed-size type of another length, a tail array whose
// length is not a whole number of items, or more items than the maximum).
// Time: O(payload bits). Memory: the caller's buffers; the structs are plain data, fixed size.
#pragma once

#include <cstddef>
#include <cstdint>

namespace tape::fi::dronecan {

// ---- data types ---------------------------------------------------------------------------------

struct DataType {
  std::uint16_t id;
  std::uint64_t signature;
  const char* name;          // full DSDL name
  std::uint16_t max_bytes;   // largest payload
};

inline constexpr DataType kNodeStatusType{341, 0x0F0868D0C1A7C6F1ull, "uavcan.protocol.NodeStatus", 7};
inline constexpr DataType kEscRawCommandType{1030, 0x217F5C87D7EC951Dull, "uavcan.equipment.esc.RawCommand", 35};
inline constexpr DataType kEscStatusType{1034, 0xA9AF28AEA2FBB254ull, "uavcan.equipment.esc.Status", 14};
inline constexpr DataType kActuatorArrayCommandType{1010, 0xD8A7486238EC3AF3ull,
                                                    "uavcan.equipment.actuator.ArrayCommand", 60};
inline constexpr DataType kActuatorStatusType{1011, 0x5E9BBA44FAF1EA04ull, "uavcan.equipment.actuator.Status", 8};

// The five types above, in that order.
inline constexpr const DataType* kKnownTypes[] = {&kNodeStatusType, &kEscRawCommandType, &kEscStatusType,
                                                  &kActuatorArrayCommandType, &kActuatorStatusType};
// The message type with this ID among kKnownTypes, or nullptr. O(5).
const DataType* find_message_type(std::uint16_t id);
// By full DSDL name or its last component ("NodeStatus", "esc.Status" and "actuator.Status" are
// accepted; a bare "Status" is ambiguous). nullptr when unknown. O(5).
const DataType* find_message_type(const char* name);

// ---- float16 -----------------------------------------------------------------------------------

std::uint16_t float_to_half(float f);   // round to nearest even; overflow → ±inf
float half_to_float(std::uint16_t h);
// Saturated: finite values beyond ±65504 become ±65504.
std::uint16_t float_to_half_saturated(float f);

// ---- bit stream --------------------------------------------------------------------------------

class BitWriter {
 public:
  BitWriter(std::uint8_t* buf, std::size_t cap_bytes) : buf_(buf), cap_bits_(cap_bytes * 8) {}
  // Appends the low `bits` (1..64) bits of v; false (nothing written) when it would overflow.
  bool put(std::uint64_t v, unsigned bits);
  bool put_signed(std::int64_t v, unsigned bits) { return put(static_cast<std::uint64_t>(v), bits); }
  bool put_f16(float v) { return put(float_to_half_saturated(v), 16); }
  std::size_t bits() const { return pos_; }
  std::size_t bytes() const { return (pos_ + 7) / 8; }

 private:
  std::uint8_t* buf_;
  std::size_t cap_bits_;
  std::size_t pos_ = 0;
};

class BitReader {
 public:
  BitReader(const std::uint8_t* buf, std::size_t len_bytes) : buf_(buf), len_bits_(len_bytes * 8) {}
  // Reads `bits` (1..64) bits; false (v = 0) past the end.
  bool get(std::uint64_t& v, unsigned bits);
  bool get_signed(std::int64_t& v, unsigned bits);
  bool get_f16(float& v);
  std::size_t remaining_bits() const { return len_bits_ - pos_; }

 private:
  const std::uint8_t* buf_;
  std::size_t len_bits_;
  std::size_t pos_ = 0;
};

// ---- messages -----------------------------------------------------------------------------------

struct NodeStatus {  // uavcan.protocol.NodeStatus (341), 7 bytes
  static constexpr std::uint8_t kHealthOk = 0, kHealthWarning = 1, kHealthError = 2, kHealthCritical = 3;
  static constexpr std::uint8_t kModeOperational = 0, kModeInitialization = 1, kModeMaintenance = 2,
                                kModeSoftwareUpdate = 3, kModeOffline = 7;
  std::uint32_t uptime_sec = 0;
  std::uint8_t health = 0;     // uint2
  std::uint8_t mode = 0;       // uint3
  std::uint8_t sub_mode = 0;   // uint3
  std::uint16_t vendor_specific_status_code = 0;
};

struct EscRawCommand {  // uavcan.equipment.esc.RawCommand (1030): int14[<=20] cmd, tail array
  static constexpr std::size_t kMax = 20;
  std::uint8_t count = 0;
  std::int16_t cmd[kMax]{};    // -8192 … 8191
};

struct EscStatus {  // uavcan.equipment.esc.Status (1034), 110 bits → 14 bytes
  std::uint32_t error_count = 0;
  float voltage = 0;           // V   (float16)
  float current = 0;           // A   (float16)
  float temperature = 0;       // K   (float16)
  std::int32_t rpm = 0;        // int18
  std::uint8_t power_rating_pct = 0;  // uint7
  std::uint8_t esc_index = 0;  // uint5
};

struct ActuatorCommand {  // uavcan.equipment.actuator.Command, 32 bits
  static constexpr std::uint8_t kUnitless = 0, kPosition = 1, kForce = 2, kSpeed = 3, kPwm = 4;
  std::uint8_t actuator_id = 0;
  std::uint8_t command_type = 0;
  float command_value = 0;     // float16
};

struct ActuatorArrayCommand {  // uavcan.equipment.actuator.ArrayCommand (1010): Command[<=15], tail array
  static constexpr std::size_t kMax = 15;
  std::uint8_t count = 0;
  ActuatorCommand commands[kMax]{};
};

struct ActuatorStatus {  // uavcan.equipment.actuator.Status (1011), 64 bits
  static constexpr std::uint8_t kPowerUnknown = 127;
  std::uint8_t actuator_id = 0;
  float position = 0;          // float16; the spool: paid-out tether (m)
  float force = 0;             // float16; the spool: tension (N)
  float speed = 0;             // float16; the spool: pay-out speed (m/s, > 0 paying out)
  std::uint8_t power_rating_pct = kPowerUnknown;  // uint7 (after void1)
};

// Each encode writes at most T's max_bytes into buf (cap ≥ that) and sets len.
bool encode(const NodeStatus& m, std::uint8_t* buf, std::size_t cap, std::size_t& len);
bool encode(const EscRawCommand& m, std::uint8_t* buf, std::size_t cap, std::size_t& len);
bool encode(const EscStatus& m, std::uint8_t* buf, std::size_t cap, std::size_t& len);
bool encode(const ActuatorArrayCommand& m, std::uint8_t* buf, std::size_t cap, std::size_t& len);
bool encode(const ActuatorStatus& m, std::uint8_t* buf, std::size_t cap, std::size_t& len);

bool decode(const std::uint8_t* p, std::size_t len, NodeStatus& m);
bool decode(const std::uint8_t* p, std::size_t len, EscRawCommand& m);
bool decode(const std::uint8_t* p, std::size_t len, EscStatus& m);
bool decode(const std::uint8_t* p, std::size_t len, ActuatorArrayCommand& m);
bool decode(const std::uint8_t* p, std::size_t len, ActuatorStatus& m);

}  // namespace tape::fi::dronecan
