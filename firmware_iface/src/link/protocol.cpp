// The vehicle link's wire format (see tape/fi/link/protocol.h and VEHICLE_LINK.md).
#include "tape/fi/link/protocol.h"

#include <cmath>
#include <cstring>

namespace tape::fi::link {

namespace {

// Little-endian writer over a caller buffer whose size was checked by the caller.
class Put {
 public:
  explicit Put(std::uint8_t* p) : p_(p) {}
  void u8(std::uint8_t v) { *p_++ = v; }
  void u16(std::uint16_t v) {
    for (int i = 0; i < 2; ++i) *p_++ = static_cast<std::uint8_t>(v >> (8 * i));
  }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) *p_++ = static_cast<std::uint8_t>(v >> (8 * i));
  }
  void u64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) *p_++ = static_cast<std::uint8_t>(v >> (8 * i));
  }
  void i32(std::int32_t v) { u32(static_cast<std::uint32_t>(v)); }
  void i64(std::int64_t v) { u64(static_cast<std::uint64_t>(v)); }
  void f64(double v) {
    std::uint64_t b;
    std::memcpy(&b, &v, 8);
    u64(b);
  }
  void zeros(std::size_t n) {
    std::memset(p_, 0, n);
    p_ += n;
  }
  void bytes(const void* s, std::size_t n) {
    std::memcpy(p_, s, n);
    p_ += n;
  }

 private:
  std::uint8_t* p_;
};

// Little-endian reader over a payload whose size was checked by the caller; it notes reserved
// bytes that are not zero and doubles that are not finite.
class Get {
 public:
  explicit Get(const std::uint8_t* p) : p_(p) {}
  std::uint8_t u8() { return *p_++; }
  std::uint16_t u16() {
    std::uint16_t v = 0;
    for (int i = 0; i < 2; ++i) v = static_cast<std::uint16_t>(v | (std::uint16_t{*p_++} << (8 * i)));
    return v;
  }
  std::uint32_t u32() {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= std::uint32_t{*p_++} << (8 * i);
    return v;
  }
  std::uint64_t u64() {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= std::uint64_t{*p_++} << (8 * i);
    return v;
  }
  std::int32_t i32() { return static_cast<std::int32_t>(u32()); }
  std::int64_t i64() { return static_cast<std::int64_t>(u64()); }
  double f64() {
    const std::uint64_t b = u64();
    double v;
    std::memcpy(&v, &b, 8);
    if (!std::isfinite(v)) bad_ = true;
    return v;
  }
  void reserved(std::size_t n) {
    for (std::size_t i = 0; i < n; ++i)
      if (*p_++ != 0) bad_ = true;
  }
  void bytes(void* d, std::size_t n) {
    std::memcpy(d, p_, n);
    p_ += n;
  }
  bool bad() const { return bad_; }
  void flag_bad() { bad_ = true; }

 private:
  const std::uint8_t* p_;
  bool bad_ = false;
};

void header(Put& w, MsgType t, std::uint32_t seq, std::size_t payload) {
  w.u32(kMagic);
  w.u8(kVersion);
  w.u8(static_cast<std::uint8_t>(t));
  w.u16(0);
  w.u32(seq);
  w.u32(static_cast<std::uint32_t>(payload));
}

DecodeError value_check(const Get& r) { return r.bad() ? DecodeError::kBadValue : DecodeError::kOk; }

// A fixed-length string field: NUL-terminated inside its length.
bool read_string(Get& r, char* out, std::size_t len) {
  r.bytes(out, len);
  return std::memchr(out, '\0', len) != nullptr;
}

void write_string(Put& w, const char* s, std::size_t len) {
  const std::size_t n = strnlen(s, len - 1);
  w.bytes(s, n);
  w.zeros(len - n);
}

}  // namespace

const char* to_string(MsgType t) {
  switch (t) {
    case MsgType::kHello: return "hello";
    case MsgType::kHelloAck: return "hello_ack";
    case MsgType::kPose: return "pose";
    case MsgType::kMapChanges: return "map_changes";
    case MsgType::kOutput: return "output";
    case MsgType::kHistRequest: return "hist_request";
    case MsgType::kHist: return "hist";
    case MsgType::kBye: return "bye";
    case MsgType::kByeAck: return "bye_ack";
  }
  return "?";
}

