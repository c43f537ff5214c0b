// tape-fc's core (see tape/fi/fc/core.h).
#include "tape/fi/fc/core.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstdarg>
#include <cstdio>
#include <cstring>

#include "tape/rt/json_writer.h"

namespace tape::fi::fc {

using link::DecodeError;
using link::OutputStatus;
using link::Step;

struct FlightCore::Snapshot {
  rt::TaskStats rows[kRows];
  LinkStats link;
  CanBrief can;
  PlannerBrief planner;
  std::uint64_t planner_tx = 0, planner_tx_errors = 0;
};

namespace {

constexpr rt::Nanos kSessionTakeover = 5 * rt::kSecond;  // a silent session may be taken over
constexpr int kRxBudget = 512;                           // datagrams per link cycle

const char* arch() {
#if defined(__aarch64__)
  return "aarch64";
#elif defined(__x86_64__)
  return "x86_64";
#elif defined(__arm__)
  return "arm";
#else
  return "unknown";
#endif
}

std::uint8_t device_of(SafeAction a) {
  switch (a) {
    case SafeAction::None: return static_cast<std::uint8_t>(planner::DeviceRequest::kNone);
    case SafeAction::Hold: return static_cast<std::uint8_t>(planner::DeviceRequest::kHold);
    case SafeAction::ReturnHome: return static_cast<std::uint8_t>(planner::DeviceRequest::kReturnHome);
  }
  return 0;
}

// "udp 127.0.0.1:40000", "unix @00012" (an autobound name) or "unix /path".
void describe_peer(const link::PeerAddr& p, char* out, std::size_t n) {
  if (p.len >= sizeof(sockaddr_in) && reinterpret_cast<const sockaddr*>(p.bytes)->sa_family == AF_INET) {
    sockaddr_in in;
    std::memcpy(&in, p.bytes, sizeof in);
    char ip[INET_ADDRSTRLEN] = "?";
    inet_ntop(AF_INET, &in.sin_addr, ip, sizeof ip);
    std::snprintf(out, n, "udp %s:%u", ip, static_cast<unsigned>(ntohs(in.sin_port)));
    return;
  }
  if (p.len > offsetof(sockaddr_un, sun_path) && reinterpret_cast<const sockaddr*>(p.bytes)->sa_family == AF_UNIX) {
    const char* path = reinterpret_cast<const char*>(p.bytes) + offsetof(sockaddr_un, sun_path);
    const std::size_t len = p.len - offsetof(sockaddr_un, sun_path);
    if (path[0] == '\0') {
      std::snprintf(out, n, "unix @%.*s", static_cast<int>(len > 1 ? len - 1 : 0), path + 1);
    } else {
      std::snprintf(out, n, "unix %.*s", static_cast<int>(strnlen(path, len)), path);
    }
    return;
  }
  std::snprintf(out, n, "(unnamed peer)");
}

void write_row(rt::JsonWriter& w, std::size_t i, const rt::TaskStats& s) {
  const FcTask& t = kTasks[i];
  w.begin_object()
      .field("name", t.name)
      .field("thread", to_string(t.thread))
      .field("period_ns", t.period)
      .field("priority", t.priority)
      .field("cpu", t.cpu)
      .field("deadline_ns", t.deadline)
      .field("cycles", s.cycles())
      .field("deadline_misses", s.deadline_misses())
      .field("skipped_releases", s.skipped_releases());
  w.key("lateness");
  s.lateness().write_json(w);
  w.key("runtime");
  s.runtime().write_json(w);
  w.key("phases").begin_object();
  for (int p = 0; p < s.phase_count(); ++p) {
    w.key(s.phase_name(p));
    s.phase(p).write_json(w);
  }
  w.end_object().end_object();
}

}  // namespace

const char* to_string(FcThread t) {
  switch (t) {
    case FcThread::kCan: return "can";
    case FcThread::kPlanner: return "planner";
    case FcThread::kLink: return "link";
    case FcThread::kTelemetry: return "telemetry";
  }
  return "?";
}

std::uint64_t LinkStats::dropped() const {
  std::uint64_t n = no_session + unexpected;
  for (int i = 1; i < link::kDecodeErrors; ++i) n += bad[i];
  return n;
}

void FlightCore::log(const char* fmt, ...) {
  char buf[512];
  int n = std::snprintf(buf, sizeof buf, "tape-fc: ");
  va_list ap;
  va_start(ap, fmt);
  const int m = std::vsnprintf(buf + n, sizeof buf - static_cast<std::size_t>(n) - 1, fmt, ap);
  va_end(ap);
  n += m < 0 ? 0 : m;
  if (n > static_cast<int>(sizeof buf) - 2) n = static_cast<int>(sizeof buf) - 2;
  buf[n++] = '\n';
  // write(2): no stdio buffer, nothing allocated, lines from different threads do not interleave.
  const ssize_t rc = ::write(2, buf, static_cast<std::size_t>(n));
  (void)rc;
}

void FlightCore::memory_kb(std::uint64_t* rss, std::uint64_t* hwm) {
  *rss = *hwm = 0;
  const int fd = ::open("/proc/self/status", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return;
  char buf[4096];
  const ssize_t n = ::read(fd, buf, sizeof buf - 1);
  ::close(fd);
  if (n <= 0) return;
  buf[n] = '\0';
  auto field = [&](const char* key) -> std::uint64_t {
    const char* p = std::strstr(buf, key);
    if (!p) return 0;
    p += std::strlen(key);
    std::uint64_t v = 0;
    while (*p == ' ' || *p == '\t') ++p;
    while (*p >= '0' && *p <= '9') v = v * 10 + static_cast<std::uint64_t>(*p++ - '0');
    return v;
  };
  *rss = field("VmRSS:");
  *hwm = field("VmHWM:");
}

FlightCore::FlightCore() = default;
FlightCore::~FlightCore() = default;

bool FlightCore::init(const FcConfig& config, hal::CanBus* bus, std::string* error) {
  const std::string bad = check_config(config);
  if (!bad.empty()) {
    *error = config.source + ": " + bad;
    return false;
  }
  config_ = config;
  limits_ = explorer_limits(config);
  mission_ = explorer_config(config);
  planner::Explorer::plan(plan_, limits_);
  if (plan_.overflowed()) {
    *error = "planner: the memory plan has too many pieces";
    return false;
  }
  block_ = rt::MemoryBlock::allocate(plan_.total_bytes());
  if (!block_.data()) {
    *error = "planner: cannot allocate " + std::to_string(plan_.total_bytes() >> 20) + " MiB for the planner";
    return false;
  }
  rt::Carver carver(plan_, block_);
  explorer_ = std::make_unique<planner::Explorer>();
  if (!explorer_->init(carver, limits_) || !carver.complete()) {
    *error = std::string("planner: cannot set up the planner (") + carver.error() + ")";
    return false;
  }
  queue_ = std::make_unique<planner::MapChangeQueue>();
  snap_ = std::make_unique<Snapshot>();
  if (bus) {
    CanNodeConfig cc;
    cc.node_id = static_cast<std::uint8_t>(config.node_id);
    cc.spool.node_id = static_cast<std::uint8_t>(config.spool_node);
    cc.escs.count = static_cast<std::uint8_t>(config.esc_count);
    for (int i = 0; i < config.esc_count; ++i) cc.escs.node_ids[i] = static_cast<std::uint8_t>(config.esc_nodes[i]);
    can_ = std::make_unique<CanNode>(*bus, cc);
  }
  for (std::size_t i = 0; i < kRows; ++i) stats_[i].configure(kTasks[i].name, kTasks[i].period, kTasks[i].deadline);
  static const char* kGlobalPhases[] = {"map", "frontier", "costs", "tsp"};
  static const char* kLocalPhases[] = {"tether", "follow", "plan"};
  for (const char* p : kGlobalPhases) stats_[kRowGlobal].add_phase(p);
  for (const char* p : kLocalPhases) stats_[kRowLocal].add_phase(p);
  if (config_.link_mode == LinkMode::kLockstep) active_[static_cast<int>(FcThread::kPlanner)] = false;
  if (!can_) active_[static_cast<int>(FcThread::kCan)] = false;
  start_mission();
  started_ = rt::monotonic_now();
  return true;
}

void FlightCore::start_mission() {
  planner::VoxelChange c;
  while (queue_->try_pop(c)) {
  }
  explorer_->start(config_.home, mission_);
  model_length_.store(0.0, std::memory_order_relaxed);
  planner_brief_ = PlannerBrief{};
  last_clusters_ = 0;
  last_tour_ = 0;
}

FcThread FlightCore::owner(FcRow r) const {
  if ((r == kRowGlobal || r == kRowLocal) && config_.link_mode == LinkMode::kLockstep) return FcThread::kLink;
  const FcThread t = kTasks[r].thread;
  return active_[static_cast<int>(t)] ? t : FcThread::kTelemetry;
}

void FlightCore::take_snapshot(FcThread t) {
  Snapshot& s = *snap_;
  for (std::size_t r = 0; r < kRows; ++r)
    if (owner(static_cast<FcRow>(r)) == t) s.rows[r] = stats_[r];
  const FcThread planner_owner = owner(kRowGlobal);
  if (t == planner_owner) {
    s.planner = planner_brief_;
    s.planner_tx = planner_tx_count_.load(std::memory_order_relaxed);
    s.planner_tx_errors = planner_tx_errors_.load(std::memory_order_relaxed);
  }
  if (t == (active_[static_cast<int>(FcThread::kLink)] ? FcThread::kLink : FcThread::kTelemetry)) s.link = link_;
  if (t == (can_ && active_[static_cast<int>(FcThread::kCan)] ? FcThread::kCan : FcThread::kTelemetry)) s.can = can_own_;
}

void FlightCore::run(FcRow row, const rt::Tick& t) {
  const FcThread th = kTasks[row].thread;
  const int ti = static_cast<int>(th);
  const std::uint64_t req = requested_.load(std::memory_order_acquire);
  if (req > done_[ti].load(std::memory_order_relaxed)) {
    take_snapshot(th);
    done_[ti].store(req, std::memory_order_release);
  }
  const rt::Nanos start = rt::monotonic_now();
  switch (row) {
    case kRowCan: can_row(t); break;
    case kRowGlobal:
    case kRowLocal: planner_row(row, t); return;  // the cycles time themselves
    case kRowLink: link_row(t); break;
    case kRowTelemetry: telemetry_row(t); break;
    case kRows: return;
  }
  stats_[row].record_cycle(t.now - t.release, rt::monotonic_now() - start);
}

// --- CAN ---------------------------------------------------------------------------------------

void FlightCore::can_row(const rt::Tick& t) {
  if (!can_) return;
  if (ack_return_home_.exchange(false, std::memory_order_relaxed)) can_->acknowledge_return_home();
  const DeviceHealth& h = can_->step(t.now, model_length_.load(std::memory_order_relaxed));
  device_.store(device_of(h.action), std::memory_order_relaxed);
  if (h.action != last_action_) {
    // Transitions only (rare): what the devices ask of the mission, and why.
    char why[160] = "";
    std::size_t at = 0;
    for (std::uint32_t bit = 1; bit && at + 24 < sizeof why; bit <<= 1)
      if ((h.cause & bit) && health::name(bit))
        at += static_cast<std::size_t>(std::snprintf(why + at, sizeof why - at, "%s%s", at ? "," : "", health::name(bit)));
    log("devices: %s%s%s%s (spool paid out %.2f m, model %.2f m)", to_string(h.action), at ? " (" : "", why,
        at ? ")" : "", can_->spool().paid_out, model_length_.load(std::memory_order_relaxed));
    last_action_ = h.action;
  }
  CanBrief& b = can_own_;
  const SpoolState& sp = can_->spool();
  b.action = static_cast<std::uint8_t>(h.action);
  b.reasons = h.reasons;
  b.cause = h.cause;
  b.paid_out = sp.paid_out;
  b.tension = sp.tension;
  b.spool_status = sp.have_status && !sp.stale;
  b.spool_holding = sp.holding;
  b.spool_commands = sp.commands;
  b.spool_statuses = sp.statuses;
  b.frames = can_->stats().frames;
  b.node_status_sent = can_->stats().node_status_sent;
  b.holds = h.holds;
  b.return_homes = h.return_homes;
  std::uint32_t online = can_->nodes().online(static_cast<std::uint8_t>(config_.spool_node), t.now) ? 1 : 0;
  for (int i = 0; i < config_.esc_count; ++i)
    if (can_->nodes().online(static_cast<std::uint8_t>(config_.esc_nodes[i]), t.now)) ++online;
  b.nodes_online = online;
  can_brief_.write(b);
}

// --- Planner -----------------------------------------------------------------------------------

void FlightCore::global_cycle(rt::Nanos now, const planner::Vec3& pos, std::int64_t late) {
  can_brief_.read(planner_can_);
  planner::PlannerInput in;
  in.now = now;
  in.position = pos;
  in.changes = queue_.get();
  in.device = static_cast<planner::DeviceRequest>(device_.load(std::memory_order_relaxed));
  global_phases_.begin();
  const rt::Nanos a = rt::monotonic_now();
  const planner::GlobalOutput& g = explorer_->global_cycle(in, global_phases_.probe());
  stats_[kRowGlobal].record_cycle(late, rt::monotonic_now() - a);
  last_clusters_ = g.clusters;
  last_tour_ = g.tour_length;
  planner_brief_.global_cycles = explorer_->diagnostics().global_cycles;
  planner_brief_.map_changes = explorer_->diagnostics().map_changes;
  planner_brief_.frontier_capped_cycles = explorer_->diagnostics().frontier_capped_cycles;
  planner_brief_.clusters_dropped_max = explorer_->diagnostics().clusters_dropped_max;
  planner_brief_.frontier_overflow_max = explorer_->diagnostics().frontier_overflow_max;
}

void FlightCore::local_cycle(rt::Nanos now, const planner::Vec3& pos, std::int64_t late) {
  can_brief_.read(planner_can_);
  planner::PlannerInput in;
  in.now = now;
  in.position = pos;
  in.device = static_cast<planner::DeviceRequest>(device_.load(std::memory_order_relaxed));
  local_phases_.begin();
  const rt::Nanos a = rt::monotonic_now();
  const planner::PlannerOutput& out = explorer_->local_cycle(in, local_phases_.probe());
  stats_[kRowLocal].record_cycle(late, rt::monotonic_now() - a);
  model_length_.store(out.tether_length, std::memory_order_relaxed);
  if (out.state == planner::MissionState::kReturnHome && out.reason == planner::ReturnReason::kDevice)
    ack_return_home_.store(true, std::memory_order_relaxed);
  PlannerBrief& b = planner_brief_;
  b.state = static_cast<std::uint8_t>(out.state);
  b.reason = static_cast<std::uint8_t>(out.reason);
  b.tether_length = out.tether_length;
  b.tether_max = out.tether_max;
  b.contacts = out.contacts;
  b.local_cycles = explorer_->diagnostics().local_cycles;
  b.replans = explorer_->diagnostics().replans;
  b.x = pos.x();
  b.y = pos.y();
  b.z = pos.z();
}

void FlightCore::fill_output(link::Output& o, Step cycle, std::uint32_t step_seq, rt::Nanos now) {
  const planner::PlannerOutput& p = explorer_->output();
  const planner::ExplorerDiagnostics& d = explorer_->diagnostics();
  o.step_seq = step_seq;
  o.status = OutputStatus::kOk;
  o.cycle = cycle;
  o.state = static_cast<std::uint8_t>(p.state);
  o.reason = static_cast<std::uint8_t>(p.reason);
  o.chosen = static_cast<std::uint8_t>(p.chosen);
  o.replanned = p.replanned;
  o.have_goal = p.have_goal;
  o.device = device_.load(std::memory_order_relaxed);
  o.health_action = planner_can_.action;
  o.health_reasons = planner_can_.reasons;
  o.time_ns = now;
  const std::uint64_t recv = received_.load(std::memory_order_relaxed);
  const std::uint64_t consumed = changes_consumed() - session_base_.load(std::memory_order_relaxed);
  o.changes_received = recv;
  o.changes_consumed = consumed < recv ? consumed : recv;
  for (int i = 0; i < 3; ++i) o.goal[i] = p.goal[i];
  o.tether_length = p.tether_length;
  o.tether_max = p.tether_max;
  o.contacts = p.contacts;
  o.clusters = last_clusters_;
  o.tour_length = last_tour_;
  o.spool_paid_out = planner_can_.paid_out;
  o.spool_tension = planner_can_.tension;
  link::Diagnostics& w = o.diag;
  w.local_cycles = d.local_cycles;
  w.global_cycles = d.global_cycles;
  w.replans = d.replans;
  w.plan_failures = d.plan_failures;
  w.retrace_fallbacks = d.retrace_fallbacks;
  w.goals_set_aside = d.goals_set_aside;
  w.goals_not_cleared = d.goals_not_cleared;
  w.goals_beyond_tether = d.goals_beyond_tether;
  w.way_home_overflows = d.way_home_overflows;
  w.sorties = d.sorties;
  for (int i = 0; i < 5; ++i) w.option_chosen[i] = d.option_chosen[i];
  w.map_changes = d.map_changes;
  w.setpoints_truncated = d.setpoints_truncated;
  w.goals_unreachable = d.goals_unreachable;
  w.tight_retraces = d.tight_retraces;
  w.margin_starts = d.margin_starts;
  w.stand_ins = d.stand_ins;
  w.frontier_capped_cycles = d.frontier_capped_cycles;
  w.clusters_dropped_max = d.clusters_dropped_max;
  w.frontier_overflow_max = d.frontier_overflow_max;
  w.predictions = d.predictions;
  w.predictions_shared = d.predictions_shared;
  w.predictions_pruned = d.predictions_pruned;
  w.contacts_max = d.contacts_max;
  o.setpoint_count = static_cast<std::uint16_t>(p.setpoints.size());
  for (std::size_t i = 0; i < p.setpoints.size(); ++i)
    for (int k = 0; k < 3; ++k) o.setpoints[i][k] = p.setpoints[i][k];
}

void FlightCore::planner_row(FcRow row, const rt::Tick& t) {
  PoseIn pose;
  pose_.read(pose);
  if (!pose.valid) return;  // nothing to plan from before the first pose
  const planner::Vec3 pos(pose.p[0], pose.p[1], pose.p[2]);
  const std::int64_t late = rt::monotonic_now() - t.release;
  if (row == kRowGlobal) {
    global_cycle(t.release, pos, late);
    return;
  }
  local_cycle(t.release, pos, late);
  // Free-running: the setpoints go to the vehicle as soon as they exist.
  session_peer_.read(planner_peer_);
  if (!io_ || planner_peer_.empty()) return;
  fill_output(out_planner_, Step::kLocal, 0, t.release);
  const std::size_t n = link::encode(out_planner_, planner_tx_seq_++, planner_tx_, sizeof planner_tx_);
  if (n && io_->send(planner_tx_, n, planner_peer_))
    planner_tx_count_.fetch_add(1, std::memory_order_relaxed);
  else
    planner_tx_errors_.fetch_add(1, std::memory_order_relaxed);
}

// --- Vehicle link ------------------------------------------------------------------------------

void FlightCore::link_send(std::size_t len, const link::PeerAddr& to) {
  if (len && io_->send(tx_buf_, len, to)) ++link_.tx;
  else ++link_.tx_errors;
}

void FlightCore::link_row(const rt::Tick& t) {
  if (!io_) return;
  std::size_t n = 0;
  link::PeerAddr from;
  for (int i = 0; i < kRxBudget && io_->receive(rx_buf_, sizeof rx_buf_, &n, &from); ++i) {
    ++link_.rx;
    if (n > link::kMaxDatagram) {
      ++link_.bad[static_cast<int>(DecodeError::kBadLength)];
      continue;
    }
    on_datagram(rx_buf_, n, from, t.now);
  }
}

void FlightCore::on_datagram(const std::uint8_t* d, std::size_t n, const link::PeerAddr& from, rt::Nanos now) {
  link::Header h;
  DecodeError e = link::decode_header(d, n, &h);
  if (e != DecodeError::kOk) {
    ++link_.bad[static_cast<int>(e)];
    return;
  }
  const std::uint8_t* p = d + link::kHeaderSize;
  const std::size_t pn = h.payload;
  const bool ours = session_open_ && from == peer_;
  switch (h.type) {
    case link::MsgType::kHello: {
      link::Hello m;
      if ((e = link::decode(p, pn, &m)) != DecodeError::kOk) break;
      on_hello(h, m, from, now);
      return;
    }
    case link::MsgType::kPose: {
      link::Pose m;
      if ((e = link::decode(p, pn, &m)) != DecodeError::kOk) break;
      if (!ours) {
        ++link_.no_session;
        if (m.step != Step::kNone) reply_status(OutputStatus::kNoSession, m, from);
        return;
      }
      peer_heard_ = now;
      on_pose(m, from, now);
      return;
    }
    case link::MsgType::kMapChanges: {
      link::MapChanges m;
      if ((e = link::decode(p, pn, &m, batch_, link::kMaxChangesPerBatch)) != DecodeError::kOk) break;
      if (!ours) {
        ++link_.no_session;
        return;
      }
      peer_heard_ = now;
      on_changes(m, batch_);
      return;
    }
    case link::MsgType::kHistRequest: {
      link::HistRequest m;
      if ((e = link::decode(p, pn, &m)) != DecodeError::kOk) break;
      if (!ours) {
        ++link_.no_session;
        return;
      }
      ++link_.hist_requests;
      if (!hist_jobs_.try_push(HistJob{from, h.seq, m.what})) ++link_.unexpected;
      return;
    }
    case link::MsgType::kBye: {
      link::Bye m;
      if ((e = link::decode(p, pn, &m)) != DecodeError::kOk) break;
      if (!ours) {
        ++link_.no_session;
        return;
      }
      on_bye(h, from);
      return;
    }
    default:  // hello_ack, output, hist, bye_ack: the fc sends those, it does not take them
      ++link_.unexpected;
      return;
  }
  ++link_.bad[static_cast<int>(e)];
}

void FlightCore::on_hello(const link::Header&, const link::Hello& m, const link::PeerAddr& from, rt::Nanos now) {
  ++link_.hellos;
  link::HelloAck a;
  std::snprintf(a.software, sizeof a.software, "%s", kSoftware);
  const bool lockstep = config_.link_mode == LinkMode::kLockstep;
  const bool wants_lockstep = (m.mode & link::kModeLockstep) != 0;
  if (m.version_min > link::kVersion || m.version_max < link::kVersion) {
    a.status = link::HelloStatus::kBadVersion;
    std::snprintf(a.reason, sizeof a.reason, "protocol version %u is not in the vehicle's %u..%u",
                  unsigned{link::kVersion}, unsigned{m.version_min}, unsigned{m.version_max});
  } else if (lockstep != wants_lockstep) {
    a.status = link::HelloStatus::kBadMode;
    std::snprintf(a.reason, sizeof a.reason, "link.mode: fc %s, vehicle %s", lockstep ? "lockstep" : "free",
                  wants_lockstep ? "lockstep" : "free");
  } else if ((m.mode & link::kModeCheckMission) &&
             !compare_digest(mission_digest(config_), m.mission, a.reason, sizeof a.reason)) {
    a.status = link::HelloStatus::kBadMission;
  } else if (session_open_ && !(from == peer_) && now - peer_heard_ < kSessionTakeover) {
    a.status = link::HelloStatus::kBusy;
    std::snprintf(a.reason, sizeof a.reason, "another vehicle holds the session");
  }
  char who[140];
  describe_peer(from, who, sizeof who);
  if (a.status == link::HelloStatus::kOk) {
    session_open_ = true;
    peer_ = from;
    peer_heard_ = now;
    ++session_id_;
    last_step_ = 0;
    have_cached_ = false;
    if (lockstep) start_mission();  // a new simulated mission: the same start as in-process
    received_.store(0, std::memory_order_relaxed);
    session_base_.store(changes_consumed(), std::memory_order_relaxed);
    session_peer_.write(from);
    log("link: session %u from %s (%s)%s", static_cast<unsigned>(session_id_), who, lockstep ? "lockstep" : "free",
        lockstep ? ": mission started at home" : "");
  } else {
    ++link_.refused;
    log("link: hello from %s refused: %s", who, a.reason);
  }
  a.session = session_id_;
  link_send(link::encode(a, tx_seq_++, tx_buf_, sizeof tx_buf_), from);
}

void FlightCore::reply_status(OutputStatus s, const link::Pose& m, const link::PeerAddr& to) {
  // Only the link's own figures: free-running, the planner's output belongs to the planner thread.
  link::Output& o = out_link_;
  o = link::Output{};
  o.step_seq = m.step_seq;
  o.status = s;
  o.cycle = m.step;
  o.time_ns = m.time_ns;
  o.changes_received = received_.load(std::memory_order_relaxed);
  const std::uint64_t consumed = changes_consumed() - session_base_.load(std::memory_order_relaxed);
  o.changes_consumed = consumed < o.changes_received ? consumed : o.changes_received;
  link_send(link::encode(o, tx_seq_++, tx_buf_, sizeof tx_buf_), to);
}

void FlightCore::on_pose(const link::Pose& m, const link::PeerAddr& from, rt::Nanos) {
  ++link_.poses;
  const bool lockstep = config_.link_mode == LinkMode::kLockstep;
  if (m.step == Step::kNone) {
    if (!lockstep) pose_.write(PoseIn{true, m.time_ns, {m.position[0], m.position[1], m.position[2]}});
    return;
  }
  if (!lockstep) {
    ++link_.unexpected;  // steps are lock-step only: free-running cycles keep their own time
    return;
  }
  ++link_.steps;
  if (have_cached_ && m.step_seq == last_step_) {
    // Our answer was lost (or is late): the same answer again; the cycle does not run twice.
    ++link_.step_repeats;
    if (io_->send(cached_, cached_len_, from)) ++link_.tx;
    else ++link_.tx_errors;
    return;
  }
  if (have_cached_ && m.step_seq < last_step_) {
    ++link_.stale_steps;
    reply_status(OutputStatus::kStale, m, from);
    return;
  }
  const std::uint64_t recv = received_.load(std::memory_order_relaxed);
  if (recv < m.changes_total) {
    ++link_.need_changes;
    reply_status(OutputStatus::kNeedChanges, m, from);
    return;
  }
  if (recv > m.changes_total) {
    // More changes than the vehicle had sent before this step: the planner would not see the
    // inputs the vehicle thinks it sees.
    ++link_.bad[static_cast<int>(DecodeError::kBadValue)];
    return;
  }
  const planner::Vec3 pos(m.position[0], m.position[1], m.position[2]);
  const std::int64_t late = 0;  // run at once on receipt
  if (m.step == Step::kGlobal) global_cycle(m.time_ns, pos, late);
  else local_cycle(m.time_ns, pos, late);
  fill_output(out_link_, m.step, m.step_seq, m.time_ns);
  cached_len_ = link::encode(out_link_, tx_seq_++, cached_, sizeof cached_);
  last_step_ = m.step_seq;
  have_cached_ = cached_len_ > 0;
  if (cached_len_ && io_->send(cached_, cached_len_, from)) ++link_.tx;
  else ++link_.tx_errors;
}

void FlightCore::on_changes(const link::MapChanges& m, const planner::VoxelChange* c) {
  ++link_.change_batches;
  std::uint64_t recv = received_.load(std::memory_order_relaxed);
  if (m.first_index > recv) {
    ++link_.change_gaps;  // a batch before it is missing: the vehicle resends from changes_received
    return;
  }
  if (m.first_index + m.count <= recv) {
    ++link_.change_repeats;
    return;
  }
  std::uint64_t pushed = pushed_.load(std::memory_order_relaxed);
  for (std::size_t i = static_cast<std::size_t>(recv - m.first_index); i < m.count; ++i) {
    if (!queue_->try_push(c[i])) {
      ++link_.queue_full;
      break;
    }
    ++pushed;
    ++recv;
    ++link_.changes;
  }
  pushed_.store(pushed, std::memory_order_relaxed);
  received_.store(recv, std::memory_order_release);
}

void FlightCore::on_bye(const link::Header& h, const link::PeerAddr& from) {
  ++link_.byes;
  link::ByeAck a;
  a.rx = link_.rx;
  a.rx_dropped = link_.dropped();
  a.changes_received = received_.load(std::memory_order_relaxed);
  a.steps = link_.steps;
  a.step_repeats = link_.step_repeats;
  link_send(link::encode(a, tx_seq_++, tx_buf_, sizeof tx_buf_), from);
  char mission[96] = "";
  if (config_.link_mode == LinkMode::kLockstep) {  // this row runs the planner: its state is ours to read
    const PlannerBrief& b = planner_brief_;
    std::snprintf(mission, sizeof mission, "; mission %s (%s), tether %.2f m",
                  planner::to_string(static_cast<planner::MissionState>(b.state)),
                  planner::to_string(static_cast<planner::ReturnReason>(b.reason)), b.tether_length);
  }
  log("link: session %u closed by the vehicle: %llu datagrams (%llu dropped), %llu changes, %llu steps (%llu "
      "repeated)%s",
      static_cast<unsigned>(session_id_), static_cast<unsigned long long>(link_.rx),
      static_cast<unsigned long long>(link_.dropped()), static_cast<unsigned long long>(a.changes_received),
      static_cast<unsigned long long>(link_.steps), static_cast<unsigned long long>(link_.step_repeats), mission);
  session_open_ = false;
  peer_ = link::PeerAddr{};
  session_peer_.write(peer_);
  // The mission is over for this vehicle: keep its histograms even if tape-fc is killed later.
  hist_jobs_.try_push(HistJob{from, h.seq, link::kHistWriteFile});
}

// --- Telemetry ---------------------------------------------------------------------------------

void FlightCore::status_line(const Snapshot& s) {
  std::uint64_t rss = 0, hwm = 0;
  memory_kb(&rss, &hwm);
  const rt::TaskStats& g = s.rows[kRowGlobal];
  const rt::TaskStats& l = s.rows[kRowLocal];
  std::snprintf(last_log_, sizeof last_log_,
                "status t=%.0f s: %s, tether %.1f m (%u contacts); local %llu p99 %.2f ms, global %llu p99 %.2f ms; "
                "link %llu rx, %llu dropped; devices %s, %u nodes, spool %.1f m; VmRSS %llu kB",
                rt::to_seconds(rt::monotonic_now() - started_), planner::to_string(static_cast<planner::MissionState>(s.planner.state)),
                s.planner.tether_length, static_cast<unsigned>(s.planner.contacts),
                static_cast<unsigned long long>(l.cycles()), static_cast<double>(l.runtime().percentile(0.99)) / 1e6,
                static_cast<unsigned long long>(g.cycles()), static_cast<double>(g.runtime().percentile(0.99)) / 1e6,
                static_cast<unsigned long long>(s.link.rx), static_cast<unsigned long long>(s.link.dropped()),
                can_ ? to_string(static_cast<SafeAction>(s.can.action)) : "absent",
                static_cast<unsigned>(s.can.nodes_online), s.can.paid_out, static_cast<unsigned long long>(rss));
  log("%s", last_log_);
  ++status_lines_;
}

void FlightCore::telemetry_row(const rt::Tick& t) {
  if (hist_signal_.exchange(false, std::memory_order_relaxed)) pending_file_ = true;
  HistJob j;
  while (hist_jobs_.try_pop(j)) {
    if (j.what & link::kHistWriteFile) pending_file_ = true;
    if (j.what & link::kHistReply) pending_jobs_.push_back(j);  // full: the oldest 8 are answered
  }
  if (config_.status_period_s > 0 && t.now >= next_status_) {
    if (next_status_ != 0) pending_status_ = true;  // not at start-up: nothing to say yet
    next_status_ = t.now + rt::from_seconds(config_.status_period_s);
  }
  if (!in_flight_) {
    if (!pending_file_ && !pending_status_ && pending_jobs_.empty()) return;
    const std::uint64_t req = requested_.load(std::memory_order_relaxed) + 1;
    // This thread's rows and those whose thread is idle, now; the others at their next cycle.
    take_snapshot(FcThread::kTelemetry);
    for (std::size_t i = 0; i < kThreads; ++i)
      if (!active_[i] || i == static_cast<std::size_t>(FcThread::kTelemetry)) done_[i].store(req, std::memory_order_relaxed);
    in_flight_ = true;
    requested_.store(req, std::memory_order_release);
    return;
  }
  const std::uint64_t req = requested_.load(std::memory_order_relaxed);
  for (std::size_t i = 0; i < kThreads; ++i)
    if (done_[i].load(std::memory_order_acquire) < req) return;  // not everyone has copied yet
  in_flight_ = false;
  if (pending_status_) status_line(*snap_);
  pending_status_ = false;
  bool written = false;
  if (pending_file_) {
    written = write_histograms(true);
    if (written) log("histograms: %s (on request)", config_.histograms.c_str());
    pending_file_ = false;
  }
  if (pending_jobs_.empty()) return;
  const std::size_t n = histograms_json(json_, sizeof json_, true);
  for (const HistJob& job : pending_jobs_) {
    link::Hist h;
    h.request_seq = job.seq;
    h.file_written = written;
    h.truncated = n == 0;
    h.length = static_cast<std::uint32_t>(n);
    const std::size_t len = link::encode(h, json_, telemetry_seq_++, telemetry_tx_, sizeof telemetry_tx_);
    if (io_ && len) io_->send(telemetry_tx_, len, job.peer);
  }
  pending_jobs_.clear();
}

std::size_t FlightCore::histograms_json(char* buf, std::size_t cap, bool from_snapshot) const {
  const rt::TaskStats* rows = from_snapshot ? snap_->rows : stats_;
  const LinkStats& ls = from_snapshot ? snap_->link : link_;
  const CanBrief& cb = from_snapshot ? snap_->can : can_own_;
  const PlannerBrief& pb = from_snapshot ? snap_->planner : planner_brief_;
  std::uint64_t rss = 0, hwm = 0;
  memory_kb(&rss, &hwm);
  rt::JsonWriter w(buf, cap);
  w.begin_object()
      .field("software", kSoftware)
      .field("arch", arch())
      .field("mode", config_.link_mode == LinkMode::kLockstep ? "lockstep" : "free")
      .field("snapshot", from_snapshot)
      .field("uptime_s", rt::to_seconds(rt::monotonic_now() - started_));
  w.key("rows").begin_array();
  for (std::size_t i = 0; i < kRows; ++i) write_row(w, i, rows[i]);
  w.end_array();
  w.key("link").begin_object().field("address", config_.link_address.c_str()).field("rx", ls.rx);
  w.key("dropped").begin_object();
  for (int i = 1; i < link::kDecodeErrors; ++i) w.field(link::to_string(static_cast<DecodeError>(i)), ls.bad[i]);
  w.field("no_session", ls.no_session).field("unexpected", ls.unexpected).end_object();
  w.field("hellos", ls.hellos)
      .field("refused", ls.refused)
      .field("byes", ls.byes)
      .field("poses", ls.poses)
      .field("steps", ls.steps)
      .field("step_repeats", ls.step_repeats)
      .field("stale_steps", ls.stale_steps)
      .field("need_changes", ls.need_changes)
      .field("change_batches", ls.change_batches)
      .field("changes", ls.changes)
      .field("change_gaps", ls.change_gaps)
      .field("change_repeats", ls.change_repeats)
      .field("queue_full", ls.queue_full)
      .field("hist_requests", ls.hist_requests)
      .field("tx", ls.tx)
      .field("tx_errors", ls.tx_errors)
      .end_object();
  w.key("can").begin_object().field("backend", can_ ? "socketcan" : "none");
  if (can_) {
    w.field("interface", config_.can_interface.c_str())
        .field("health", to_string(static_cast<SafeAction>(cb.action)))
        .field("reasons", cb.reasons)
        .field("frames", cb.frames)
        .field("spool_commands", cb.spool_commands)
        .field("spool_statuses", cb.spool_statuses)
        .field("spool_paid_out_m", cb.paid_out)
        .field("spool_tension_n", cb.tension)
        .field("node_status_sent", cb.node_status_sent)
        .field("nodes_online", cb.nodes_online)
        .field("holds", cb.holds)
        .field("return_homes", cb.return_homes);
  }
  w.end_object();
  w.key("planner")
      .begin_object()
      .field("state", planner::to_string(static_cast<planner::MissionState>(pb.state)))
      .field("reason", planner::to_string(static_cast<planner::ReturnReason>(pb.reason)))
      .field("tether_m", pb.tether_length)
      .field("tether_max_m", pb.tether_max)
      .field("contacts", pb.contacts)
      .field("local_cycles", pb.local_cycles)
      .field("global_cycles", pb.global_cycles)
      .field("replans", pb.replans)
      .field("map_changes", pb.map_changes)
      .field("frontier_capped_cycles", pb.frontier_capped_cycles)
      .field("clusters_dropped_max", pb.clusters_dropped_max)
      .field("frontier_overflow_max", pb.frontier_overflow_max)
      .end_object();
  w.key("memory")
      .begin_object()
      .field("planner_bytes", static_cast<std::uint64_t>(plan_.total_bytes()))
      .field("vm_rss_kb", rss)
      .field("vm_hwm_kb", hwm)
      .end_object();
  w.end_object();
  return w.ok() ? w.size() : 0;
}

bool FlightCore::write_histograms(bool from_snapshot) {
  const std::size_t n = histograms_json(json_, sizeof json_ - 1, from_snapshot);
  if (n == 0) return false;
  json_[n] = '\n';
  char tmp[4200];
  const int tl = std::snprintf(tmp, sizeof tmp, "%s.tmp", config_.histograms.c_str());
  if (tl <= 0 || static_cast<std::size_t>(tl) >= sizeof tmp) return false;
  const int fd = ::open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    log("histograms: cannot write %s (%s)", tmp, std::strerror(errno));
    return false;
  }
  std::size_t off = 0;
  while (off < n + 1) {
    const ssize_t w = ::write(fd, json_ + off, n + 1 - off);
    if (w <= 0) break;
    off += static_cast<std::size_t>(w);
  }
  const bool ok = off == n + 1 && ::close(fd) == 0 && ::rename(tmp, config_.histograms.c_str()) == 0;
  if (!ok) {
    log("histograms: cannot write %s (%s)", config_.histograms.c_str(), std::strerror(errno));
    ::unlink(tmp);
    return false;
  }
  ++hist_files_;
  return true;
}

void FlightCore::shutdown(rt::Nanos now, rt::Nanos step, bool sleep) {
  if (can_) {
    // Hold the spool: a few cycles so the zero-speed command reaches it (the spool also stops on
    // its own after its command timeout).
    can_->set_hold(true);
    for (int i = 0; i < 5; ++i) {
      can_->step(now + i * step, model_length_.load(std::memory_order_relaxed));
      if (sleep) {
        const timespec ts = rt::to_timespec(step);
        nanosleep(&ts, nullptr);
      }
    }
  }
  const planner::PlannerOutput& out = explorer_->output();
  const planner::ExplorerDiagnostics& d = explorer_->diagnostics();
  std::uint64_t rss = 0, hwm = 0;
  memory_kb(&rss, &hwm);
  char spool[96] = "no CAN";
  if (can_)
    std::snprintf(spool, sizeof spool, "spool held (%s, paid out %.2f m, %llu commands)",
                  can_->spool().have_status ? "heard" : "never heard", can_->spool().paid_out,
                  static_cast<unsigned long long>(can_->spool().commands));
  std::snprintf(last_log_, sizeof last_log_,
                "stopped: mission %s (%s), tether %.2f m (max %.2f m, %u contacts), %llu local / %llu global "
                "cycles; %s; link %llu rx, %llu dropped; VmRSS %llu kB (peak %llu kB)",
                planner::to_string(out.state), planner::to_string(out.reason), out.tether_length, out.tether_max,
                static_cast<unsigned>(out.contacts), static_cast<unsigned long long>(d.local_cycles),
                static_cast<unsigned long long>(d.global_cycles), spool, static_cast<unsigned long long>(link_.rx),
                static_cast<unsigned long long>(link_.dropped()), static_cast<unsigned long long>(rss),
                static_cast<unsigned long long>(hwm));
  log("%s", last_log_);
  if (write_histograms(false)) log("histograms: %s", config_.histograms.c_str());
}

}  // namespace tape::fi::fc
