// The DroneCAN transport layer over a hal::CanBus (shared/DRONECAN.md): transfers split into
// frames with the tail byte, the transfer CRC on multi-frame transfers, transfer IDs per
// (data type, source node) modulo 32, and reassembly in fixed memory.
//
// Reassembler (receive side). One frame at a time; a transfer is reassembled in an rx session
// keyed by (source node, data type, frame kind). There are kMaxSessions sessions of kMaxPayload
// bytes each, inline. What it checks, each failure counted in RxStats and reported as an RxError:
//  - the data type is known (the caller's type table gives signature and maximum length);
//  - the toggle sequence (0 on the first frame, alternating) and the transfer ID of every frame of
//    a transfer; a continuation frame without a start, or of another transfer ID, is rejected;
//  - a start frame that repeats the last completed transfer ID of its session within
//    kTidTimeout is a duplicate (unexpected transfer ID);
//  - the length: not above the type's maximum nor kMaxPayload (too long);
//  - the transfer CRC (CRC-16-CCITT-FALSE seeded with the signature) of multi-frame transfers;
//  - a transfer not completed within kTransferTimeout of its first frame is abandoned (timeout);
//    a new start frame on a session with a transfer in progress abandons it (counted).
// Sessions idle for kTidTimeout are forgotten (their transfer-ID state goes with them). When all
// sessions are in use, the least recently used idle one is reused; when none is idle the frame is
// refused (no_session). Anonymous frames are accepted single-frame only; service frames are not
// handled here (counted).
// Invariant (checked by the fuzz target): every accepted frame lands in exactly one of
// frames_pending (part of a transfer in progress), transfers (the last frame of a completed
// transfer) or one of the per-frame error counters; see RxStats::frame_outcomes().
//
// Transmitter (send side). Splits a payload into frames (7 payload bytes per frame, CRC low byte
// first at the front of multi-frame transfers), keeps one transfer ID per data type (kMaxTxTypes),
// and hands the frames to the bus with one deadline. A bus that refuses a frame part-way leaves a
// truncated transfer, which receivers time out; it is counted (tx_incomplete).
//
// Time: accept() O(kMaxSessions + frame bytes); publish() O(payload). Memory: all inline,
// Reassembler ≈ kMaxSessions · (kMaxPayload + 40) bytes ≈ 2.5 kB.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "tape/fi/dronecan/codec.h"
#include "tape/fi/dronecan/wire.h"
#include "tape/hal/can_bus.h"
#include "tape/rt/fixed_vector.h"
#include "tape/rt/time.h"

namespace tape::fi::dronecan {

enum class RxError : std::uint8_t {
  None,
  EmptyFrame,         // dlc 0: no tail byte
  UnknownType,        // not in the type table
  ServiceFrame,       // services are not handled by this stack
  AnonymousMulti,     // an anonymous frame that is not a single-frame transfer
  MissedStart,        // a continuation frame with no transfer in progress
  UnexpectedTid,      // a continuation frame of another transfer ID, or a duplicate start
  BadToggle,          // the toggle bit out of sequence
  TooLong,            // beyond the type's maximum or kMaxPayload
  TooShort,           // a multi-frame transfer too short to hold its CRC
  BadCrc,             // the transfer CRC does not match
  NoSession,          // every rx session busy with a transfer in progress
};
const char* to_string(RxError e);

enum class RxStatus : std::uint8_t { Complete, Pending, Rejected };

struct RxTransfer {
  const DataType* type = nullptr;
  FrameKind kind = FrameKind::Message;
  std::uint8_t source = 0;
  std::uint8_t priority = 0;
  std::uint8_t transfer_id = 0;
  rt::Nanos timestamp = 0;          // first frame's receive time
  rt::Nanos last_timestamp = 0;     // last frame's receive time
  const std::uint8_t* payload = nullptr;  // valid until the next accept()
  std::size_t len = 0;
};

struct RxStats {
  std::uint64_t frames = 0;           // frames given to accept()
  std::uint64_t frames_pending = 0;   // frames taken into a transfer that was not complete yet
  std::uint64_t transfers = 0;        // completed transfers
  std::uint64_t multi_frame = 0;      // … of which multi-frame
  std::uint64_t empty = 0;
  std::uint64_t unknown_type = 0;
  std::uint64_t service = 0;
  std::uint64_t anonymous_multi = 0;
  std::uint64_t missed_start = 0;
  std::uint64_t unexpected_tid = 0;
  std::uint64_t bad_toggle = 0;
  std::uint64_t too_long = 0;
  std::uint64_t too_short = 0;
  std::uint64_t bad_crc = 0;
  std::uint64_t no_session = 0;
  // transfer-level events (not per frame)
  std::uint64_t timeouts = 0;         // transfers abandoned for lack of frames
  std::uint64_t interrupted = 0;      // transfers abandoned by a new start frame
  std::uint64_t sessions_evicted = 0; // idle sessions reused for another (source, type)