const char* to_string(DecodeError e) {
  switch (e) {
    case DecodeError::kOk: return "ok";
    case DecodeError::kShort: return "short";
    case DecodeError::kBadMagic: return "magic";
    case DecodeError::kBadVersion: return "version";
    case DecodeError::kBadLength: return "length";
    case DecodeError::kBadType: return "type";
    case DecodeError::kBadCount: return "count";
    case DecodeError::kBadValue: return "value";
  }
  return "?";
}

DecodeError decode_header(const std::uint8_t* d, std::size_t n, Header* h) {
  if (n < kHeaderSize) return DecodeError::kShort;
  Get r(d);
  if (r.u32() != kMagic) return DecodeError::kBadMagic;
  h->version = r.u8();
  const std::uint8_t type = r.u8();
  h->flags = r.u16();
  h->seq = r.u32();
  h->payload = r.u32();
  if (h->version != kVersion) return DecodeError::kBadVersion;
  if (h->payload != n - kHeaderSize) return DecodeError::kBadLength;
  if (type == 0 || type > kMaxMsgType) return DecodeError::kBadType;
  h->type = static_cast<MsgType>(type);
  if (h->flags != 0) return DecodeError::kBadValue;
  return DecodeError::kOk;
}

// --- Hello -------------------------------------------------------------------------------------

std::size_t encode(const Hello& m, std::uint32_t seq, std::uint8_t* buf, std::size_t cap) {
  const std::size_t size = kHeaderSize + kHelloPayload;
  if (cap < size) return 0;
  Put w(buf);
  header(w, MsgType::kHello, seq, kHelloPayload);
  w.u16(m.version_min);
  w.u16(m.version_max);
  w.u8(m.mode);
  w.u8(m.mission.planner_kind);
  w.u16(0);
  for (double v : m.mission.volume_lo) w.f64(v);
  for (double v : m.mission.volume_hi) w.f64(v);
  w.f64(m.mission.resolution);
  w.f64(m.mission.robot_radius);
  for (double v : m.mission.home) w.f64(v);
  w.f64(m.mission.l_max);
  for (double v : m.mission.k) w.f64(v);
  w.u64(m.mission.seed);
  w.f64(m.mission.tether_reserve);
  w.u32(m.mission.max_sorties);
  w.u32(0);
  return size;
}

DecodeError decode(const std::uint8_t* p, std::size_t n, Hello* m) {
  if (n != kHelloPayload) return DecodeError::kBadLength;
  Get r(p);
  m->version_min = r.u16();
  m->version_max = r.u16();
  m->mode = r.u8();
  m->mission.planner_kind = r.u8();
  r.reserved(2);
  for (double& v : m->mission.volume_lo) v = r.f64();
  for (double& v : m->mission.volume_hi) v = r.f64();
  m->mission.resolution = r.f64();
  m->mission.robot_radius = r.f64();
  for (double& v : m->mission.home) v = r.f64();
  m->mission.l_max = r.f64();
  for (double& v : m->mission.k) v = r.f64();
  m->mission.seed = r.u64();
  m->mission.tether_reserve = r.f64();
  m->mission.max_sorties = r.u32();
  r.reserved(4);
  if ((m->mode & ~(kModeLockstep | kModeCheckMission)) != 0) r.flag_bad();
  if (m->version_min > m->version_max) r.flag_bad();
  if (m->mission.planner_kind > 6) r.flag_bad();
  return value_check(r);
}

// --- HelloAck ----------------------------------------------------------------------------------

std::size_t encode(const HelloAck& m, std::uint32_t seq, std::uint8_t* buf, std::size_t cap) {
  const std::size_t size = kHeaderSize + kHelloAckPayload;
  if (cap < size) return 0;
  Put w(buf);
  header(w, MsgType::kHelloAck, seq, kHelloAckPayload);
  w.u16(m.version);
  w.u8(static_cast<std::uint8_t>(m.status));
  w.u8(0);
  w.u32(m.session);
  write_string(w, m.reason, kReasonLen);
  write_string(w, m.software, kSoftwareLen);
  return size;
}

