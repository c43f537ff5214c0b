// The health supervisor (see tape/fi/device_health.h for the policy).
#include "tape/fi/device_health.h"

namespace tape::fi {

const char* to_string(SafeAction a) {
  switch (a) {
    case SafeAction::None: return "none";
    case SafeAction::Hold: return "hold";
    case SafeAction::ReturnHome: return "return_home";
  }
  return "?";
}

const char* health::name(std::uint32_t bit) {
  switch (bit) {
    case kSpoolOffline: return "spool_offline";
    case kSpoolStale: return "spool_stale";
    case kSnag: return "snag";
    case kEscOffline: return "esc_offline";
    case kEscStale: return "esc_stale";
    case kEscErrors: return "esc_errors";
    case kEscOverTemp: return "esc_over_temperature";
    case kBusOff: return "bus_off";
    case kBusDegraded: return "bus_degraded";
    case kForeignNode: return "foreign_node";
    case kRxErrors: return "rx_errors";
    case kTxDrops: return "tx_drops";
    default: return nullptr;
  }
}

namespace {
void track(bool on, rt::Nanos now, rt::Nanos& since) {
  if (!on)
    since = -1;
  else if (since < 0)
    since = now;
}
void recent(std::uint64_t total, std::uint64_t& last, rt::Nanos now, rt::Nanos& at) {
  if (total > last) at = now;
  last = total;
}
}  // namespace

const DeviceHealth& HealthSupervisor::update(rt::Nanos now, const HealthInputs& in) {
  using namespace health;
  std::uint32_t r = 0;
  if (in.spool_offline) r |= kSpoolOffline;
  if (in.spool_stale) r |= kSpoolStale;
  if (in.snag) r |= kSnag;
  if (in.esc_offline) r |= kEscOffline;
  if (in.esc_stale) r |= kEscStale;
  if (in.esc_errors) r |= kEscErrors;
  if (in.esc_over_temp) r |= kEscOverTemp;
  if (in.bus_off) r |= kBusOff;
  if (in.bus_degraded) r |= kBusDegraded;
  recent(in.foreign_frames, last_foreign_, now, foreign_at_);
  recent(in.rx_errors, last_rx_err_, now, rx_err_at_);
  recent(in.tx_drops, last_tx_drop_, now, tx_drop_at_);
  if (foreign_at_ >= 0 && now - foreign_at_ < policy_.recent) r |= kForeignNode;
  if (rx_err_at_ >= 0 && now - rx_err_at_ < policy_.recent) r |= kRxErrors;
  if (tx_drop_at_ >= 0 && now - tx_drop_at_ < policy_.recent) r |= kTxDrops;
  h_.reasons = r;
  h_.foreign_frames = in.foreign_frames;
  h_.rx_errors = in.rx_errors;

  // Bus-off and its grace period: device silence is the bus's fault then.
  if (in.bus_off) {
    if (bus_off_since_ < 0) bus_off_since_ = now;
  } else if (bus_off_since_ >= 0) {
    bus_off_since_ = -1;
    bus_back_at_ = now;
  }
  if (started_ < 0) started_ = now;
  const bool grace = in.bus_off || now - started_ < policy_.startup_grace ||
                     (bus_back_at_ >= 0 && now - bus_back_at_ < policy_.recovery_grace);

  const bool spool_bad = (in.spool_offline || in.spool_stale) && !grace;
  track(spool_bad, now, spool_bad_since_);
  track(in.snag, now, snag_since_);

  std::uint32_t rth = 0;
  if (!grace && in.esc_offline) rth |= kEscOffline;
  if (!grace && in.esc_stale) rth |= kEscStale;
  if (in.esc_errors) rth |= kEscErrors;
  if (in.esc_over_temp) rth |= kEscOverTemp;
  std::uint32_t hold = 0;
  rt::Nanos escalate = -1;
  auto hold_for = [&](bool on, std::uint32_t bits, rt::Nanos since, rt::Nanos limit) {
    if (!on) return;
    if (now - since >= limit) {
      rth |= bits;
      return;
    }
    hold |= bits;
    if (escalate < 0 || since + limit < escalate) escalate = since + limit;
  };
  hold_for(spool_bad, r & (kSpoolOffline | kSpoolStale), spool_bad_since_, policy_.spool_hold_for);
  hold_for(in.snag, kSnag, snag_since_, policy_.snag_hold_for);
  hold_for(in.bus_off, kBusOff, bus_off_since_, policy_.bus_off_for);

  if (h_.action == SafeAction::ReturnHome) {
    h_.cause |= rth;  // latched until acknowledge()
    h_.escalate_at = -1;
  } else if (rth) {
    h_.action = SafeAction::ReturnHome;
    h_.cause = rth;
    h_.action_since = now;
    h_.escalate_at = -1;
    ++h_.return_homes;
  } else if (hold) {
    if (h_.action != SafeAction::Hold) {
      h_.action_since = now;
      ++h_.holds;
    }
    h_.action = SafeAction::Hold;
    h_.cause = hold;
    h_.escalate_at = escalate;
  } else {
    if (h_.action != SafeAction::None) h_.action_since = now;
    h_.action = SafeAction::None;
    h_.cause = 0;
    h_.escalate_at = -1;
  }
  h_.spool_hold = h_.action == SafeAction::Hold;
  return h_;
}

void HealthSupervisor::acknowledge() {
  if (h_.action != SafeAction::ReturnHome) return;
  h_.action = SafeAction::None;
  h_.cause = 0;
}

}  // namespace tape::fi