  std::uint64_t frame_errors() const {
    return empty + unknown_type + service + anonymous_multi + missed_start + unexpected_tid + bad_toggle +
           too_long + too_short + bad_crc + no_session;
  }
  // Equals `frames` at all times.
  std::uint64_t frame_outcomes() const { return frames_pending + transfers + frame_errors(); }
};

class Reassembler {
 public:
  static constexpr std::size_t kMaxSessions = 24;
  static constexpr std::size_t kMaxPayload = 64;
  static constexpr rt::Nanos kTransferTimeout = rt::kSecond;
  static constexpr rt::Nanos kTidTimeout = 2 * rt::kSecond;

  // The types accepted (pointers to static DataTypes; the span must outlive the reassembler).
  explicit Reassembler(std::span<const DataType* const> types = kKnownTypes) : types_(types) {}

  // One received frame (its timestamp is the time base). Complete: `out` holds the transfer.
  // Rejected: `*err` (if given) says why. O(kMaxSessions).
  RxStatus accept(const hal::CanFrame& f, RxTransfer& out, RxError* err = nullptr);
  // Abandons transfers stalled past kTransferTimeout (counted) and forgets sessions idle past
  // kTidTimeout. O(kMaxSessions).
  void expire(rt::Nanos now);

  struct Pending {  // a transfer in progress, for reports at the end of a log
    const DataType* type;
    std::uint8_t source;
    std::uint8_t transfer_id;
    rt::Nanos started;
    std::size_t bytes;
  };
  // Calls fn(const Pending&) for each transfer in progress. O(kMaxSessions).
  template <typename F>
  void for_each_pending(F&& fn) const {
    for (const Session& s : sessions_)
      if (s.used && s.in_progress) fn(Pending{s.type, s.source, s.tid, s.started, s.len});
  }

  const RxStats& stats() const { return stats_; }
  std::size_t sessions_in_use() const;

 private:
  struct Session {
    bool used = false;
    bool in_progress = false;
    bool has_last = false;          // last_tid valid
    bool toggle = false;            // expected toggle of the next frame
    FrameKind kind = FrameKind::Message;
    std::uint8_t source = 0;
    std::uint8_t tid = 0;           // transfer in progress
    std::uint8_t last_tid = 0;      // last completed
    std::uint8_t priority = 0;
    std::uint16_t crc = 0;          // running CRC over the payload so far
    std::uint16_t crc_expected = 0;
    const DataType* type = nullptr;
    rt::Nanos started = 0;
    rt::Nanos touched = 0;
    std::size_t len = 0;
    std::uint8_t buf[kMaxPayload];
  };
  const DataType* find(std::uint16_t id) const;
  Session* session(FrameKind kind, std::uint8_t source, const DataType* type, rt::Nanos now, bool create);
  RxStatus reject(RxError e, RxError* err);

  std::span<const DataType* const> types_;
  Session sessions_[kMaxSessions];
  std::uint8_t single_[8];          // payload of a completed single-frame transfer
  RxStats stats_{};
};

struct TxStats {
  std::uint64_t transfers = 0;
  std::uint64_t frames = 0;
  std::uint64_t tx_incomplete = 0;    // transfers cut short because the bus refused a frame
  std::uint64_t refused = 0;          // transfers refused whole (bad length, no transfer-ID slot)
};

class Transmitter {
 public:
  static constexpr std::size_t kMaxTxTypes = 8;

  explicit Transmitter(std::uint8_t node_id = 0) : node_id_(node_id) {}
  void set_node_id(std::uint8_t id) { node_id_ = id; }
  std::uint8_t node_id() const { return node_id_; }

  // Sends one message transfer. The transfer ID of `type` advances (mod 32) whatever the bus
  // does. False if nothing or only part went out. O(len).
  bool publish(hal::CanBus& bus, const DataType& type, std::uint8_t priority, const std::uint8_t* payload,
               std::size_t len, rt::Nanos now, rt::Nanos deadline);
  // Splits a transfer into frames without a bus (the desk tool's encoder); returns the number of
  // frames written to `out` (0 when len exceeds kMaxPayloadTx or out is too small).
  static std::size_t make_frames(std::uint32_t can_id, std::uint64_t signature, std::uint8_t transfer_id,
                                 const std::uint8_t* payload, std::size_t len, std::span<hal::CanFrame> out);
  static constexpr std::size_t frames_for(std::size_t len) { return len <= 7 ? 1 : (len + 2 + 6) / 7; }

  // The transfer ID the next publish of this type will use.
  std::uint8_t next_transfer_id(std::uint16_t type_id) const;
  const TxStats& stats() const { return stats_; }

 private:
  struct Slot {
    std::uint16_t type_id;
    std::uint8_t tid;
  };
  std::uint8_t node_id_;
  rt::FixedVector<Slot, kMaxTxTypes> slots_;
  TxStats stats_{};
};

}  // namespace tape::fi::dronecan