DecodeError decode(const std::uint8_t* p, std::size_t n, HelloAck* m) {
  if (n != kHelloAckPayload) return DecodeError::kBadLength;
  Get r(p);
  m->version = r.u16();
  const std::uint8_t st = r.u8();
  r.reserved(1);
  m->session = r.u32();
  if (!read_string(r, m->reason, kReasonLen) || !read_string(r, m->software, kSoftwareLen)) r.flag_bad();
  if (st > kMaxHelloStatus) r.flag_bad();
  m->status = static_cast<HelloStatus>(st);
  return value_check(r);
}

// --- Pose --------------------------------------------------------------------------------------

std::size_t encode(const Pose& m, std::uint32_t seq, std::uint8_t* buf, std::size_t cap) {
  const std::size_t size = kHeaderSize + kPosePayload;
  if (cap < size) return 0;
  Put w(buf);
  header(w, MsgType::kPose, seq, kPosePayload);
  w.i64(m.time_ns);
  for (double v : m.position) w.f64(v);
  w.u8(static_cast<std::uint8_t>(m.step));
  w.zeros(3);
  w.u32(m.step_seq);
  w.u64(m.changes_total);
  return size;
}

DecodeError decode(const std::uint8_t* p, std::size_t n, Pose* m) {
  if (n != kPosePayload) return DecodeError::kBadLength;
  Get r(p);
  m->time_ns = r.i64();
  for (double& v : m->position) v = r.f64();
  const std::uint8_t step = r.u8();
  r.reserved(3);
  m->step_seq = r.u32();
  m->changes_total = r.u64();
  if (step > 2 || m->time_ns < 0) r.flag_bad();
  m->step = static_cast<Step>(step);
  return value_check(r);
}

// --- MapChanges --------------------------------------------------------------------------------

std::size_t encode(const MapChanges& m, const planner::VoxelChange* changes, std::uint32_t seq,
                   std::uint8_t* buf, std::size_t cap) {
  if (m.count > kMaxChangesPerBatch) return 0;
  const std::size_t size = map_changes_size(m.count);
  if (cap < size) return 0;
  Put w(buf);
  header(w, MsgType::kMapChanges, seq, size - kHeaderSize);
  w.u64(m.first_index);
  w.u16(m.count);
  w.zeros(6);
  for (std::size_t i = 0; i < m.count; ++i) {
    w.i32(changes[i].x);
    w.i32(changes[i].y);
    w.i32(changes[i].z);
    w.u8(static_cast<std::uint8_t>(changes[i].state));
  }
  return size;
}

DecodeError decode(const std::uint8_t* p, std::size_t n, MapChanges* m, planner::VoxelChange* out,
                   std::size_t out_cap) {
  if (n < kMapChangesFixed) return DecodeError::kBadLength;
  Get r(p);
  m->first_index = r.u64();
  m->count = r.u16();
  r.reserved(6);
  if (m->count > kMaxChangesPerBatch || m->count > out_cap) return DecodeError::kBadCount;
  if (n != kMapChangesFixed + kChangeBytes * m->count) return DecodeError::kBadLength;
  for (std::size_t i = 0; i < m->count; ++i) {
    planner::VoxelChange& c = out[i];
    c.x = r.i32();
    c.y = r.i32();
    c.z = r.i32();
    const std::uint8_t s = r.u8();
    if (s > 2) r.flag_bad();
    c.state = static_cast<planner::Occupancy>(s);
  }
  return value_check(r);
}

// --- Output ------------------------------------------------------------------------------------

