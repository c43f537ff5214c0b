// The tape-fc planner endpoint: a lock-step vehicle-link session (see sim/planner_endpoint.h and
// firmware_iface/VEHICLE_LINK.md). The cycle path sends and receives from fixed buffers: it does
// not allocate (the mission's allocation count covers it), except to record a failure.
#include <time.h>

#include <cstdio>
#include <cstring>

#include "sim/mission.h"
#include "sim/planner_endpoint.h"
#include "tape/fi/fc/config.h"
#include "tape/fi/link/protocol.h"
#include "tape/fi/link/socket.h"

namespace tape::hil {

namespace lk = fi::link;

namespace {

constexpr int kRetries = 5;              // a step is sent this often before giving up
constexpr std::size_t kWindow = 4;       // change batches per round trip (the fc's socket queue)

class FcEndpoint final : public PlannerEndpoint {
 public:
  FcEndpoint(planner::Explorer& mirror, double timeout_s, double pace)
      : mirror_(mirror), timeout_ms_(static_cast<int>(timeout_s * 1000.0 + 0.5)), pace_(pace) {}

  bool open(const MissionConfig& c, const planner::ExplorerLimits& l, const planner::ExplorerConfig& ec,
            const planner::Vec3& home, std::string* error) {
    address_ = c.fc;
    lk::LinkAddress a;
    char err[256];
    if (!lk::parse_address(c.fc.c_str(), &a, err, sizeof err) || !sock_.open_client(a, err, sizeof err)) {
      *error = "--fc: " + std::string(err);
      return false;
    }
    // The mission tape-fc must be configured for: the same numbers the in-process planner gets.
    fi::fc::FcConfig f;
    fi::fc::set_mission(&f, l.map, ec, home);
    lk::Hello h;
    h.mode = lk::kModeLockstep | lk::kModeCheckMission;
    h.mission = fi::fc::mission_digest(f);
    const std::size_t n = lk::encode(h, seq_++, tx_, sizeof tx_);
    for (int attempt = 0; attempt < kRetries; ++attempt) {
      if (!send(n)) break;
      lk::Header rh;
      const std::uint8_t* p = nullptr;
      if (!wait_for(lk::MsgType::kHelloAck, &rh, &p)) continue;
      lk::HelloAck ack;
      if (lk::decode(p, rh.payload, &ack) != lk::DecodeError::kOk) continue;
      if (ack.status != lk::HelloStatus::kOk) {
        *error = "--fc " + address_ + ": tape-fc refused the mission: " + ack.reason;
        return false;
      }
      session_ = ack.session;
      software_ = ack.software;
      return true;
    }
    *error = "--fc " + address_ + ": no answer from tape-fc (" + std::to_string(kRetries) + " hellos, " +
             std::to_string(timeout_ms_) + " ms each)";
    return false;
  }

  const planner::GlobalOutput& global_cycle(const planner::PlannerInput& in, const rt::PhaseProbe&) override {
    if (failed_) return gout_;
    planner::MapChangeQueue* q = in.changes;
    const std::uint64_t total = consumed_ + (q ? q->size_approx() : 0);
    if (!step(lk::Step::kGlobal, in, q, total)) return gout_;
    // The fc's planner took reply_.changes_consumed of them: the same leave our queue, into the
    // mirror map (the in-process planner's map would have them now).
    std::uint64_t take = reply_.changes_consumed - consumed_;
    while (q && take > 0) {
      std::size_t k = 0;
      planner::VoxelChange c;
      while (k < lk::kMaxChangesPerBatch && take > 0 && q->try_pop(c)) {
        batch_[k++] = c;
        --take;
      }
      if (k == 0) break;
      mirror_.map().apply(batch_, k, k);
      consumed_ += k;
    }
    gout_.have_goal = reply_.have_goal;
    gout_.goal = planner::Vec3(reply_.goal[0], reply_.goal[1], reply_.goal[2]);
    gout_.clusters = reply_.clusters;
    gout_.tour_length = reply_.tour_length;
    adopt_diagnostics();
    return gout_;
  }

