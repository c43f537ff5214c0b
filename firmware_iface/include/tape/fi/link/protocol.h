// The vehicle link: the binary protocol between tape-fc and the vehicle side (the SLAM/pose bridge
// on the flight computer, or `tape sim --fc`). One message per datagram (UDP or a Unix datagram
// socket); the full specification, with byte offsets, is firmware_iface/VEHICLE_LINK.md.
//
// Every decoder here checks before it trusts: the header (magic, version, payload length equal to
// what arrived), the exact payload size of the type, counts against their bounds, enumerations
// against their ranges, and that every double is finite. A message that fails any check is
// reported with a DecodeError and must be dropped (the daemon counts each kind).
//
// Encoders write little-endian integers and IEEE-754 binary64 doubles byte by byte, so both ends
// agree whatever their architecture, and doubles cross bit for bit (the lock-step simulation needs
// the planner to see exactly the inputs the in-process run sees).
//
// Time: O(message size) per call. Memory: none beyond the caller's buffers; nothing allocates.
#pragma once

#include <cstddef>
#include <cstdint>

#include "tape/planner/map.h"

namespace tape::fi::link {

inline constexpr std::uint32_t kMagic = 0x45504154u;  // the bytes 'T' 'A' 'P' 'E' on the wire
inline constexpr std::uint8_t kVersion = 7;  // 2: Output carries the sortie count; 3: unreachable goals, prediction counts;
                                              // 4: tight retraces; 5: Hello's reserve and sorties, Output's frontier capacity;
                                              // 6: margin starts; 7: stand-ins
inline constexpr std::size_t kHeaderSize = 16;
inline constexpr std::size_t kMaxDatagram = 65000;    // fits UDP (65507) and Unix datagrams
inline constexpr std::size_t kMaxChangesPerBatch = 4096;
inline constexpr std::size_t kChangeBytes = 13;       // i32 x, y, z, u8 state
inline constexpr std::size_t kMaxSetpoints = 256;     // = planner::kMaxSetpoints
inline constexpr std::size_t kMaxHistJson = kMaxDatagram - kHeaderSize - 12;
inline constexpr std::size_t kReasonLen = 96;
inline constexpr std::size_t kSoftwareLen = 32;

enum class MsgType : std::uint8_t {
  kHello = 1,        // vehicle → fc: versions, mode, the mission it expects
  kHelloAck = 2,     // fc → vehicle: accepted or why not
  kPose = 3,         // vehicle → fc: time and position; in lock-step also "run this cycle now"
  kMapChanges = 4,   // vehicle → fc: a batch of voxel changes, numbered
  kOutput = 5,       // fc → vehicle: setpoints, mission state, tether, devices, diagnostics
  kHistRequest = 6,  // vehicle → fc: write (and/or send back) the latency histograms
  kHist = 7,         // fc → vehicle: the histograms as JSON
  kBye = 8,          // vehicle → fc: end of session
  kByeAck = 9,       // fc → vehicle: the session's link counters
};
inline constexpr std::uint8_t kMaxMsgType = 9;
const char* to_string(MsgType t);

enum class DecodeError : std::uint8_t {
  kOk = 0,
  kShort,    // shorter than a header
  kBadMagic,    // not our magic
  kBadVersion,  // a protocol version we do not speak
  kBadLength,   // payload length field ≠ bytes received, or the type's payload size is wrong
  kBadType,     // unknown message type
  kBadCount,    // a count beyond its bound (changes per batch, setpoints, JSON bytes)
  kBadValue,    // an enumeration out of range, a non-finite double, a reserved byte set
};
inline constexpr int kDecodeErrors = 8;
const char* to_string(DecodeError e);

struct Header {
  std::uint8_t version = kVersion;
  MsgType type = MsgType::kHello;
  std::uint16_t flags = 0;     // reserved, 0
  std::uint32_t seq = 0;       // the sender's message counter
  std::uint32_t payload = 0;   // bytes after the header
};

// Mode bits of Hello.mode.
inline constexpr std::uint8_t kModeLockstep = 1u << 0;      // cycles run on Pose steps, not timers
inline constexpr std::uint8_t kModeCheckMission = 1u << 1;  // compare `mission` with the config

// The mission the vehicle side expects the fc to be configured for (`tape sim` sends its own, so a
// mismatch is refused instead of flying a different mission).
struct MissionDigest {
  double volume_lo[3] = {0, 0, 0};
  double volume_hi[3] = {0, 0, 0};
  double resolution = 0;
  double robot_radius = 0;
  double home[3] = {0, 0, 0};
  double l_max = 0;
  double k[4] = {0, 0, 0, 0};
  std::uint64_t seed = 0;
  std::uint8_t planner_kind = 0;  // planner::PlannerKind
  double tether_reserve = 0;      // planner::ExplorerConfig::tether_reserve
  std::uint32_t max_sorties = 0;  // planner::ExplorerConfig::max_sorties
};

struct Hello {
  std::uint16_t version_min = kVersion;
  std::uint16_t version_max = kVersion;
  std::uint8_t mode = 0;
  MissionDigest mission;
};

enum class HelloStatus : std::uint8_t { kOk = 0, kBadVersion = 1, kBadMode = 2, kBadMission = 3, kBusy = 4 };
inline constexpr std::uint8_t kMaxHelloStatus = 4;

struct HelloAck {
  std::uint16_t version = kVersion;
  HelloStatus status = HelloStatus::kOk;
  std::uint32_t session = 0;
  char reason[kReasonLen] = {};      // NUL-terminated; empty when accepted
  char software[kSoftwareLen] = {};  // "tape-fc 0.1.0"
};

enum class Step : std::uint8_t { kNone = 0, kGlobal = 1, kLocal = 2 };

struct Pose {
  std::int64_t time_ns = 0;
  double position[3] = {0, 0, 0};
  Step step = Step::kNone;
  std::uint32_t step_seq = 0;       // lock-step: strictly increasing per step request
  std::uint64_t changes_total = 0;  // lock-step: changes sent before this step (all must be in)
};

// Map changes: decoded in place; `changes` points into the caller's array.
struct MapChanges {
  std::uint64_t first_index = 0;  // index of the first change in the session's change stream
  std::uint16_t count = 0;        // ≤ kMaxChangesPerBatch
};

enum class OutputStatus : std::uint8_t {
  kOk = 0,           // a cycle ran (or, free-running, the latest output)
  kNeedChanges = 1,  // lock-step: changes before changes_total are missing; resend from changes_received
  kNoSession = 2,    // no accepted Hello from this peer
  kStale = 3,        // lock-step: a step older than the last one
};
inline constexpr std::uint8_t kMaxOutputStatus = 3;

struct Diagnostics {  // planner::ExplorerDiagnostics on the wire
  std::uint64_t local_cycles = 0, global_cycles = 0, replans = 0, plan_failures = 0;
  std::uint64_t retrace_fallbacks = 0, goals_set_aside = 0, goals_not_cleared = 0, goals_beyond_tether = 0;
  std::uint64_t way_home_overflows = 0;
  std::uint64_t sorties = 1;
  std::uint64_t option_chosen[5] = {};
  std::uint64_t map_changes = 0, setpoints_truncated = 0;
  std::uint64_t goals_unreachable = 0, predictions = 0, predictions_shared = 0, predictions_pruned = 0;
  std::uint64_t tight_retraces = 0;
  std::uint64_t frontier_capped_cycles = 0;
  std::uint32_t clusters_dropped_max = 0, frontier_overflow_max = 0;
  std::uint32_t contacts_max = 1;
  std::uint64_t margin_starts = 0;
  std::uint64_t stand_ins = 0;
};

struct Output {
  std::uint32_t step_seq = 0;     // the step answered (0: free-running)
  OutputStatus status = OutputStatus::kOk;
  Step cycle = Step::kNone;       // which cycle produced it
  std::uint8_t state = 0;         // planner::MissionState
  std::uint8_t reason = 0;        // planner::ReturnReason
  std::uint8_t chosen = 0;        // planner::PathOption
  bool replanned = false;
  bool have_goal = false;
  std::uint8_t device = 0;        // planner::DeviceRequest the cycle saw
  std::uint8_t health_action = 0; // fi::SafeAction
  std::uint32_t health_reasons = 0;
  std::int64_t time_ns = 0;
  std::uint64_t changes_received = 0;  // the fc holds changes [0, changes_received)
  std::uint64_t changes_consumed = 0;  // of which the planner has taken this many
  double goal[3] = {0, 0, 0};
  double tether_length = 0, tether_max = 0;
  std::uint32_t contacts = 1;
  std::uint32_t clusters = 0;
  double tour_length = 0;
  double spool_paid_out = 0, spool_tension = 0;
  Diagnostics diag;
  std::uint16_t setpoint_count = 0;
  double setpoints[kMaxSetpoints][3] = {};
};

// HistRequest.what bits.
inline constexpr std::uint8_t kHistWriteFile = 1u << 0;
inline constexpr std::uint8_t kHistReply = 1u << 1;

struct HistRequest {
  std::uint8_t what = kHistWriteFile | kHistReply;
};

struct Hist {
  std::uint32_t request_seq = 0;  // header seq of the request
  bool truncated = false;         // the JSON did not fit one datagram
  bool file_written = false;
  std::uint32_t length = 0;       // bytes of JSON that follow (no NUL)
};

struct Bye {
  std::uint8_t reason = 0;  // 0: mission over; other values are the sender's
};

struct ByeAck {
  std::uint64_t rx = 0, rx_dropped = 0, changes_received = 0, steps = 0, step_repeats = 0;
};

// Header of a datagram of `n` bytes: checks size, magic, version, payload length, type.
DecodeError decode_header(const std::uint8_t* d, std::size_t n, Header* h);

// Payload decoders (`p`, `n`: the payload after a checked header).
DecodeError decode(const std::uint8_t* p, std::size_t n, Hello* m);
DecodeError decode(const std::uint8_t* p, std::size_t n, HelloAck* m);
DecodeError decode(const std::uint8_t* p, std::size_t n, Pose* m);
// Changes go to `out` (capacity ≥ the batch's count; kMaxChangesPerBatch always suffices).
DecodeError decode(const std::uint8_t* p, std::size_t n, MapChanges* m, planner::VoxelChange* out,
                   std::size_t out_cap);
DecodeError decode(const std::uint8_t* p, std::size_t n, Output* m);
DecodeError decode(const std::uint8_t* p, std::size_t n, HistRequest* m);
// `json` points into the payload (`length` bytes).
DecodeError decode(const std::uint8_t* p, std::size_t n, Hist* m, const char** json);
DecodeError decode(const std::uint8_t* p, std::size_t n, Bye* m);
DecodeError decode(const std::uint8_t* p, std::size_t n, ByeAck* m);

// Encoders: the whole datagram (header + payload) into buf; its size, or 0 if cap is too small
// or a count exceeds its bound.
std::size_t encode(const Hello& m, std::uint32_t seq, std::uint8_t* buf, std::size_t cap);
std::size_t encode(const HelloAck& m, std::uint32_t seq, std::uint8_t* buf, std::size_t cap);
std::size_t encode(const Pose& m, std::uint32_t seq, std::uint8_t* buf, std::size_t cap);
std::size_t encode(const MapChanges& m, const planner::VoxelChange* changes, std::uint32_t seq,
                   std::uint8_t* buf, std::size_t cap);
std::size_t encode(const Output& m, std::uint32_t seq, std::uint8_t* buf, std::size_t cap);
std::size_t encode(const HistRequest& m, std::uint32_t seq, std::uint8_t* buf, std::size_t cap);
std::size_t encode(const Hist& m, const char* json, std::uint32_t seq, std::uint8_t* buf,
                   std::size_t cap);
std::size_t encode(const Bye& m, std::uint32_t seq, std::uint8_t* buf, std::size_t cap);
std::size_t encode(const ByeAck& m, std::uint32_t seq, std::uint8_t* buf, std::size_t cap);

// Payload sizes (fixed-size types) and the size of a whole Output / MapChanges datagram.
inline constexpr std::size_t kHelloPayload = 160;
inline constexpr std::size_t kHelloAckPayload = 8 + kReasonLen + kSoftwareLen;
inline constexpr std::size_t kPosePayload = 48;
inline constexpr std::size_t kMapChangesFixed = 16;
inline constexpr std::size_t kOutputFixed = 328;
inline constexpr std::size_t kHistRequestPayload = 8;
inline constexpr std::size_t kHistFixed = 12;
inline constexpr std::size_t kByePayload = 8;
inline constexpr std::size_t kByeAckPayload = 40;
constexpr std::size_t map_changes_size(std::size_t count) {
  return kHeaderSize + kMapChangesFixed + count * kChangeBytes;
}
constexpr std::size_t output_size(std::size_t setpoints) {
  return kHeaderSize + kOutputFixed + setpoints * 24;
}
static_assert(map_changes_size(kMaxChangesPerBatch) <= kMaxDatagram);
static_assert(output_size(kMaxSetpoints) <= kMaxDatagram);

}  // namespace tape::fi::link