std::size_t encode(const Output& m, std::uint32_t seq, std::uint8_t* buf, std::size_t cap) {
  if (m.setpoint_count > kMaxSetpoints) return 0;
  const std::size_t size = output_size(m.setpoint_count);
  if (cap < size) return 0;
  Put w(buf);
  header(w, MsgType::kOutput, seq, size - kHeaderSize);
  w.u32(m.step_seq);
  w.u8(static_cast<std::uint8_t>(m.status));
  w.u8(static_cast<std::uint8_t>(m.cycle));
  w.u8(m.state);
  w.u8(m.reason);
  w.u8(m.chosen);
  w.u8(static_cast<std::uint8_t>((m.replanned ? 1 : 0) | (m.have_goal ? 2 : 0)));
  w.u8(m.device);
  w.u8(m.health_action);
  w.u32(m.health_reasons);
  w.i64(m.time_ns);
  w.u64(m.changes_received);
  w.u64(m.changes_consumed);
  for (double v : m.goal) w.f64(v);
  w.f64(m.tether_length);
  w.f64(m.tether_max);
  w.u32(m.contacts);
  w.u32(m.clusters);
  w.f64(m.tour_length);
  w.f64(m.spool_paid_out);
  w.f64(m.spool_tension);
  const Diagnostics& d = m.diag;
  w.u64(d.local_cycles);
  w.u64(d.global_cycles);
  w.u64(d.replans);
  w.u64(d.plan_failures);
  w.u64(d.retrace_fallbacks);
  w.u64(d.goals_set_aside);
  w.u64(d.goals_not_cleared);
  w.u64(d.goals_beyond_tether);
  w.u64(d.way_home_overflows);
  for (std::uint64_t v : d.option_chosen) w.u64(v);
  w.u64(d.map_changes);
  w.u64(d.setpoints_truncated);
  w.u64(d.sorties);
  w.u64(d.goals_unreachable);
  w.u64(d.predictions);
  w.u64(d.predictions_shared);
  w.u64(d.predictions_pruned);
  w.u64(d.tight_retraces);
  w.u64(d.frontier_capped_cycles);
  w.u32(d.clusters_dropped_max);
  w.u32(d.frontier_overflow_max);
  w.u32(d.contacts_max);
  w.u64(d.margin_starts);
  w.u64(d.stand_ins);
  w.u16(m.setpoint_count);
  w.u16(0);
  for (std::size_t i = 0; i < m.setpoint_count; ++i)
    for (double v : m.setpoints[i]) w.f64(v);
  return size;
}

DecodeError decode(const std::uint8_t* p, std::size_t n, Output* m) {
  if (n < kOutputFixed) return DecodeError::kBadLength;
  Get r(p);
  m->step_seq = r.u32();
  const std::uint8_t status = r.u8(), cycle = r.u8();
  m->state = r.u8();
  m->reason = r.u8();
  m->chosen = r.u8();
  const std::uint8_t flags = r.u8();
  m->device = r.u8();
  m->health_action = r.u8();
  m->health_reasons = r.u32();
  m->time_ns = r.i64();
  m->changes_received = r.u64();
  m->changes_consumed = r.u64();
  for (double& v : m->goal) v = r.f64();
  m->tether_length = r.f64();
  m->tether_max = r.f64();
  m->contacts = r.u32();
  m->clusters = r.u32();
  m->tour_length = r.f64();
  m->spool_paid_out = r.f64();
  m->spool_tension = r.f64();
  Diagnostics& d = m->diag;
  d.local_cycles = r.u64();
  d.global_cycles = r.u64();
  d.replans = r.u64();
  d.plan_failures = r.u64();
  d.retrace_fallbacks = r.u64();
  d.goals_set_aside = r.u64();
  d.goals_not_cleared = r.u64();
  d.goals_beyond_tether = r.u64();
  d.way_home_overflows = r.u64();
  for (std::uint64_t& v : d.option_chosen) v = r.u64();
  d.map_changes = r.u64();
  d.setpoints_truncated = r.u64();
  d.sorties = r.u64();
  d.goals_unreachable = r.u64();
  d.predictions = r.u64();
  d.predictions_shared = r.u64();
  d.predictions_pruned = r.u64();
  d.tight_retraces = r.u64();
  d.frontier_capped_cycles = r.u64();
  d.clusters_dropped_max = r.u32();
  d.frontier_overflow_max = r.u32();
  d.contacts_max = r.u32();
  d.margin_starts = r.u64();
  d.stand_ins = r.u64();
  m->setpoint_count = r.u16();
  r.reserved(2);
  if (m->setpoint_count > kMaxSetpoints) return DecodeError::kBadCount;
  if (n != kOutputFixed + 24 * std::size_t{m->setpoint_count}) return DecodeError::kBadLength;
  for (std::size_t i = 0; i < m->setpoint_count; ++i)
    for (double& v : m->setpoints[i]) v = r.f64();
  if (status > kMaxOutputStatus || cycle > 2 || m->state > 3 || m->reason > 4 || m->chosen > 4 ||
      (flags & ~3u) != 0 || m->device > 2 || m->health_action > 2 ||
      m->changes_consumed > m->changes_received)
    r.flag_bad();
  m->status = static_cast<OutputStatus>(status);
  m->cycle = static_cast<Step>(cycle);
  m->replanned = (flags & 1) != 0;
  m->have_goal = (flags & 2) != 0;
  return value_check(r);
}

