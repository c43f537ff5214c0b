// The simulated CAN bus (see tape/hal/sim/can_bus.h for the model).
#include "tape/hal/sim/can_bus.h"

#include <limits>

namespace tape::hal {

namespace {
constexpr rt::Nanos kNever = std::numeric_limits<rt::Nanos>::max();

bool in_window(rt::Nanos t, rt::Nanos from, rt::Nanos until) { return from >= 0 && t >= from && t < until; }
}  // namespace

SendResult SimCanBus::send(const CanFrame& frame, rt::Nanos now, rt::Nanos deadline) {
  if (!is_valid(frame)) {
    ++stats_.tx_errors;
    return SendResult::Invalid;
  }
  if (state_ == ErrorState::BusOff) {
    ++stats_.tx_errors;
    return SendResult::BusOff;
  }
  if (!tx_.push(TxItem{frame, now, deadline})) {
    ++stats_.tx_full;
    return SendResult::Full;
  }
  return SendResult::Sent;
}

bool SimCanBus::receive(CanFrame& out) {
  if (rx_.empty() || rx_[0].timestamp > bus_->now_) return false;
  return rx_.pop(out);
}

void SimCanBus::poll(rt::Nanos now) {
  TxItem it;
  while (!tx_.empty() && tx_[0].deadline < now) {
    tx_.pop(it);
    ++stats_.tx_timeouts;
  }
}

bool SimCanBus::set_filters(std::span<const CanFilter> filters) { return filters_.assign(filters); }

SimCanBus* SimBus::add_node(const char* name) {
  SimCanBus* n = nodes_.emplace_back();
  if (!n) return nullptr;
  n->bus_ = this;
  n->index_ = nodes_.size() - 1;
  n->name_ = name;
  return n;
}

void SimBus::schedule_bus_off(std::size_t node, rt::Nanos at, rt::Nanos duration) {
  if (node >= nodes_.size()) return;
  nodes_[node].busoff_at_ = at;
  nodes_[node].busoff_until_ = at + duration;
}

void SimBus::set_error_state(std::size_t node, ErrorState s) {
  if (node >= nodes_.size() || s == ErrorState::BusOff) return;
  nodes_[node].forced_state_ = s;
  if (nodes_[node].state_ != ErrorState::BusOff) nodes_[node].state_ = s;
}

void SimBus::update_states(rt::Nanos t) {
  for (SimCanBus& n : nodes_) {
    const bool off = in_window(t, n.busoff_at_, n.busoff_until_);
    const ErrorState s = off ? ErrorState::BusOff : n.forced_state_;
    if (s == ErrorState::BusOff && n.state_ != ErrorState::BusOff) {
      ++n.stats_.bus_off_count;
      ++n.stats_.errors;
    }
    n.state_ = s;
  }
}

bool SimBus::babbler_ready(rt::Nanos t) const {
  return faults_.babble_load > 0.0 && t >= faults_.babble_at && t < faults_.babble_at + faults_.babble_for;
}

void SimBus::transmit(const CanFrame& f, std::size_t from, rt::Nanos start) {
  const rt::Nanos d = frame_time(f.dlc);
  const rt::Nanos end = start + d;
  bus_free_ = end;
  ++stats_.frames;
  stats_.busy += d;
  for (std::size_t r = 0; r < nodes_.size(); ++r) {
    if (r == from) continue;
    SimCanBus& rx = nodes_[r];
    if (in_window(end, rx.busoff_at_, rx.busoff_until_)) continue;  // not on the bus
    if (!rx.filters_.matches(f.id)) {
      ++rx.stats_.rx_filtered;
      continue;
    }
    if (faults_.loss > 0.0 && rng_.uniform01() < faults_.loss) {
      ++stats_.lost;
      continue;
    }
    CanFrame g = f;
    if (faults_.corrupt > 0.0 && rng_.uniform01() < faults_.corrupt && g.dlc > 1) {
      const std::uint32_t bit = rng_.below(static_cast<std::uint32_t>(g.dlc - 1) * 8u);
      g.data[bit / 8] = static_cast<std::uint8_t>(g.data[bit / 8] ^ (1u << (bit % 8)));
      ++stats_.corrupted;
    }
    rt::Nanos at = end + faults_.delay;
    if (faults_.jitter > 0) at += static_cast<rt::Nanos>(rng_.uniform01() * static_cast<double>(faults_.jitter));
    if (at < rx.last_delivery_) at = rx.last_delivery_;
    rx.last_delivery_ = at;
    g.timestamp = at;
    if (!rx.rx_.push(g)) {
      ++rx.stats_.rx_overruns;
      continue;
    }
    ++rx.stats_.rx;
  }
}

void SimBus::advance(rt::Nanos now) {
  if (now < now_) return;
  const std::size_t babbler = nodes_.size();  // pseudo-index, loses ties
  for (;;) {
    rt::Nanos best_t = kNever;
    std::size_t best = babbler + 1;
    std::uint32_t best_id = 0;
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      SimCanBus& n = nodes_[i];
      while (!n.tx_.empty()) {
        rt::Nanos c = n.tx_[0].ready > bus_free_ ? n.tx_[0].ready : bus_free_;
        if (in_window(c, n.busoff_at_, n.busoff_until_)) c = n.busoff_until_;
        if (n.tx_[0].deadline < c) {  // it would start too late: dropped, as the real backend does
          if (c > now) break;          // decided later, when time gets there
          SimCanBus::TxItem dead;
          n.tx_.pop(dead);
          ++n.stats_.tx_timeouts;
          continue;
        }
        const std::uint32_t id = n.tx_[0].frame.id;
        if (c < best_t || (c == best_t && id < best_id)) {
          best_t = c;
          best = i;
          best_id = id;
        }
        break;
      }
    }
    if (faults_.babble_load > 0.0) {
      rt::Nanos c = babble_next_ > bus_free_ ? babble_next_ : bus_free_;
      if (c < faults_.babble_at) c = faults_.babble_at;
      if (babbler_ready(c) && (c < best_t || (c == best_t && faults_.babble_id < best_id))) {
        best_t = c;
        best = babbler;
        best_id = faults_.babble_id;
      }
    }
    if (best_t == kNever || best_t > now) break;
    update_states(best_t);
    if (best == babbler) {
      CanFrame f;
      f.id = faults_.babble_id;
      f.dlc = 8;
      for (std::uint8_t k = 0; k < 8; ++k) f.data[k] = static_cast<std::uint8_t>(0xA5 ^ k);
      ++stats_.babble_frames;
      transmit(f, babbler, best_t);
      const double gap = static_cast<double>(frame_time(8)) * (1.0 / faults_.babble_load - 1.0);
      babble_next_ = bus_free_ + static_cast<rt::Nanos>(gap);
    } else {
      SimCanBus& n = nodes_[best];
      SimCanBus::TxItem it;
      n.tx_.pop(it);
      ++n.stats_.tx;
      transmit(it.frame, best, best_t);
    }
  }
  now_ = now;
  update_states(now);
}

}  // namespace tape::hal
