// The DroneCAN transport (see tape/fi/dronecan/transport.h).
#include "tape/fi/dronecan/transport.h"

#include <cstring>

namespace tape::fi::dronecan {

namespace {
// now − then without signed overflow (timestamps from logs or fuzzers can be anything).
rt::Nanos elapsed(rt::Nanos now, rt::Nanos then) {
  return static_cast<rt::Nanos>(static_cast<std::uint64_t>(now) - static_cast<std::uint64_t>(then));
}
}  // namespace

const char* to_string(RxError e) {
  switch (e) {
    case RxError::None: return "none";
    case RxError::EmptyFrame: return "empty frame (no tail byte)";
    case RxError::UnknownType: return "unknown data type";
    case RxError::ServiceFrame: return "service frame (not handled)";
    case RxError::AnonymousMulti: return "anonymous frame that is not a single-frame transfer";
    case RxError::MissedStart: return "frame without a start of transfer";
    case RxError::UnexpectedTid: return "unexpected transfer ID";
    case RxError::BadToggle: return "bad toggle";
    case RxError::TooLong: return "transfer too long";
    case RxError::TooShort: return "multi-frame transfer too short for its CRC";
    case RxError::BadCrc: return "bad transfer CRC";
    case RxError::NoSession: return "no free rx session";
  }
  return "?";
}

const DataType* Reassembler::find(std::uint16_t id) const {
  for (const DataType* t : types_)
    if (t->id == id) return t;
  return nullptr;
}

std::size_t Reassembler::sessions_in_use() const {
  std::size_t n = 0;
  for (const Session& s : sessions_) n += s.used;
  return n;
}

RxStatus Reassembler::reject(RxError e, RxError* err) {
  switch (e) {
    case RxError::EmptyFrame: ++stats_.empty; break;
    case RxError::UnknownType: ++stats_.unknown_type; break;
    case RxError::ServiceFrame: ++stats_.service; break;
    case RxError::AnonymousMulti: ++stats_.anonymous_multi; break;
    case RxError::MissedStart: ++stats_.missed_start; break;
    case RxError::UnexpectedTid: ++stats_.unexpected_tid; break;
    case RxError::BadToggle: ++stats_.bad_toggle; break;
    case RxError::TooLong: ++stats_.too_long; break;
    case RxError::TooShort: ++stats_.too_short; break;
    case RxError::BadCrc: ++stats_.bad_crc; break;
    case RxError::NoSession: ++stats_.no_session; break;
    case RxError::None: break;
  }
  if (err) *err = e;
  return RxStatus::Rejected;
}

Reassembler::Session* Reassembler::session(FrameKind kind, std::uint8_t source, const DataType* type,
                                           rt::Nanos now, bool create) {
  for (Session& s : sessions_)  // the common case: the session exists
    if (s.used && s.source == source && s.type == type && s.kind == kind) return &s;
  if (!create) return nullptr;
  Session* free_slot = nullptr;
  Session* lru = nullptr;
  for (Session& s : sessions_) {
    if (!s.used) {
      free_slot = &s;
      break;
    }
    const bool stalled = s.in_progress && elapsed(now, s.started) > kTransferTimeout;
    if ((!s.in_progress || stalled) && (!lru || elapsed(s.touched, lru->touched) < 0)) lru = &s;
  }
  Session* s = free_slot;
  if (!s && lru) {
    if (lru->in_progress) ++stats_.timeouts;
    ++stats_.sessions_evicted;
    s = lru;
  }
  if (!s) return nullptr;
  *s = Session{};
  s->used = true;
  s->kind = kind;
  s->source = source;
  s->type = type;
  s->touched = now;
  return s;
}

RxStatus Reassembler::accept(const hal::CanFrame& f, RxTransfer& out, RxError* err) {
  ++stats_.frames;
  if (err) *err = RxError::None;
  if (f.dlc == 0 || f.dlc > 8) return reject(RxError::EmptyFrame, err);
  const Tail tail = parse_tail(f.data[f.dlc - 1]);
  const std::uint8_t* p = f.data;
  const std::size_t plen = f.dlc - 1u;
  const CanId id = parse_id(f.id);
  if (id.kind == FrameKind::Service) return reject(RxError::ServiceFrame, err);
  if (id.kind == FrameKind::Anonymous) {
    // None of our types is ever sent anonymously; the ID carries only two bits of the type.
    return reject(tail.start && tail.end ? RxError::UnknownType : RxError::AnonymousMulti, err);
  }
  const DataType* type = find(id.type_id);
  if (!type) return reject(RxError::UnknownType, err);
  const std::size_t limit = type->max_bytes < kMaxPayload ? type->max_bytes : kMaxPayload;
  const rt::Nanos now = f.timestamp;

  auto fill = [&](const std::uint8_t* data, std::size_t len, rt::Nanos started, std::uint8_t tid) {
    out.type = type;
    out.kind = id.kind;
    out.source = id.source;
    out.priority = id.priority;
    out.transfer_id = tid;
    out.timestamp = started;
    out.last_timestamp = now;
    out.payload = data;
    out.len = len;
  };
  auto duplicate = [&](const Session& s) {
    return s.has_last && s.last_tid == tail.transfer_id && elapsed(now, s.touched) <= kTidTimeout;
  };
  auto abandon_in_progress = [&](Session& s) {
    if (!s.in_progress) return;
    if (elapsed(now, s.started) > kTransferTimeout)
      ++stats_.timeouts;
    else
      ++stats_.interrupted;
    s.in_progress = false;
  };

  if (tail.start) {
    if (tail.toggle) return reject(RxError::BadToggle, err);
    if (tail.end) {  // single frame
      if (plen > limit) return reject(RxError::TooLong, err);
      Session* s = session(id.kind, id.source, type, now, true);
      if (s) {  // without a session the transfer still counts; only duplicate detection is lost
        abandon_in_progress(*s);
        if (duplicate(*s)) return reject(RxError::UnexpectedTid, err);
        s->has_last = true;
        s->last_tid = tail.transfer_id;
        s->touched = now;
      }
      std::memcpy(single_, p, plen);
      fill(single_, plen, now, tail.transfer_id);
      ++stats_.transfers;
      return RxStatus::Complete;
    }
    Session* s = session(id.kind, id.source, type, now, true);
    if (!s) return reject(RxError::NoSession, err);
    abandon_in_progress(*s);
    if (duplicate(*s)) return reject(RxError::UnexpectedTid, err);
    if (plen < 2) return reject(RxError::TooShort, err);
    if (plen - 2 > limit) return reject(RxError::TooLong, err);
    s->crc_expected = static_cast<std::uint16_t>(p[0] | (p[1] << 8));
    s->crc = crc_add(crc_seed(type->signature), p + 2, plen - 2);
    std::memcpy(s->buf, p + 2, plen - 2);
    s->len = plen - 2;
    s->in_progress = true;
    s->tid = tail.transfer_id;
    s->toggle = true;
    s->priority = id.priority;
    s->started = now;
    s->touched = now;
    ++stats_.frames_pending;
    return RxStatus::Pending;
  }

  Session* s = session(id.kind, id.source, type, now, false);
  if (!s || !s->in_progress) return reject(RxError::MissedStart, err);
  if (elapsed(now, s->started) > kTransferTimeout) {
    ++stats_.timeouts;
    s->in_progress = false;
    return reject(RxError::MissedStart, err);
  }
  if (tail.transfer_id != s->tid) return reject(RxError::UnexpectedTid, err);
  if (tail.toggle != s->toggle) {
    s->in_progress = false;  // a frame is missing: the transfer cannot complete
    return reject(RxError::BadToggle, err);
  }
  if (s->len + plen > limit) {
    s->in_progress = false;
    return reject(RxError::TooLong, err);
  }
  std::memcpy(s->buf + s->len, p, plen);
  s->len += plen;
  s->crc = crc_add(s->crc, p, plen);
  s->toggle = !s->toggle;
  s->touched = now;
  if (!tail.end) {
    ++stats_.frames_pending;
    return RxStatus::Pending;
  }
  s->in_progress = false;
  if (s->crc != s->crc_expected) return reject(RxError::BadCrc, err);
  s->has_last = true;
  s->last_tid = s->tid;
  fill(s->buf, s->len, s->started, s->tid);
  out.priority = s->priority;
  ++stats_.transfers;
  ++stats_.multi_frame;
  return RxStatus::Complete;
}

void Reassembler::expire(rt::Nanos now) {
  for (Session& s : sessions_) {
    if (!s.used) continue;
    if (s.in_progress && elapsed(now, s.started) > kTransferTimeout) {
      ++stats_.timeouts;
      s.in_progress = false;
    }
    if (!s.in_progress && elapsed(now, s.touched) > kTidTimeout) s.used = false;
  }
}

// ---- transmit ----------------------------------------------------------------------------------

std::size_t Transmitter::make_frames(std::uint32_t can_id, std::uint64_t signature, std::uint8_t tid,
                                     const std::uint8_t* payload, std::size_t len, std::span<hal::CanFrame> out) {
  const std::size_t n = frames_for(len);
  if (len > kMaxTransferPayload || out.size() < n) return 0;
  if (n == 1) {
    hal::CanFrame& f = out[0];
    f = hal::CanFrame{};
    f.id = can_id;
    if (len) std::memcpy(f.data, payload, len);
    f.data[len] = make_tail(true, true, false, tid);
    f.dlc = static_cast<std::uint8_t>(len + 1);
    return 1;
  }
  const std::uint16_t crc = crc_add(crc_seed(signature), payload, len);
  // The stream is [crc lo, crc hi, payload…], cut into 7-byte pieces.
  auto at = [&](std::size_t i) -> std::uint8_t {
    if (i == 0) return static_cast<std::uint8_t>(crc & 0xFF);
    if (i == 1) return static_cast<std::uint8_t>(crc >> 8);
    return payload[i - 2];
  };
  const std::size_t total = len + 2;
  for (std::size_t k = 0; k < n; ++k) {
    hal::CanFrame& f = out[k];
    f = hal::CanFrame{};
    f.id = can_id;
    const std::size_t from = k * 7;
    const std::size_t chunk = total - from < 7 ? total - from : 7;
    for (std::size_t i = 0; i < chunk; ++i) f.data[i] = at(from + i);
    f.data[chunk] = make_tail(k == 0, k + 1 == n, (k & 1u) != 0, tid);
    f.dlc = static_cast<std::uint8_t>(chunk + 1);
  }
  return n;
}

std::uint8_t Transmitter::next_transfer_id(std::uint16_t type_id) const {
  for (const Slot& s : slots_)
    if (s.type_id == type_id) return s.tid;
  return 0;
}

bool Transmitter::publish(hal::CanBus& bus, const DataType& type, std::uint8_t priority, const std::uint8_t* payload,
                          std::size_t len, rt::Nanos now, rt::Nanos deadline) {
  Slot* slot = nullptr;
  for (Slot& s : slots_)
    if (s.type_id == type.id) slot = &s;
  if (!slot) slot = slots_.emplace_back(Slot{type.id, 0});
  constexpr std::size_t kMaxFrames = frames_for(128);
  if (!slot || len > 128) {
    ++stats_.refused;
    return false;
  }
  hal::CanFrame frames[kMaxFrames];
  const std::size_t n = make_frames(message_id(priority, type.id, node_id_), type.signature, slot->tid, payload,
                                    len, frames);
  slot->tid = static_cast<std::uint8_t>((slot->tid + 1) & 0x1F);
  for (std::size_t k = 0; k < n; ++k) {
    const hal::SendResult r = bus.send(frames[k], now, deadline);
    if (r != hal::SendResult::Sent && r != hal::SendResult::Queued) {
      if (k > 0) ++stats_.tx_incomplete;
      return false;
    }
    ++stats_.frames;
  }
  ++stats_.transfers;
  return true;
}

}  // namespace tape::fi::dronecan