  const planner::PlannerOutput& local_cycle(const planner::PlannerInput& in, const rt::PhaseProbe&) override {
    if (failed_) return out_;
    if (!step(lk::Step::kLocal, in, nullptr, confirmed_)) return out_;
    out_.state = static_cast<planner::MissionState>(reply_.state);
    out_.reason = static_cast<planner::ReturnReason>(reply_.reason);
    out_.replanned = reply_.replanned;
    out_.chosen = static_cast<planner::PathOption>(reply_.chosen);
    out_.have_goal = reply_.have_goal;
    out_.goal = planner::Vec3(reply_.goal[0], reply_.goal[1], reply_.goal[2]);
    out_.tether_length = reply_.tether_length;
    out_.tether_max = reply_.tether_max;
    out_.contacts = reply_.contacts;
    out_.setpoints.clear();
    for (std::size_t i = 0; i < reply_.setpoint_count; ++i)
      out_.setpoints.push_back(planner::Vec3(reply_.setpoints[i][0], reply_.setpoints[i][1], reply_.setpoints[i][2]));
    if (reply_.device != 0) ++device_requests_;
    adopt_diagnostics();
    return out_;
  }

  const planner::PlannerOutput& output() const override { return out_; }
  const planner::ExplorerDiagnostics& diagnostics() const override { return diag_; }
  double tether_length() const override { return out_.tether_length; }
  double tether_max_length() const override { return out_.tether_max; }
  bool ok() const override { return !failed_; }

  void finish(MissionResult& r) override {
    r.fc = address_;
    r.fc_software = software_;
    r.fc_steps = steps_;
    r.fc_retries = retries_;
    r.fc_need_changes = need_changes_;
    r.fc_changes_sent = sent_;
    r.fc_device_requests = device_requests_;
    r.fc_error = error_;
    if (failed_) return;
    lk::Bye b;
    const std::size_t n = lk::encode(b, seq_++, tx_, sizeof tx_);
    for (int attempt = 0; attempt < 2; ++attempt) {
      if (!send(n)) return;
      lk::Header h;
      const std::uint8_t* p = nullptr;
      if (wait_for(lk::MsgType::kByeAck, &h, &p)) return;
    }
  }

 private:
  bool fail(const char* what) {
    if (!failed_) error_ = "--fc " + address_ + ": " + what;
    failed_ = true;
    return false;
  }

  // Sends tx_[0, n); a Unix server's full queue is waited out (briefly).
  bool send(std::size_t n) {
    if (n == 0) return fail("a message did not fit a datagram");
    for (int i = 0; i < 200; ++i) {
      if (sock_.send(tx_, n, sock_.server())) return true;
      sock_.wait_writable(10);
    }
    return fail("cannot send to tape-fc (its socket stays full)");
  }

  // Waits for a datagram of type t (others are stale answers: dropped). False on timeout.
  bool wait_for(lk::MsgType t, lk::Header* h, const std::uint8_t** payload) {
    for (;;) {
      if (!sock_.wait_readable(timeout_ms_)) return false;
      std::size_t n = 0;
      while (sock_.receive(rx_, sizeof rx_, &n, nullptr)) {
        if (n > lk::kMaxDatagram || lk::decode_header(rx_, n, h) != lk::DecodeError::kOk || h->type != t) {
          ++stray_;
          continue;
        }
        *payload = rx_ + lk::kHeaderSize;
        return true;
      }
    }
  }

  void pace(rt::Nanos t) {
    if (pace_ <= 0) return;
    const rt::Nanos now = rt::monotonic_now();
    if (wall0_ < 0) wall0_ = now - static_cast<rt::Nanos>(static_cast<double>(t) / pace_);
    const rt::Nanos due = wall0_ + static_cast<rt::Nanos>(static_cast<double>(t) / pace_);
    if (due > now) {
      const timespec ts = rt::to_timespec(due);
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    }
  }

  // Sends the changes [confirmed_, min(total, confirmed_ + window)) from the queue.
  bool send_changes(planner::MapChangeQueue* q, std::uint64_t total) {
    std::uint64_t from = confirmed_;
    for (std::size_t b = 0; b < kWindow && from < total; ++b) {
      const std::size_t want = static_cast<std::size_t>(
          total - from < lk::kMaxChangesPerBatch ? total - from : lk::kMaxChangesPerBatch);
      const std::size_t got = q->peek(static_cast<std::size_t>(from - consumed_), batch_, want);
      if (got == 0) break;
      lk::MapChanges m;
      m.first_index = from;
      m.count = static_cast<std::uint16_t>(got);
      if (!send(lk::encode(m, batch_, seq_++, tx_, sizeof tx_))) return false;
      from += got;
      if (from > sent_) sent_ = from;
    }
    return true;
  }

