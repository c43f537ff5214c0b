// Where a simulated mission's planner runs. The mission (sim/mission.h) calls its planner only
// through this interface:
//  - in this process: the Explorer the mission built (make_local_endpoint);
//  - in tape-fc over the vehicle link (`tape sim --fc ADDRESS`, make_fc_endpoint): a lock-step
//    session in which each global and local cycle is one Pose step; before a global step every
//    map change the mission has queued so far is sent (numbered, resent when tape-fc reports a
//    gap), and once tape-fc says how many its planner took, the same number leave the mission's
//    queue and go into the mission's own Explorer's map (a mirror that is never cycled), so the
//    mission's queue and map are exactly what they would be in process. Same inputs, same order,
//    same numbers bit for bit: the same mission (tests/hil/sim_fc_check.sh compares the two).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "tape/planner/explorer.h"
#include "tape/rt/histogram.h"

namespace tape::hil {

struct MissionConfig;
struct MissionResult;

class PlannerEndpoint {
 public:
  virtual ~PlannerEndpoint() = default;
  virtual const planner::GlobalOutput& global_cycle(const planner::PlannerInput& in, const rt::PhaseProbe& probe) = 0;
  virtual const planner::PlannerOutput& local_cycle(const planner::PlannerInput& in, const rt::PhaseProbe& probe) = 0;
  virtual const planner::PlannerOutput& output() const = 0;
  virtual const planner::ExplorerDiagnostics& diagnostics() const = 0;
  virtual double tether_length() const = 0;
  virtual double tether_max_length() const = 0;
  // False once the endpoint has failed (tape-fc stopped answering); the mission then ends.
  virtual bool ok() const { return true; }
  // At the end of the mission: closes the session and adds the endpoint's figures.
  virtual void finish(MissionResult& r) { (void)r; }
};

std::unique_ptr<PlannerEndpoint> make_local_endpoint(planner::Explorer& explorer);

// The endpoint c asks for: in process, or tape-fc when c.fc is set. Null with one line in *error.
std::unique_ptr<PlannerEndpoint> make_endpoint(const MissionConfig& c, const planner::ExplorerLimits& limits,
                                               const planner::ExplorerConfig& ec, const planner::Vec3& home,
                                               planner::Explorer& explorer, std::string* error);
// The endpoint options' part of check_config(): empty, or one line naming the option.
std::string check_endpoint_config(const MissionConfig& c);

// Opens a lock-step session with tape-fc at c.fc for a mission from `home` with `ec` on a map of
// `limits` (tape-fc must be configured for the same: `tape sim --write-fc-config`), keeping
// `mirror`'s map in step. Null with one line in *error (no answer, refused and why).
std::unique_ptr<PlannerEndpoint> make_fc_endpoint(const MissionConfig& c, const planner::ExplorerLimits& limits,
                                                  const planner::ExplorerConfig& ec, const planner::Vec3& home,
                                                  planner::Explorer& mirror, std::string* error);

}  // namespace tape::hil
