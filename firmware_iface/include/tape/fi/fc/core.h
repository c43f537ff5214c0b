// FlightCore: everything tape-fc does, without its threads, sockets and signals, so that a test
// can run the daemon's loop in-process (a SimBus for the CAN devices, an in-memory LinkIo for the
// vehicle link) and hold an allocation guard around it. The daemon (fc/daemon.h) gives each row
// of the task table (fc/tasks.h) to the executive's threads and calls run(row, tick).
//
// Data between the rows (threads), all fixed-size and lock-free:
//   link → planner   MapChangeQueue (SPSC, 64 Ki changes), latest pose (TripleBuffer)
//   planner → can    model tether length (atomic), "ReturnHome taken" (atomic)
//   can → planner    device request (atomic), spool/health summary (TripleBuffer)
//   link → telemetry histogram requests (SPSC)
// In lock-step mode the link row runs the planner cycles itself when a Pose step asks for them
// and answers with an Output; the planner thread is not started. A lock-step Hello starts a new
// mission (the planner's map cleared, home from the configuration), so one tape-fc serves one
// simulated mission after another.
//
// Snapshots: the status line, the histogram file on demand (SIGUSR1, a link request, Bye) and the
// link's histogram reply are written from a snapshot that every thread copies of its own rows at
// the start of its next cycle (so no thread reads another's counters while they change). At exit,
// after the threads have stopped, the live figures are written directly.
//
// Nothing here allocates after init() (tests/hil/test_fc_core.cpp holds rt::AllocGuard around
// whole missions); init() allocates the planner's block and the queues once.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "tape/fi/can_node.h"
#include "tape/fi/fc/config.h"
#include "tape/fi/fc/tasks.h"
#include "tape/fi/link/io.h"
#include "tape/fi/link/protocol.h"
#include "tape/planner/explorer.h"
#include "tape/rt/histogram.h"
#include "tape/rt/memory_plan.h"
#include "tape/rt/spsc_queue.h"
#include "tape/rt/task.h"
#include "tape/rt/triple_buffer.h"

namespace tape::fi::fc {

inline constexpr const char* kSoftware = "tape-fc 0.1.0";

struct LinkStats {
  std::uint64_t rx = 0;                           // datagrams received
  std::uint64_t bad[link::kDecodeErrors] = {};    // dropped: failed a check (by DecodeError)
  std::uint64_t no_session = 0;                   // dropped: from a peer without an accepted Hello
  std::uint64_t unexpected = 0;                   // dropped: a type or step this side does not take
  std::uint64_t hellos = 0, refused = 0, byes = 0;
  std::uint64_t poses = 0, steps = 0, step_repeats = 0, stale_steps = 0, need_changes = 0;
  std::uint64_t change_batches = 0, changes = 0, change_gaps = 0, change_repeats = 0, queue_full = 0;
  std::uint64_t hist_requests = 0;
  std::uint64_t tx = 0, tx_errors = 0;            // by the link row (replies)
  std::uint64_t dropped() const;
};

// What the CAN row tells the others.
struct CanBrief {
  std::uint8_t action = 0;     // SafeAction
  std::uint32_t reasons = 0;
  std::uint32_t cause = 0;
  double paid_out = 0, tension = 0;
  bool spool_status = false;
  bool spool_holding = false;
  std::uint64_t spool_commands = 0, spool_statuses = 0, frames = 0, node_status_sent = 0;
  std::uint64_t holds = 0, return_homes = 0;
  std::uint32_t nodes_online = 0;  // count of configured nodes heard from lately
};

// What the planner rows tell the others.
struct PlannerBrief {
  std::uint8_t state = 0, reason = 0;
  double tether_length = 0, tether_max = 0;
  std::uint32_t contacts = 1;
  std::uint64_t local_cycles = 0, global_cycles = 0, replans = 0, map_changes = 0;
  // The frontier's capacities reached (ExplorerDiagnostics::frontier_capped_cycles, …)
  std::uint64_t frontier_capped_cycles = 0;
  std::uint32_t clusters_dropped_max = 0, frontier_overflow_max = 0;
  double x = 0, y = 0, z = 0;
};

class FlightCore {
 public:
  FlightCore();
  ~FlightCore();
  FlightCore(const FlightCore&) = delete;
  FlightCore& operator=(const FlightCore&) = delete;