  // One lock-step cycle: changes, then the step, until tape-fc answers it.
  bool step(lk::Step which, const planner::PlannerInput& in, planner::MapChangeQueue* q, std::uint64_t total) {
    pace(in.now);
    lk::Pose pose;
    pose.time_ns = in.now;
    for (int i = 0; i < 3; ++i) pose.position[i] = in.position[i];
    pose.step = which;
    pose.step_seq = ++step_seq_;
    pose.changes_total = total;
    ++steps_;
    int silent = 0;
    for (;;) {
      if (q && !send_changes(q, total)) return false;
      if (!send(lk::encode(pose, seq_++, tx_, sizeof tx_))) return false;
      lk::Header h;
      const std::uint8_t* p = nullptr;
      if (!wait_for(lk::MsgType::kOutput, &h, &p)) {
        if (++silent >= kRetries) return fail("tape-fc stopped answering");
        ++retries_;
        continue;
      }
      if (lk::decode(p, h.payload, &reply_) != lk::DecodeError::kOk) return fail("tape-fc sent a malformed output");
      if (reply_.step_seq != pose.step_seq) continue;  // a late answer to an earlier try
      if (reply_.changes_received > confirmed_) confirmed_ = reply_.changes_received;
      switch (reply_.status) {
        case lk::OutputStatus::kOk: return true;
        case lk::OutputStatus::kNeedChanges:
          ++need_changes_;
          if (!q) return fail("tape-fc wants changes at a local step");
          continue;
        case lk::OutputStatus::kNoSession: return fail("tape-fc has no session for us (restarted?)");
        case lk::OutputStatus::kStale: return fail("tape-fc took our step as stale");
      }
    }
  }

  void adopt_diagnostics() {
    const lk::Diagnostics& d = reply_.diag;
    diag_.local_cycles = d.local_cycles;
    diag_.global_cycles = d.global_cycles;
    diag_.replans = d.replans;
    diag_.plan_failures = d.plan_failures;
    diag_.retrace_fallbacks = d.retrace_fallbacks;
    diag_.goals_set_aside = d.goals_set_aside;
    diag_.goals_not_cleared = d.goals_not_cleared;
    diag_.goals_beyond_tether = d.goals_beyond_tether;
    diag_.way_home_overflows = d.way_home_overflows;
    diag_.sorties = d.sorties;
    for (int i = 0; i < planner::kPathOptions; ++i) diag_.option_chosen[i] = d.option_chosen[i];
    diag_.map_changes = d.map_changes;
    diag_.setpoints_truncated = d.setpoints_truncated;
    diag_.goals_unreachable = d.goals_unreachable;
    diag_.tight_retraces = d.tight_retraces;
    diag_.margin_starts = d.margin_starts;
    diag_.stand_ins = d.stand_ins;
    diag_.frontier_capped_cycles = d.frontier_capped_cycles;
    diag_.clusters_dropped_max = d.clusters_dropped_max;
    diag_.frontier_overflow_max = d.frontier_overflow_max;
    diag_.predictions = d.predictions;
    diag_.predictions_shared = d.predictions_shared;
    diag_.predictions_pruned = d.predictions_pruned;
    diag_.contacts_max = d.contacts_max;
  }

  planner::Explorer& mirror_;
  int timeout_ms_;
  double pace_;
  rt::Nanos wall0_ = -1;
  lk::LinkSocket sock_;
  std::string address_, software_, error_;
  bool failed_ = false;
  std::uint32_t session_ = 0;
  std::uint32_t seq_ = 1;
  std::uint32_t step_seq_ = 0;
  std::uint64_t consumed_ = 0;   // changes popped from the mission's queue (= tape-fc's planner took them)
  std::uint64_t confirmed_ = 0;  // changes tape-fc holds
  std::uint64_t sent_ = 0;
  std::uint64_t steps_ = 0, retries_ = 0, need_changes_ = 0, stray_ = 0, device_requests_ = 0;
  planner::GlobalOutput gout_{};
  planner::PlannerOutput out_{};
  planner::ExplorerDiagnostics diag_{};
  lk::Output reply_{};
  std::uint8_t tx_[lk::kMaxDatagram];
  std::uint8_t rx_[lk::kMaxDatagram + 1];
  planner::VoxelChange batch_[lk::kMaxChangesPerBatch];
};

}  // namespace

std::unique_ptr<PlannerEndpoint> make_fc_endpoint(const MissionConfig& c, const planner::ExplorerLimits& limits,
                                                  const planner::ExplorerConfig& ec, const planner::Vec3& home,
                                                  planner::Explorer& mirror, std::string* error) {
  auto e = std::make_unique<FcEndpoint>(mirror, c.fc_timeout, c.pace);
  if (!e->open(c, limits, ec, home, error)) return nullptr;
  return e;
}

}  // namespace tape::hil
