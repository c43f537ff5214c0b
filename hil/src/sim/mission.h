// One simulated mission: the exact planner code that flies, in lock-step with a simulated clock.
//
//   world (truth) ─ LiDAR ─▶ OctoMap (as RTAB-Map would) ─ change detection ─▶ OctomapIngest
//     ─▶ MapChangeQueue ─▶ Explorer::global_cycle (10 Hz) / local_cycle (15 Hz) ─▶ setpoints
//     ─▶ vehicle (a holonomic point at `speed`) ─▶ pose ─▶ …
//
// The true taut tether is tracked beside it by an independent string-puller (TrueTether), for the
// metrics; with `can`, the tether spool and the ESCs run as DroneCAN emulators on the simulated
// bus (CanRig), and the device health reaches the planner as its device request.
//
// Tasks of the lock-step runner, in table order at equal release times: sensor (scan_period),
// global (100 ms), local (66.7 ms), vehicle (20 ms), can (10 ms). Everything is seeded: the same
// configuration gives the same mission, bit for bit, on the same architecture.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim/lidar.h"
#include "sim/world.h"
#include "tape/planner/explorer.h"
#include "tape/rt/histogram.h"
#include "tape/rt/memory_plan.h"
#include "tape/rt/prng.h"
#include "tape/rt/task.h"

namespace octomap {
class OcTree;
}

namespace tape::fi {
class OctomapIngest;
}

namespace tape::hil {

class CanRig;
class Mapper;
class PlannerEndpoint;
class TrueTether;

struct MissionConfig {
  std::string world = "stope-incline";  // a built-in name or a file (.bt/.ot/.stl/.obj/.ply)
  std::string world_cache;  // a folder of built worlds (make_world_cached: tape study's); empty: none
  std::optional<Vec3> home;             // required for file worlds
  std::uint64_t seed = 1;
  planner::PlannerKind planner = planner::PlannerKind::kTape;
  double k1 = 1.0, k2 = 7.0, k3 = 1.0, k4 = 10.0;
  double l_max = 0.0;          // metres; 0: the world's L_MAX (the largest geodesic from home)
  double speed = 1.0;          // m/s
  double resolution = 0.0;     // m, world and planner map; 0: the world's own (default_resolution())
  double robot_radius = 0.5;   // m
  LidarConfig lidar;
  double scan_period = 0.5;    // s between scans (the rate at which the SLAM map is published)
  double max_time = 3600.0;    // s of mission time before the run is called off
  int sorties = 3;             // planner::ExplorerConfig::max_sorties (1: the paper's single flight)
  double tether_reserve = planner::ExplorerConfig{}.tether_reserve;  // its share of l_max kept (0: the paper)
  // planner::GlobalConfig's goal held by place and by a share of the tour,
  // planner::LocalConfig::tight_chords and planner::ExplorerConfig::commit_retrace (the
  // planner's defaults). For tests and experiments (TAPE_DEBUG_HOLD_RADIUS, TAPE_DEBUG_HOLD_SHARE,
  // TAPE_DEBUG_TIGHT_CHORDS=0|1, TAPE_DEBUG_COMMIT_RETRACE=0|1); no command-line option, and they
  // reach the in-process planner only (tape-fc flies the defaults).
  double goal_hold_radius = planner::ExplorerConfig{}.goal_hold_radius;
  double goal_hysteresis_share = planner::ExplorerConfig{}.goal_hysteresis_share;
  bool tight_chords = planner::ExplorerConfig{}.tight_chords;
  bool commit_retrace = planner::ExplorerConfig{}.commit_retrace;
  // planner::ExplorerConfig::stand_in_cells (0: a goal proved cut off is set aside at once). For
  // tests and experiments (TAPE_DEBUG_STAND_IN_CELLS), as the four above.
  std::uint32_t stand_in_cells = planner::ExplorerConfig{}.stand_in_cells;
  bool can = false;
  std::string can_faults;      // CanRig fault string ("loss=0.3,…"), implies can
  // tape-fc (sim/planner_endpoint.h): the planner runs there, over the vehicle link, lock-step.
  std::string fc;              // its address (udp:HOST:PORT, unix:PATH); empty: in process
  double fc_timeout = 2.0;     // s to wait for each answer (tried 5 times)
  double pace = 0.0;           // at most this many mission seconds per wall second (0: no limit)
};

// Checks a configuration without building anything: an empty string if it is sound, else one
// line naming the field.
std::string check_config(const MissionConfig& c);

struct CycleFigures {
  std::uint64_t count = 0;
  double p50_us = 0, p99_us = 0, max_us = 0;
};

struct MissionResult {
  std::string world, planner;
  std::uint64_t seed = 0;
  bool completed = false;      // explored (nothing left) and back home
  bool returned_home = false;
  bool timed_out = false;
  std::string end_state, return_reason;
  double distance_m = 0, max_tether_m = 0, final_tether_m = 0, l_max_m = 0;
  double resolution_m = 0;  // the voxel edge the world and the planner map were built at
  double model_max_tether_m = 0, model_final_tether_m = 0;
  double explored_fraction = 0, mission_time_s = 0;
  std::uint32_t contact_points_max = 1;
  CycleFigures global, local;
  std::size_t planner_memory_bytes = 0;
  std::uint64_t heap_allocations_after_init = 0;
  double cpu_s = 0;
  planner::ExplorerDiagnostics diagnostics;
  std::uint64_t scans = 0;
  // CAN (with `can`)
  bool can = false;
  std::uint32_t can_holds = 0, can_return_homes = 0;
  std::string can_reasons;
  // tape-fc (with fc)
  std::string fc, fc_software, fc_error;
  std::uint64_t fc_steps = 0, fc_retries = 0, fc_need_changes = 0, fc_changes_sent = 0, fc_device_requests = 0;
};

// Progress: fraction explored, mission time, state.
using ProgressFn = std::function<void(double explored, double t, const char* state)>;

class Mission;

// A picture's worth of the planner's state in the middle of a mission (the paper's Fig. 1): kept
// at the global cycle with the most frontier clusters, looked at no more than every 5 s.
struct Snapshot {
  bool taken = false;
  double t = 0;
  Vec3 drone = Vec3::Zero();
  std::size_t trajectory_points = 0;  // the trajectory up to then
  std::vector<Vec3> frontiers, viewpoints, tour, tether, contacts;
  std::vector<std::vector<Vec3>> options;  // the local planner's options, by PathOption
  std::optional<Vec3> goal;
  std::uint32_t clusters = 0;
};

class SnapshotRecorder {
 public:
  void maybe_capture(const Mission& m, double t);
  const Snapshot& snapshot() const { return snap_; }