  // Start-up: memory plan, planner carved from one block, the mission started at the configured
  // home, our CAN node on `bus` (nullptr: can.backend = "none"). False and one line in *error.
  bool init(const FcConfig& config, hal::CanBus* bus, std::string* error);
  // Where the link rows receive and send. Before the first run().
  void set_link(link::LinkIo* io) { io_ = io; }
  // Which threads run rows (the executive's); a row whose thread is idle is snapshotted by the
  // telemetry row instead. Before the first run(); the default is every thread.
  void set_thread_active(FcThread t, bool active) { active_[static_cast<int>(t)] = active; }

  // One cycle of a row: times it (lateness t.now − t.release, run time) into the row's
  // histogram and does the row's work.
  void run(FcRow row, const rt::Tick& t);
  // The executive's: releases of `row` skipped after an overrun.
  void note_skipped(FcRow row, std::uint64_t n) { stats_[row].record_skipped(n); }
  // Async-signal-safe: the histogram file at the next telemetry cycle (SIGUSR1).
  void request_histograms() noexcept { hist_signal_.store(true, std::memory_order_relaxed); }

  // After the threads have stopped: hold the spool (a few CAN steps from the calling thread,
  // `now` onwards, `step` apart, sleeping between them when `sleep`), log the state, write the
  // histogram file.
  void shutdown(rt::Nanos now, rt::Nanos step, bool sleep);

  // The histograms (every row) and counters as JSON into buf; from the live figures (only when
  // no row runs) or from the last snapshot. Returns the length, 0 if cap was too small.
  std::size_t histograms_json(char* buf, std::size_t cap, bool from_snapshot) const;
  // Writes histograms_json() to the configured file (through a temporary and a rename).
  bool write_histograms(bool from_snapshot);

  // Introspection (tests, the daemon's log; read only when the rows are idle).
  const FcConfig& config() const { return config_; }
  const planner::Explorer& explorer() const { return *explorer_; }
  const LinkStats& link_stats() const { return link_; }
  const rt::TaskStats& row_stats(FcRow r) const { return stats_[r]; }
  const CanNode* can() const { return can_.get(); }
  std::size_t planner_bytes() const { return plan_.total_bytes(); }
  std::uint64_t histogram_files() const { return hist_files_; }
  std::uint64_t status_lines() const { return status_lines_; }
  bool session_open() const { return session_open_; }
  std::uint32_t session() const { return session_id_; }
  // The log line (already written to stderr) of the last status / state report.
  const char* last_log() const { return last_log_; }

