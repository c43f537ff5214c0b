// tape-fc's configuration: one TOML file read at start-up (toml++), every field checked. A bad
// file gives exactly one line naming the file and the field:
//   /etc/tape/fc.toml: map.resolution: must be in [0.02, 2] m (got 5)
//   /etc/tape/fc.toml:12:9: toml: expected ...                        (a syntax error)
// Unknown tables and keys are errors too (a misspelt key would otherwise be a silent default).
// The file format with every key is firmware_iface/deploy/fc.toml; the defaults are below.
// Init only: this code allocates freely and never runs on a cycle path.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "tape/fi/link/protocol.h"
#include "tape/planner/explorer.h"

namespace tape::fi::fc {

enum class LinkMode : std::uint8_t { kFree, kLockstep };
enum class CanBackend : std::uint8_t { kSocketCan, kNone };

struct FcConfig {
  // [link]
  std::string link_address = "udp:127.0.0.1:14650";
  LinkMode link_mode = LinkMode::kFree;
  // [can]
  CanBackend can_backend = CanBackend::kSocketCan;
  std::string can_interface = "can0";
  int node_id = 10;
  int spool_node = 20;
  int esc_nodes[8] = {30, 31, 32, 33};
  int esc_count = 4;
  // [map] (volume required)
  planner::Aabb volume;
  double resolution = 0.25;
  double robot_radius = 0.5;
  // [mission] (home and l_max required)
  planner::Vec3 home = planner::Vec3::Zero();
  planner::PlannerKind planner = planner::PlannerKind::kTape;
  double k[4] = {1.0, 7.0, 1.0, 10.0};
  double l_max = 0.0;
  std::uint64_t seed = 1;
  double tether_reserve = planner::ExplorerConfig{}.tether_reserve;  // share of l_max the plans keep
  int sorties = planner::ExplorerConfig{}.max_sorties;               // flights out from home, at most
  // [rt]
  bool lock_memory = true;
  bool fifo = true;           // the task table's SCHED_FIFO priorities (falls back when refused)
  bool pin_cpus = true;       // the task table's CPUs
  // [log]
  std::string histograms = "tape-fc-histograms.json";  // written at exit and on demand
  double status_period_s = 10.0;                       // one status line this often (0: never)

  std::string source = "(defaults)";  // the file it came from, for messages
};

// Reads and checks `path`. False with one line in *error ("FILE: FIELD: what").
bool load_config(const std::string& path, FcConfig* out, std::string* error);
// Checks a configuration made in code; empty if sound, else "FIELD: what".
std::string check_config(const FcConfig& c);
// The configuration as a TOML file that load_config() reads back exactly (doubles with 17
// significant digits), e.g. for `tape sim --write-fc-config`.
std::string format_config(const FcConfig& c);

// The planner's limits and mission configuration from it (planner defaults elsewhere).
planner::ExplorerLimits explorer_limits(const FcConfig& c);
planner::ExplorerConfig explorer_config(const FcConfig& c);
// The inverse: c's [map] and [mission] set from a planner's map limits, configuration and home
// (the fields explorer_limits and explorer_config read; the others are left as they are).
void set_mission(FcConfig* c, const planner::MapLimits& map, const planner::ExplorerConfig& e,
                 const planner::Vec3& home);
// What a Hello with kModeCheckMission must match. compare_digest: true if equal (bit for bit),
// else false and the first field that differs in `why` ("map.resolution: fc 0.25, vehicle 0.2").
// No allocation (it runs when a session opens).
link::MissionDigest mission_digest(const FcConfig& c);
bool compare_digest(const link::MissionDigest& fc, const link::MissionDigest& vehicle, char* why,
                    std::size_t why_len);

}  // namespace tape::fi::fc