 private:
  Snapshot snap_;
  double last_look_ = -1e9;
};

class Mission {
 public:
  // Builds the world and the planner; null with one line in *error if anything is wrong.
  static std::unique_ptr<Mission> create(const MissionConfig& c, std::string* error);
  ~Mission();

  // Flies the mission to its end (done or max_time).
  const MissionResult& run(const ProgressFn& progress = {}, SnapshotRecorder* snapshot = nullptr);

  const MissionResult& result() const { return result_; }
  const World& world() const { return *world_; }
  const planner::Explorer& explorer() const { return *explorer_; }
  const octomap::OcTree& tree() const;
  const std::vector<Vec3>& trajectory() const { return trajectory_; }
  const TrueTether& true_tether() const { return *true_tether_; }
  // Per local cycle: t, position, true and model tether, contacts, state.
  struct Sample {
    double t;
    Vec3 p;
    double tether_true, tether_model;
    std::uint32_t contacts;
    planner::MissionState state;
    planner::PathOption option;
  };
  const std::vector<Sample>& samples() const { return samples_; }
  const planner::GlobalOutput& last_global() const { return last_global_; }

 private:
  Mission() = default;
  static void sensor_task(void* self, const rt::Tick& t);
  static void global_task(void* self, const rt::Tick& t);
  static void local_task(void* self, const rt::Tick& t);
  static void vehicle_task(void* self, const rt::Tick& t);
  static void can_task(void* self, const rt::Tick& t);
  void finish();

  MissionConfig config_;
  std::unique_ptr<World> world_;
  std::unique_ptr<Mapper> mapper_;
  std::unique_ptr<fi::OctomapIngest> ingest_;
  std::unique_ptr<planner::MapChangeQueue> queue_;
  rt::MemoryPlan plan_;
  rt::MemoryBlock block_;
  std::unique_ptr<planner::Explorer> explorer_;
  std::unique_ptr<PlannerEndpoint> planner_;  // the explorer, or tape-fc (then explorer_ mirrors its map)
  std::unique_ptr<TrueTether> true_tether_;
  // TAPE_DEBUG_SHADOW: the planner's tether model flown on the truth (model error vs map error).
  std::unique_ptr<planner::TetherModel> shadow_;
  std::vector<planner::Contact> shadow_mem_;
  double debug_unwind_next_ = 0;  // TAPE_DEBUG_UNWIND: mission time of the next probe
  std::unique_ptr<TrueTether> string_on_map_;  // TAPE_DEBUG_SHADOW: the truth's string pulling on the planner's map
  std::unique_ptr<CanRig> can_;
  rt::LockstepRunner runner_;
  std::vector<rt::PhaseRecorder> recorders_;

  Vec3 pos_ = Vec3::Zero();
  rt::Rng lidar_rng_;
  rt::Nanos now_ = 0;
  planner::DeviceRequest device_ = planner::DeviceRequest::kNone;
  std::vector<Vec3> setpoints_;
  std::vector<Vec3> trajectory_;
  std::vector<Sample> samples_;
  planner::GlobalOutput last_global_{};
  bool done_ = false;
  SnapshotRecorder* snapshot_ = nullptr;
  MissionResult result_{};
};

}  // namespace tape::hil