// --- HistRequest, Hist -------------------------------------------------------------------------

std::size_t encode(const HistRequest& m, std::uint32_t seq, std::uint8_t* buf, std::size_t cap) {
  const std::size_t size = kHeaderSize + kHistRequestPayload;
  if (cap < size) return 0;
  Put w(buf);
  header(w, MsgType::kHistRequest, seq, kHistRequestPayload);
  w.u8(m.what);
  w.zeros(7);
  return size;
}

DecodeError decode(const std::uint8_t* p, std::size_t n, HistRequest* m) {
  if (n != kHistRequestPayload) return DecodeError::kBadLength;
  Get r(p);
  m->what = r.u8();
  r.reserved(7);
  if (m->what == 0 || (m->what & ~(kHistWriteFile | kHistReply)) != 0) r.flag_bad();
  return value_check(r);
}

std::size_t encode(const Hist& m, const char* json, std::uint32_t seq, std::uint8_t* buf,
                   std::size_t cap) {
  if (m.length > kMaxHistJson) return 0;
  const std::size_t size = kHeaderSize + kHistFixed + m.length;
  if (cap < size) return 0;
  Put w(buf);
  header(w, MsgType::kHist, seq, size - kHeaderSize);
  w.u32(m.request_seq);
  w.u8(static_cast<std::uint8_t>((m.truncated ? 1 : 0) | (m.file_written ? 2 : 0)));
  w.zeros(3);
  w.u32(m.length);
  w.bytes(json, m.length);
  return size;
}

DecodeError decode(const std::uint8_t* p, std::size_t n, Hist* m, const char** json) {
  if (n < kHistFixed) return DecodeError::kBadLength;
  Get r(p);
  m->request_seq = r.u32();
  const std::uint8_t flags = r.u8();
  r.reserved(3);
  m->length = r.u32();
  if (m->length > kMaxHistJson) return DecodeError::kBadCount;
  if (n != kHistFixed + m->length) return DecodeError::kBadLength;
  if ((flags & ~3u) != 0) r.flag_bad();
  m->truncated = (flags & 1) != 0;
  m->file_written = (flags & 2) != 0;
  *json = reinterpret_cast<const char*>(p + kHistFixed);
  return value_check(r);
}

// --- Bye, ByeAck -------------------------------------------------------------------------------

std::size_t encode(const Bye& m, std::uint32_t seq, std::uint8_t* buf, std::size_t cap) {
  const std::size_t size = kHeaderSize + kByePayload;
  if (cap < size) return 0;
  Put w(buf);
  header(w, MsgType::kBye, seq, kByePayload);
  w.u8(m.reason);
  w.zeros(7);
  return size;
}

DecodeError decode(const std::uint8_t* p, std::size_t n, Bye* m) {
  if (n != kByePayload) return DecodeError::kBadLength;
  Get r(p);
  m->reason = r.u8();
  r.reserved(7);
  return value_check(r);
}

std::size_t encode(const ByeAck& m, std::uint32_t seq, std::uint8_t* buf, std::size_t cap) {
  const std::size_t size = kHeaderSize + kByeAckPayload;
  if (cap < size) return 0;
  Put w(buf);
  header(w, MsgType::kByeAck, seq, kByeAckPayload);
  w.u64(m.rx);
  w.u64(m.rx_dropped);
  w.u64(m.changes_received);
  w.u64(m.steps);
  w.u64(m.step_repeats);
  return size;
}

DecodeError decode(const std::uint8_t* p, std::size_t n, ByeAck* m) {
  if (n != kByeAckPayload) return DecodeError::kBadLength;
  Get r(p);
  m->rx = r.u64();
  m->rx_dropped = r.u64();
  m->changes_received = r.u64();
  m->steps = r.u64();
  m->step_repeats = r.u64();
  return DecodeError::kOk;
}

}  // namespace tape::fi::link
