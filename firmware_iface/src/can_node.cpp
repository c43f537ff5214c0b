// The flight computer's CAN node (see tape/fi/can_node.h).
#include "tape/fi/can_node.h"

namespace tape::fi {

using namespace dronecan;

CanNode::CanNode(hal::CanBus& bus, const CanNodeConfig& cfg)
    : bus_(bus), cfg_(cfg), tx_(cfg.node_id), spool_(cfg.spool), escs_(cfg.escs), health_(cfg.policy) {}

bool CanNode::configured(std::uint8_t node) const {
  return node != cfg_.node_id && (node == cfg_.spool.node_id || escs_.index_of(node) >= 0);
}

void CanNode::dispatch(const RxTransfer& t) {
  ++stats_.transfers;
  const bool ours = configured(t.source);
  if (t.type == &kNodeStatusType) {  // tracked for every node, foreign or not
    NodeStatus s;
    if (!decode(t.payload, t.len, s)) {
      ++stats_.decode_errors;
      return;
    }
    nodes_.on_status(t.source, s, t.last_timestamp);
    if (!ours) ++stats_.foreign;
    return;
  }
  if (!ours) {
    ++stats_.foreign;
    return;
  }
  nodes_.on_transfer(t.source, t.last_timestamp);
  if (t.type == &kActuatorStatusType && t.source == cfg_.spool.node_id) {
    ActuatorStatus s;
    if (!decode(t.payload, t.len, s)) {
      ++stats_.decode_errors;
      return;
    }
    spool_.on_status(s, t.last_timestamp);
  } else if (t.type == &kEscStatusType && escs_.index_of(t.source) >= 0) {
    EscStatus s;
    if (!decode(t.payload, t.len, s)) {
      ++stats_.decode_errors;
      return;
    }
    escs_.on_status(t.source, s, t.last_timestamp);
  } else {
    ++stats_.ignored;
  }
}

const DeviceHealth& CanNode::step(rt::Nanos now, double model_tether_length) {
  if (start_ < 0) {
    start_ = now;
    next_status_ = now;
    last_expire_ = now;
  }
  bus_.poll(now);
  std::size_t n = 0;
  hal::CanFrame f;
  while (n < cfg_.max_rx_per_step && bus_.receive(f)) {
    ++n;
    ++stats_.frames;
    RxTransfer t;
    if (rx_.accept(f, t) == RxStatus::Complete) dispatch(t);
  }
  if (n == cfg_.max_rx_per_step) ++stats_.rx_budget_hits;
  if (now - last_expire_ >= 100 * rt::kMillisecond) {
    rx_.expire(now);
    last_expire_ = now;
  }

  spool_.observe(now, model_tether_length);
  escs_.update(now, nodes_);
  const hal::ErrorState es = bus_.error_state();
  const hal::CanStats bs = bus_.stats();
  HealthInputs in;
  in.spool_offline = !nodes_.online(cfg_.spool.node_id, now);
  in.spool_stale = spool_.state().stale;
  in.snag = spool_.state().snag;
  in.esc_offline = escs_.any_offline();
  in.esc_stale = escs_.any_stale();
  in.esc_errors = escs_.any_errors_rising();
  in.esc_over_temp = escs_.any_over_temperature();
  in.bus_off = es == hal::ErrorState::BusOff;
  in.bus_degraded = es == hal::ErrorState::Warning || es == hal::ErrorState::Passive;
  in.foreign_frames = stats_.foreign;
  in.rx_errors = rx_.stats().frame_errors();
  in.tx_drops = bs.tx_timeouts + bs.tx_full;
  const DeviceHealth& h = health_.update(now, in);

  const rt::Nanos deadline = now + cfg_.tx_deadline;
  ActuatorArrayCommand cmd;
  if (spool_.command(now, h.spool_hold || hold_, cmd)) {
    std::uint8_t buf[ActuatorArrayCommand::kMax * 4];
    std::size_t len = 0;
    if (encode(cmd, buf, sizeof buf, len))
      spool_.note_sent(tx_.publish(bus_, kActuatorArrayCommandType, cfg_.command_priority, buf, len, now, deadline));
  }
  if (now >= next_status_) {
    NodeStatus s;
    s.uptime_sec = static_cast<std::uint32_t>((now - start_) / rt::kSecond);
    s.health = h.action == SafeAction::None ? NodeStatus::kHealthOk
               : h.action == SafeAction::Hold ? NodeStatus::kHealthWarning
                                              : NodeStatus::kHealthError;
    s.mode = NodeStatus::kModeOperational;
    std::uint8_t buf[8];
    std::size_t len = 0;
    encode(s, buf, sizeof buf, len);
    if (tx_.publish(bus_, kNodeStatusType, cfg_.status_priority, buf, len, now, deadline)) ++stats_.node_status_sent;
    next_status_ += cfg_.node_status_period;
    if (next_status_ <= now) next_status_ = now + cfg_.node_status_period;
  }
  return h;
}

}  // namespace tape::fi
