// The ESC bank (see tape/fi/esc_bank.h).
#include "tape/fi/esc_bank.h"

#include <cmath>

namespace tape::fi {

EscBank::EscBank(const EscBankConfig& c) : cfg_(c) {
  if (cfg_.count > EscBankConfig::kMaxEscs) cfg_.count = EscBankConfig::kMaxEscs;
  for (std::size_t i = 0; i < cfg_.count; ++i) escs_[i].node_id = cfg_.node_ids[i];
}

int EscBank::index_of(std::uint8_t node) const {
  for (std::size_t i = 0; i < cfg_.count; ++i)
    if (cfg_.node_ids[i] == node) return static_cast<int>(i);
  return -1;
}

bool EscBank::on_status(std::uint8_t node, const dronecan::EscStatus& s, rt::Nanos t) {
  const int i = index_of(node);
  if (i < 0) return false;
  EscState& e = escs_[i];
  auto& ring = err_[i];
  if (e.have_status && s.error_count < e.last.error_count) ring.clear();  // the ESC restarted
  if (ring.empty() || t - ring.newest().t >= rt::kSecond) ring.push_overwrite(ErrSample{t, s.error_count});
  e.have_status = true;
  e.last = s;
  e.status_time = t;
  ++e.statuses;
  return true;
}

void EscBank::update(rt::Nanos now, const dronecan::NodeMonitor& nodes) {
  for (std::size_t i = 0; i < cfg_.count; ++i) {
    EscState& e = escs_[i];
    e.online = nodes.online(e.node_id, now);
    e.stale = !e.have_status || now - e.status_time > cfg_.stale_after;
    e.over_temperature = e.have_status && std::isfinite(e.last.temperature) &&
                         static_cast<double>(e.last.temperature) > cfg_.max_temperature;
    e.errors_rising = false;
    const auto& ring = err_[i];
    for (std::size_t k = 0; k < ring.size(); ++k) {
      if (now - ring[k].t > cfg_.error_window) continue;
      e.errors_rising = e.last.error_count - ring[k].count > cfg_.error_rise_limit;
      break;
    }
  }
}

bool EscBank::any_offline() const {
  for (std::size_t i = 0; i < cfg_.count; ++i)
    if (!escs_[i].online) return true;
  return false;
}
bool EscBank::any_stale() const {
  for (std::size_t i = 0; i < cfg_.count; ++i)
    if (escs_[i].stale) return true;
  return false;
}
bool EscBank::any_over_temperature() const {
  for (std::size_t i = 0; i < cfg_.count; ++i)
    if (escs_[i].over_temperature) return true;
  return false;
}
bool EscBank::any_errors_rising() const {
  for (std::size_t i = 0; i < cfg_.count; ++i)
    if (escs_[i].errors_rising) return true;
  return false;
}

}  // namespace tape::fi