  // The daemon's log: one line to stderr, "tape-fc: " prefixed; no allocation.
  static void log(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
  // VmRSS and VmHWM of this process in kB (from /proc/self/status; 0 if unreadable).
  static void memory_kb(std::uint64_t* rss, std::uint64_t* hwm);

 private:
  struct Snapshot;
  struct HistJob {
    link::PeerAddr peer;
    std::uint32_t seq;
    std::uint8_t what;
  };
  struct PoseIn {
    bool valid = false;
    std::int64_t time_ns = 0;
    double p[3] = {0, 0, 0};
  };

  FcThread owner(FcRow r) const;
  void take_snapshot(FcThread t);
  void can_row(const rt::Tick& t);
  void planner_row(FcRow row, const rt::Tick& t);
  void link_row(const rt::Tick& t);
  void telemetry_row(const rt::Tick& t);

  void on_datagram(const std::uint8_t* d, std::size_t n, const link::PeerAddr& from, rt::Nanos now);
  void on_hello(const link::Header& h, const link::Hello& m, const link::PeerAddr& from, rt::Nanos now);
  void on_pose(const link::Pose& m, const link::PeerAddr& from, rt::Nanos now);
  void on_changes(const link::MapChanges& m, const planner::VoxelChange* c);
  void on_bye(const link::Header& h, const link::PeerAddr& from);
  void reply_status(link::OutputStatus s, const link::Pose& m, const link::PeerAddr& to);
  void link_send(std::size_t len, const link::PeerAddr& to);

  void global_cycle(rt::Nanos now, const planner::Vec3& pos, std::int64_t late);
  void local_cycle(rt::Nanos now, const planner::Vec3& pos, std::int64_t late);
  void after_local();
  void fill_output(link::Output& o, link::Step cycle, std::uint32_t step_seq, rt::Nanos now);
  std::uint64_t changes_consumed() const { return pushed_.load(std::memory_order_relaxed) - queue_->size_approx(); }
  void start_mission();
  void status_line(const Snapshot& s);

  FcConfig config_;
  planner::ExplorerLimits limits_{};
  planner::ExplorerConfig mission_{};
  rt::MemoryPlan plan_;
  rt::MemoryBlock block_;
  std::unique_ptr<planner::Explorer> explorer_;
  std::unique_ptr<planner::MapChangeQueue> queue_;
  std::unique_ptr<CanNode> can_;
  link::LinkIo* io_ = nullptr;
  bool active_[kThreads] = {true, true, true, true};

  rt::TaskStats stats_[kRows];
  rt::PhaseRecorder global_phases_{stats_[kRowGlobal]};
  rt::PhaseRecorder local_phases_{stats_[kRowLocal]};
  rt::Nanos started_ = -1;

  // Link row.
  LinkStats link_{};
  link::PeerAddr peer_{};
  bool session_open_ = false;
  std::uint32_t session_id_ = 0;
  rt::Nanos peer_heard_ = 0;
  std::uint32_t tx_seq_ = 0;
  // Written by the link row only; atomic because the free-running planner row reports them.
  std::atomic<std::uint64_t> received_{0};      // changes [0, received_) of this session are in
  std::atomic<std::uint64_t> pushed_{0};        // every change pushed into the queue
  std::atomic<std::uint64_t> session_base_{0};  // changes consumed when the session opened
  std::uint32_t last_step_ = 0;
  bool have_cached_ = false;
  std::size_t cached_len_ = 0;
  std::uint8_t rx_buf_[link::kMaxDatagram + 1];
  std::uint8_t tx_buf_[link::kMaxDatagram];
  std::uint8_t cached_[link::kMaxDatagram];
  planner::VoxelChange batch_[link::kMaxChangesPerBatch];
  link::Output out_link_{};

  // Planner rows.
  rt::TripleBuffer<PoseIn> pose_;
  rt::TripleBuffer<link::PeerAddr> session_peer_;   // link → planner (free-running outputs)
  link::PeerAddr planner_peer_{};
  std::uint32_t planner_tx_seq_ = 0;
  link::Output out_planner_{};
  std::uint8_t planner_tx_[link::kMaxDatagram];
  std::uint32_t last_clusters_ = 0;
  double last_tour_ = 0;
  PlannerBrief planner_brief_{};
  std::atomic<std::uint64_t> planner_tx_count_{0}, planner_tx_errors_{0};

  // CAN row.
  std::atomic<double> model_length_{0.0};
  std::atomic<std::uint8_t> device_{0};
  std::atomic<bool> ack_return_home_{false};
  rt::TripleBuffer<CanBrief> can_brief_;
  CanBrief planner_can_{};    // the planner rows' copy
  CanBrief can_own_{};        // the CAN row's own
  SafeAction last_action_ = SafeAction::None;

  // Telemetry row.
  std::atomic<bool> hist_signal_{false};
  rt::SpscQueue<HistJob, 8> hist_jobs_;
  rt::FixedVector<HistJob, 8> pending_jobs_;
  bool pending_file_ = false;
  bool pending_status_ = false;
  rt::Nanos next_status_ = 0;
  std::uint64_t hist_files_ = 0;
  std::uint64_t status_lines_ = 0;
  std::uint32_t telemetry_seq_ = 0;
  std::uint8_t telemetry_tx_[link::kMaxDatagram];
  char json_[link::kMaxHistJson];
  char last_log_[320] = {};

  // Snapshot handshake: the telemetry row raises `requested_`; each active thread copies its
  // rows and stores the epoch it served in done_[thread].
  std::unique_ptr<Snapshot> snap_;
  std::atomic<std::uint64_t> requested_{0};
  std::atomic<std::uint64_t> done_[kThreads] = {};
  bool in_flight_ = false;
};

}  // namespace tape::fi::fc
