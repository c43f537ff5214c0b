// The lock-step CAN rig (see tape/hil/can_rig.h).
#include "tape/hil/can_rig.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace tape::hil {

namespace {
bool number(std::string_view v, double& out) {
  const std::string s(v);
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size() && std::isfinite(out);
}
}  // namespace

bool parse_can_faults(std::string_view s, CanFaults& out, std::string& err) {
  CanFaults f;
  while (!s.empty()) {
    const std::size_t comma = s.find(',');
    std::string_view item = s.substr(0, comma);
    s = comma == std::string_view::npos ? std::string_view{} : s.substr(comma + 1);
    if (item.empty()) {
      err = "--can-faults: empty item (two commas, or a comma at the end)";
      return false;
    }
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos) {
      err = "--can-faults: '" + std::string(item) + "': expected key=value";
      return false;
    }
    const std::string key(item.substr(0, eq));
    const std::string_view val = item.substr(eq + 1);
    auto bad = [&](const char* what) {
      err = "--can-faults: " + std::string(item) + ": " + what;
      return false;
    };
    double x = 0;
    if (key == "busoff_node") {
      if (val == "ours") {
        f.busoff_node = 0;
      } else if (val == "spool") {
        f.busoff_node = 1;
      } else if (val.size() >= 4 && val.substr(0, 3) == "esc" && number(val.substr(3), x) && x >= 0 && x < 8 &&
                 x == std::floor(x)) {
        f.busoff_node = 2 + static_cast<int>(x);
      } else {
        return bad("must be ours, spool or escK (K = 0..7)");
      }
      continue;
    }
    if (!number(val, x)) return bad("not a number");
    if (key == "loss" || key == "corrupt" || key == "babble") {
      if (x < 0 || x > 1) return bad("must be in [0, 1]");
      (key == "loss" ? f.loss : key == "corrupt" ? f.corrupt : f.babble) = x;
    } else if (key == "jitter_us" || key == "delay_us") {
      if (x < 0 || x > 1e7) return bad("must be in [0, 10000000] microseconds");
      (key == "jitter_us" ? f.jitter : f.delay) = static_cast<rt::Nanos>(x * 1e3);
    } else if (key == "busoff_at" || key == "busoff_for" || key == "babble_at" || key == "babble_for") {
      if (x < 0 || x > 1e6) return bad("must be in [0, 1000000] seconds");
      const rt::Nanos t = rt::from_seconds(x);
      if (key == "busoff_at") f.busoff_at = t;
      if (key == "busoff_for") f.busoff_for = t;
      if (key == "babble_at") f.babble_at = t;
      if (key == "babble_for") f.babble_for = t;
    } else if (key == "seed") {
      if (x < 0 || x > 9.007199254740992e15 || x != std::floor(x)) return bad("must be a whole number >= 0");
      f.seed = static_cast<std::uint64_t>(x);
    } else {
      err = "--can-faults: unknown key '" + key +
            "' (known: loss, corrupt, delay_us, jitter_us, busoff_at, busoff_for, busoff_node, babble, babble_at, "
            "babble_for, seed)";
      return false;
    }
  }
  if (f.busoff_for > 0 && f.busoff_at < 0) {
    err = "--can-faults: busoff_for given without busoff_at";
    return false;
  }
  out = f;
  return true;
}

CanRigConfig::CanRigConfig() {
  spool.node_id = node.spool.node_id;
  spool.actuator_id = node.spool.actuator_id;
  esc_count = node.escs.count;
  for (std::size_t i = 0; i < esc_count; ++i) {
    escs[i].node_id = node.escs.node_ids[i];
    escs[i].esc_index = static_cast<std::uint8_t>(i);
    escs[i].phase = static_cast<std::uint32_t>(i * 11);
  }
}

CanRig::CanRig(const CanRigConfig& cfg) : cfg_(cfg) {
  if (cfg_.esc_count > fi::EscBankConfig::kMaxEscs) cfg_.esc_count = fi::EscBankConfig::kMaxEscs;
  bus_ = std::make_unique<hal::SimBus>(cfg_.faults.seed);
  hal::SimFaults sf;
  sf.loss = cfg_.faults.loss;
  sf.corrupt = cfg_.faults.corrupt;
  sf.delay = cfg_.faults.delay;
  sf.jitter = cfg_.faults.jitter;
  sf.babble_load = cfg_.faults.babble;
  sf.babble_at = cfg_.faults.babble_at;
  sf.babble_for = cfg_.faults.babble_for;
  bus_->set_faults(sf);
  hal::SimCanBus* ours = bus_->add_node("tape");
  hal::SimCanBus* spool = bus_->add_node("spool");
  node_ = std::make_unique<fi::CanNode>(*ours, cfg_.node);
  spool_ = std::make_unique<SpoolEmulator>(*spool, cfg_.spool);
  static const char* const kEscNames[] = {"esc0", "esc1", "esc2", "esc3", "esc4", "esc5", "esc6", "esc7"};
  for (std::size_t i = 0; i < cfg_.esc_count; ++i)
    escs_[i] = std::make_unique<EscEmulator>(*bus_->add_node(kEscNames[i]), cfg_.escs[i]);
  if (cfg_.faults.busoff_at >= 0 && static_cast<std::size_t>(cfg_.faults.busoff_node) < bus_->node_count())
    bus_->schedule_bus_off(static_cast<std::size_t>(cfg_.faults.busoff_node), cfg_.faults.busoff_at,
                           cfg_.faults.busoff_for);
}

const CanRigState& CanRig::step(rt::Nanos now, double model_len, double geometric_len) {
  bus_->advance(now);
  spool_->step(now, geometric_len);
  for (std::size_t i = 0; i < cfg_.esc_count; ++i) escs_[i]->step(now);
  node_->step(now, model_len);
  const fi::SpoolState& s = node_->spool();
  if (s.command_time != last_command_) {
    last_command_ = s.command_time;
    if (s.command_status_time >= 0) {
      const rt::Nanos sent = spool_->status_sent_before(s.command_status_time);
      if (sent >= 0) latency_.record(s.command_time - sent);
    }
  }
  state_.spool = s;
  state_.health = node_->health();
  state_.true_paid_out = spool_->paid_out();
  state_.true_tension = spool_->tension();
  state_.bus_state = node_->bus().error_state();
  return state_;
}

}  // namespace tape::hil
