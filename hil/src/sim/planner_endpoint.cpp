// The in-process planner endpoint (see sim/planner_endpoint.h); the tape-fc one is fc_endpoint.cpp.
#include "sim/planner_endpoint.h"

#include <cmath>

#include "sim/mission.h"
#include "tape/planner/explorer.h"

namespace tape::hil {

namespace {

class LocalEndpoint final : public PlannerEndpoint {
 public:
  explicit LocalEndpoint(planner::Explorer& e) : e_(e) {}
  const planner::GlobalOutput& global_cycle(const planner::PlannerInput& in, const rt::PhaseProbe& probe) override {
    return e_.global_cycle(in, probe);
  }
  const planner::PlannerOutput& local_cycle(const planner::PlannerInput& in, const rt::PhaseProbe& probe) override {
    return e_.local_cycle(in, probe);
  }
  const planner::PlannerOutput& output() const override { return e_.output(); }
  const planner::ExplorerDiagnostics& diagnostics() const override { return e_.diagnostics(); }
  double tether_length() const override { return e_.tether().length(); }
  double tether_max_length() const override { return e_.tether().max_length(); }

 private:
  planner::Explorer& e_;
};

}  // namespace

std::unique_ptr<PlannerEndpoint> make_local_endpoint(planner::Explorer& explorer) {
  return std::make_unique<LocalEndpoint>(explorer);
}

std::unique_ptr<PlannerEndpoint> make_endpoint(const MissionConfig& c, const planner::ExplorerLimits& limits,
                                               const planner::ExplorerConfig& ec, const planner::Vec3& home,
                                               planner::Explorer& explorer, std::string* error) {
  if (c.fc.empty()) return make_local_endpoint(explorer);
  return make_fc_endpoint(c, limits, ec, home, explorer, error);
}

std::string check_endpoint_config(const MissionConfig& c) {
  if (!std::isfinite(c.fc_timeout) || c.fc_timeout <= 0 || c.fc_timeout > 600) return "--fc-timeout must be in (0, 600] s";
  if (!std::isfinite(c.pace) || c.pace < 0) return "--pace must be >= 0 (0: as fast as it goes)";
  if (c.fc.empty()) return c.pace > 0 ? "--pace needs --fc (it paces the lock-step link)" : "";
  if (c.can || !c.can_faults.empty())
    return "--fc: the spool and ESCs are tape-fc's (its CAN interface): drop --can and --can-faults";
  return {};
}

}  // namespace tape::hil
