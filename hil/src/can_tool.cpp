// `tape can decode` and `tape can encode` (see tape/hil/can_tool.h).
#include "tape/hil/can_tool.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <utility>

#include "commands.h"
#include "tape/fi/dronecan/candump.h"
#include "tape/fi/dronecan/transport.h"
#include "tape/hil/can_rig.h"
#include "tape/rt/alloc_guard.h"

namespace tape::hil {

using namespace fi::dronecan;
using json = Json;

namespace {
double f64(float f) { return static_cast<double>(f); }
}  // namespace

bool fields_to_json(const DataType& type, const std::uint8_t* p, std::size_t len, json& out) {
  out = json::object();
  if (&type == &kNodeStatusType) {
    NodeStatus m;
    if (!decode(p, len, m)) return false;
    out = {{"uptime_sec", m.uptime_sec}, {"health", m.health}, {"mode", m.mode}, {"sub_mode", m.sub_mode},
           {"vendor_specific_status_code", m.vendor_specific_status_code}};
  } else if (&type == &kEscRawCommandType) {
    EscRawCommand m;
    if (!decode(p, len, m)) return false;
    json cmd = json::array();
    for (std::size_t i = 0; i < m.count; ++i) cmd.push_back(m.cmd[i]);
    out = {{"cmd", cmd}};
  } else if (&type == &kEscStatusType) {
    EscStatus m;
    if (!decode(p, len, m)) return false;
    out = {{"error_count", m.error_count}, {"voltage", f64(m.voltage)}, {"current", f64(m.current)},
           {"temperature", f64(m.temperature)}, {"rpm", m.rpm}, {"power_rating_pct", m.power_rating_pct},
           {"esc_index", m.esc_index}};
  } else if (&type == &kActuatorArrayCommandType) {
    ActuatorArrayCommand m;
    if (!decode(p, len, m)) return false;
    json cmds = json::array();
    for (std::size_t i = 0; i < m.count; ++i)
      cmds.push_back({{"actuator_id", m.commands[i].actuator_id}, {"command_type", m.commands[i].command_type},
                      {"command_value", f64(m.commands[i].command_value)}});
    out = {{"commands", cmds}};
  } else if (&type == &kActuatorStatusType) {
    ActuatorStatus m;
    if (!decode(p, len, m)) return false;
    out = {{"actuator_id", m.actuator_id}, {"position", f64(m.position)}, {"force", f64(m.force)},
           {"speed", f64(m.speed)}, {"power_rating_pct", m.power_rating_pct}};
  } else {
    return false;
  }
  return true;
}

DecodeSummary decode_candump(std::istream& in, std::ostream& out) {
  DecodeSummary sum;
  auto rx = std::make_unique<Reassembler>();
  // Transfers in progress, by (source, type id): the line of their first frame.
  std::map<std::pair<int, int>, std::uint64_t> open;
  auto emit = [&](const json& j) { out << j.dump() << '\n'; };
  auto error = [&](json j) {
    ++sum.errors;
    emit(j);
  };
  // Transfers the reassembler no longer holds (abandoned: timed out, interrupted) are reported,
  // except `skip`, whose fate this frame's own line reports.
  auto reconcile = [&](std::pair<int, int> skip, std::uint64_t line, const char* why) {
    for (auto it = open.begin(); it != open.end();) {
      bool still = false;
      rx->for_each_pending([&](const Reassembler::Pending& p) {
        if (p.source == it->first.first && p.type->id == it->first.second) still = true;
      });
      if (still || it->first == skip) {
        ++it;
        continue;
      }
      const DataType* t = find_message_type(static_cast<std::uint16_t>(it->first.second));
      error({{"error", why}, {"line", it->second}, {"type", t ? t->name : "?"}, {"source", it->first.first},
             {"abandoned_at_line", line}});
      it = open.erase(it);
    }
  };

  std::string text;
  std::uint64_t line = 0;
  while (std::getline(in, text)) {
    ++line;
    ++sum.lines;
    LogFrame lf;
    const char* why = nullptr;
    if (!parse_candump_line(text, lf, &why)) {
      error({{"error", std::string("malformed line: ") + why}, {"line", line}});
      continue;
    }
    ++sum.frames;
    rx->expire(lf.timestamp);
    const CanId id = parse_id(lf.frame.id);
    const std::pair<int, int> key{id.source, id.type_id};
    RxTransfer t;
    RxError e = RxError::None;
    const RxStatus st = rx->accept(lf.frame, t, &e);
    const bool start = lf.frame.dlc > 0 && parse_tail(lf.frame.data[lf.frame.dlc - 1]).start;
    const auto was_open = open.find(key);
    const std::uint64_t first_line = was_open != open.end() ? was_open->second : line;
    if (st == RxStatus::Pending) {
      if (start && was_open != open.end()) {
        const DataType* ty = find_message_type(static_cast<std::uint16_t>(key.second));
        error({{"error", "incomplete transfer (a new transfer started before its end)"},
               {"line", was_open->second}, {"type", ty ? ty->name : "?"}, {"source", key.first},
               {"abandoned_at_line", line}});
      }
      if (start) open[key] = line;
      reconcile(key, line, "incomplete transfer (timed out)");
      continue;
    }
    if (st == RxStatus::Rejected) {
      char hex[12];
      std::snprintf(hex, sizeof hex, "%08X", static_cast<unsigned>(lf.frame.id));
      json j = {{"error", to_string(e)}, {"line", line}, {"can_id", hex}, {"priority", id.priority}};
      if (id.kind != FrameKind::Service) j["source"] = id.source;
      if (const DataType* ty = id.kind == FrameKind::Message ? find_message_type(id.type_id) : nullptr)
        j["type"] = ty->name;
      else if (id.kind == FrameKind::Message)
        j["type_id"] = id.type_id;
      else
        j["kind"] = id.kind == FrameKind::Service ? "service" : "anonymous";
      if (lf.frame.dlc > 0) j["transfer_id"] = parse_tail(lf.frame.data[lf.frame.dlc - 1]).transfer_id;
      // A rejection that ended the transfer in progress: report its first line with it.
      bool still = false;
      rx->for_each_pending([&](const Reassembler::Pending& p) {
        if (p.source == key.first && p.type->id == key.second) still = true;
      });
      if (was_open != open.end() && !still) {
        j["first_line"] = first_line;
        open.erase(was_open);
      }
      error(j);
      reconcile(key, line, "incomplete transfer (timed out)");
      continue;
    }
    // Complete.
    if (was_open != open.end()) open.erase(was_open);
    reconcile(key, line, "incomplete transfer (timed out)");
    json fields;
    const bool ok = fields_to_json(*t.type, t.payload, t.len, fields);
    json j = {{"type", t.type->name}, {"source", t.source}, {"transfer_id", t.transfer_id},
              {"priority", t.priority}, {"timestamp", rt::to_seconds(t.timestamp)}, {"line", first_line}};
    if (!ok) {
      j["error"] = "payload of " + std::to_string(t.len) + " bytes does not decode as " + t.type->name;
      j["line"] = line;
      j["first_line"] = first_line;
      error(j);
      continue;
    }
    j["fields"] = fields;
    ++sum.transfers;
    emit(j);
  }
  for (const auto& [key, first] : open) {
    const DataType* t = find_message_type(static_cast<std::uint16_t>(key.second));
    error({{"error", "incomplete transfer at the end of the input"}, {"line", first},
           {"type", t ? t->name : "?"}, {"source", key.first}});
  }
  return sum;
}

// ---- encode --------------------------------------------------------------------------------------

namespace {
struct FieldReader {
  const json& fields;
  const char* type;
  std::string& err;
  bool ok = true;

  const json* get(const char* name) const {
    auto it = fields.find(name);
    return it == fields.end() ? nullptr : &*it;
  }
  bool fail(const std::string& m) {
    if (ok) err = std::string("can encode: ") + type + ": " + m;
    ok = false;
    return false;
  }
  template <typename T>
  T integer(const json& v, const std::string& name, long long lo, long long hi) {
    if (!v.is_number_integer()) {
      fail("field " + name + ": " + v.dump() + " is not an integer");
      return 0;
    }
    const long long x = v.get<long long>();
    if (x < lo || x > hi) {
      fail("field " + name + ": " + std::to_string(x) + " is out of range " + std::to_string(lo) + ".." +
           std::to_string(hi));
      return 0;
    }
    return static_cast<T>(x);
  }
  template <typename T>
  T integer(const char* name, long long lo, long long hi, T dflt = 0) {
    const json* v = get(name);
    return v ? integer<T>(*v, name, lo, hi) : dflt;
  }
  float f16(const json& v, const std::string& name) {
    if (!v.is_number()) {
      fail("field " + name + ": " + v.dump() + " is not a number");
      return 0;
    }
    const double x = v.get<double>();
    if (!std::isfinite(x) || std::fabs(x) > 65504.0) {
      fail("field " + name + ": " + v.dump() + " is beyond float16 (|x| <= 65504)");
      return 0;
    }
    return static_cast<float>(x);
  }
  float f16(const char* name) {
    const json* v = get(name);
    return v ? f16(*v, name) : 0.0f;
  }
};

bool check_names(const json& fields, std::initializer_list<const char*> known, const char* type, std::string& err) {
  for (auto it = fields.begin(); it != fields.end(); ++it) {
    bool found = false;
    for (const char* k : known) found = found || it.key() == k;
    if (!found) {
      std::string list;
      for (const char* k : known) list += (list.empty() ? "" : ", ") + std::string(k);
      err = "can encode: " + std::string(type) + ": unknown field '" + it.key() + "' (fields: " + list + ")";
      return false;
    }
  }
  return true;
}
}  // namespace

bool encode_transfer(const EncodeRequest& req, std::vector<std::string>& lines, std::string& err) {
  const DataType* type = find_message_type(req.type.c_str());
  if (!type) {
    err = "can encode: unknown type '" + req.type +
          "' (known: uavcan.protocol.NodeStatus, uavcan.equipment.esc.RawCommand, uavcan.equipment.esc.Status, "
          "uavcan.equipment.actuator.ArrayCommand, uavcan.equipment.actuator.Status)";
    return false;
  }
  if (req.source < 1 || req.source > 127) {
    err = "can encode: --source " + std::to_string(req.source) + ": a node ID is 1..127";
    return false;
  }
  if (req.priority < 0 || req.priority > 31) {
    err = "can encode: --priority " + std::to_string(req.priority) + ": 0..31";
    return false;
  }
  if (req.transfer_id < 0 || req.transfer_id > 31) {
    err = "can encode: --transfer-id " + std::to_string(req.transfer_id) + ": 0..31";
    return false;
  }
  if (!req.fields.is_object()) {
    err = "can encode: the fields must be a JSON object";
    return false;
  }
  if (req.iface.empty() || req.iface.size() > 15 || req.iface.find_first_of(" \t") != std::string::npos) {
    err = "can encode: --iface '" + req.iface + "': 1..15 characters, no blanks";
    return false;
  }
  if (!std::isfinite(req.timestamp) || req.timestamp < 0 || req.timestamp > 9e9) {
    err = "can encode: --timestamp: seconds in [0, 9e9]";
    return false;
  }
  const json& f = req.fields;
  FieldReader r{f, type->name, err};
  std::uint8_t buf[64];
  std::size_t len = 0;
  bool enc = false;
  if (type == &kNodeStatusType) {
    if (!check_names(f, {"uptime_sec", "health", "mode", "sub_mode", "vendor_specific_status_code"}, type->name, err))
      return false;
    NodeStatus m;
    m.uptime_sec = r.integer<std::uint32_t>("uptime_sec", 0, 0xFFFFFFFFll);
    m.health = r.integer<std::uint8_t>("health", 0, 3);
    m.mode = r.integer<std::uint8_t>("mode", 0, 7);
    m.sub_mode = r.integer<std::uint8_t>("sub_mode", 0, 7);
    m.vendor_specific_status_code = r.integer<std::uint16_t>("vendor_specific_status_code", 0, 0xFFFF);
    enc = r.ok && encode(m, buf, sizeof buf, len);
  } else if (type == &kEscRawCommandType) {
    if (!check_names(f, {"cmd"}, type->name, err)) return false;
    EscRawCommand m;
    if (const json* c = r.get("cmd")) {
      if (!c->is_array() || c->size() > EscRawCommand::kMax) return r.fail("field cmd: a list of at most 20 integers");
      for (std::size_t i = 0; i < c->size(); ++i)
        m.cmd[m.count++] = r.integer<std::int16_t>((*c)[i], "cmd[" + std::to_string(i) + "]", -8192, 8191);
    }
    enc = r.ok && encode(m, buf, sizeof buf, len);
  } else if (type == &kEscStatusType) {
    if (!check_names(f, {"error_count", "voltage", "current", "temperature", "rpm", "power_rating_pct", "esc_index"},
                     type->name, err))
      return false;
    EscStatus m;
    m.error_count = r.integer<std::uint32_t>("error_count", 0, 0xFFFFFFFFll);
    m.voltage = r.f16("voltage");
    m.current = r.f16("current");
    m.temperature = r.f16("temperature");
    m.rpm = r.integer<std::int32_t>("rpm", -131072, 131071);
    m.power_rating_pct = r.integer<std::uint8_t>("power_rating_pct", 0, 127);
    m.esc_index = r.integer<std::uint8_t>("esc_index", 0, 31);
    enc = r.ok && encode(m, buf, sizeof buf, len);
  } else if (type == &kActuatorArrayCommandType) {
    if (!check_names(f, {"commands"}, type->name, err)) return false;
    ActuatorArrayCommand m;
    if (const json* c = r.get("commands")) {
      if (!c->is_array() || c->size() > ActuatorArrayCommand::kMax)
        return r.fail("field commands: a list of at most 15 {actuator_id, command_type, command_value}");
      for (std::size_t i = 0; i < c->size(); ++i) {
        const json& o = (*c)[i];
        const std::string at = "commands[" + std::to_string(i) + "]";
        if (!o.is_object()) return r.fail("field " + at + ": not an object");
        for (auto it = o.begin(); it != o.end(); ++it)
          if (it.key() != "actuator_id" && it.key() != "command_type" && it.key() != "command_value")
            return r.fail("field " + at + ": unknown member '" + it.key() + "'");
        ActuatorCommand& cmd = m.commands[m.count++];
        if (o.contains("actuator_id")) cmd.actuator_id = r.integer<std::uint8_t>(o["actuator_id"], at + ".actuator_id", 0, 255);
        if (o.contains("command_type")) cmd.command_type = r.integer<std::uint8_t>(o["command_type"], at + ".command_type", 0, 255);
        if (o.contains("command_value")) cmd.command_value = r.f16(o["command_value"], at + ".command_value");
      }
    }
    enc = r.ok && encode(m, buf, sizeof buf, len);
  } else if (type == &kActuatorStatusType) {
    if (!check_names(f, {"actuator_id", "position", "force", "speed", "power_rating_pct"}, type->name, err)) return false;
    ActuatorStatus m;
    m.actuator_id = r.integer<std::uint8_t>("actuator_id", 0, 255);
    m.position = r.f16("position");
    m.force = r.f16("force");
    m.speed = r.f16("speed");
    m.power_rating_pct = r.integer<std::uint8_t>("power_rating_pct", 0, 127, ActuatorStatus::kPowerUnknown);
    enc = r.ok && encode(m, buf, sizeof buf, len);
  }
  if (!r.ok) return false;
  if (!enc) {
    err = "can encode: " + std::string(type->name) + ": cannot encode";
    return false;
  }
  hal::CanFrame frames[16];
  const std::size_t n = Transmitter::make_frames(
      message_id(static_cast<std::uint8_t>(req.priority), type->id, static_cast<std::uint8_t>(req.source)),
      type->signature, static_cast<std::uint8_t>(req.transfer_id), buf, len, frames);
  LogFrame lf;
  std::snprintf(lf.iface, sizeof lf.iface, "%s", req.iface.c_str());
  lf.timestamp = static_cast<rt::Nanos>(std::llround(req.timestamp * 1e6)) * rt::kMicrosecond;
  for (std::size_t k = 0; k < n; ++k) {
    lf.frame = frames[k];
    char line[96];
    if (format_candump_line(lf, line, sizeof line) == 0) {
      err = "can encode: line too long";
      return false;
    }
    lines.emplace_back(line);
  }
  return true;
}

// ---- the subcommands -----------------------------------------------------------------------------

namespace {
struct DecodeOptions {
  std::string file;
  bool strict = false;
};
struct RigOptions {
  double duration = 600.0;
  int step_us = 1000;
  std::string faults;
  std::uint64_t seed = 0;  // 0: the --can-faults seed
};
struct EncodeOptions {
  EncodeRequest req;
  std::string json_fields;
  std::vector<std::string> fields;
};

int run_decode(const DecodeOptions& o) {
  DecodeSummary s;
  if (o.file.empty() || o.file == "-") {
    s = decode_candump(std::cin, std::cout);
    if (std::cin.bad()) {
      std::fprintf(stderr, "tape: error: can decode: standard input: read error\n");
      return 1;
    }
  } else {
    std::error_code ec;
    if (std::filesystem::is_directory(o.file, ec)) {
      std::fprintf(stderr, "tape: error: can decode: %s: is a directory\n", o.file.c_str());
      return 1;
    }
    std::ifstream f(o.file);
    if (!f) {
      std::fprintf(stderr, "tape: error: can decode: %s: cannot open\n", o.file.c_str());
      return 1;
    }
    s = decode_candump(f, std::cout);
    if (f.bad()) {
      std::fprintf(stderr, "tape: error: can decode: %s: read error after line %llu\n", o.file.c_str(),
                   static_cast<unsigned long long>(s.lines));
      return 1;
    }
  }
  std::cout.flush();
  if (!std::cout) {
    std::fprintf(stderr, "tape: error: can decode: cannot write the output\n");
    return 1;
  }
  if (o.strict && s.errors > 0) {
    std::fprintf(stderr, "tape: error: can decode: %llu errors in %llu lines (--strict)\n",
                 static_cast<unsigned long long>(s.errors), static_cast<unsigned long long>(s.lines));
    return 2;
  }
  return 0;
}

int run_encode(EncodeOptions o) {
  std::string err;
  if (!o.json_fields.empty()) {
    o.req.fields = json::parse(o.json_fields, nullptr, false);
    if (o.req.fields.is_discarded() || !o.req.fields.is_object()) {
      std::fprintf(stderr, "tape: error: can encode: --json: not a JSON object\n");
      return 1;
    }
  }
  for (const std::string& kv : o.fields) {
    const std::size_t eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) {
      std::fprintf(stderr, "tape: error: can encode: '%s': expected FIELD=VALUE\n", kv.c_str());
      return 1;
    }
    json v = json::parse(kv.substr(eq + 1), nullptr, false);
    if (v.is_discarded()) {
      std::fprintf(stderr, "tape: error: can encode: field %s: '%s' is not a JSON value\n", kv.substr(0, eq).c_str(),
                   kv.substr(eq + 1).c_str());
      return 1;
    }
    o.req.fields[kv.substr(0, eq)] = v;
  }
  std::vector<std::string> lines;
  if (!encode_transfer(o.req, lines, err)) {
    std::fprintf(stderr, "tape: error: %s\n", err.c_str());
    return 1;
  }
  for (const std::string& l : lines) std::cout << l << '\n';
  std::cout.flush();
  return std::cout ? 0 : 1;
}
// A lock-step flight out and back (model tether 5..25 m, period 120 s; the planner holds on Hold
// and ReturnHome) under the given faults; prints the outcome as one JSON object.
int run_rig(const RigOptions& o) {
  CanRigConfig cfg;
  std::string err;
  if (!parse_can_faults(o.faults, cfg.faults, err)) {
    std::fprintf(stderr, "tape: error: can rig: %s\n", err.c_str());
    return 1;
  }
  if (o.seed) cfg.faults.seed = o.seed;
  auto flight = [](rt::Nanos t) { return 15.0 - 10.0 * std::cos(2.0 * 3.14159265358979 * rt::to_seconds(t) / 120.0); };
  cfg.spool.initial_paid_out = flight(0);
  auto rig = std::make_unique<CanRig>(cfg);
  const rt::Nanos step = static_cast<rt::Nanos>(o.step_us) * rt::kMicrosecond;
  const rt::Nanos end = rt::from_seconds(o.duration);
  double model = flight(0), worst = 0.0;
  rt::Nanos not_none = 0, first_rth = -1;
  std::uint32_t reasons = 0;
  const rt::Nanos wall0 = rt::monotonic_now();
  rt::AllocGuard guard;
  for (rt::Nanos t = 0; t < end; t += step) {
    if (rig->state().health.action == fi::SafeAction::None) model = flight(t);
    const CanRigState& s = rig->step(t, model, model);
    if (s.health.action != fi::SafeAction::None) not_none += step;
    if (first_rth < 0 && s.health.action == fi::SafeAction::ReturnHome) first_rth = t;
    if (t >= cfg.node.policy.startup_grace) reasons |= s.health.reasons;  // after the devices announced themselves
    worst = std::fmax(worst, std::fabs(model - s.true_paid_out));
  }
  const std::uint64_t allocs = guard.allocations();
  const double wall = rt::to_seconds(rt::monotonic_now() - wall0);
  const auto& h = rig->state().health;
  const auto& rx = rig->node().rx_stats();
  const auto& lat = rig->status_to_command();
  json reason_names = json::array();
  for (int b = 0; b < fi::health::kCount; ++b)
    if (reasons & (1u << b)) reason_names.push_back(fi::health::name(1u << b));
  json out = {{"duration_s", o.duration}, {"step_us", o.step_us}, {"faults", o.faults},
              {"seed", cfg.faults.seed}, {"wall_s", wall},
              {"holds", h.holds}, {"return_homes", h.return_homes},
              {"first_return_home_s", first_rth < 0 ? json(nullptr) : json(rt::to_seconds(first_rth))},
              {"time_not_none_s", rt::to_seconds(not_none)}, {"snags", rig->node().spool().snags},
              {"reasons_seen", reason_names}, {"worst_model_minus_paid_out_m", worst},
              {"rx", {{"frames", rx.frames}, {"transfers", rx.transfers}, {"frame_errors", rx.frame_errors()},
                      {"bad_crc", rx.bad_crc}, {"bad_toggle", rx.bad_toggle}, {"missed_start", rx.missed_start},
                      {"unexpected_tid", rx.unexpected_tid}, {"timeouts", rx.timeouts}}},
              {"bus", {{"frames", rig->bus().stats().frames}, {"lost", rig->bus().stats().lost},
                       {"corrupted", rig->bus().stats().corrupted}, {"babble_frames", rig->bus().stats().babble_frames},
                       {"our_tx_timeouts", rig->node().bus().stats().tx_timeouts},
                       {"our_bus_off_count", rig->node().bus().stats().bus_off_count}}},
              {"status_to_command_ms", {{"count", lat.count()}, {"p50", static_cast<double>(lat.percentile(0.5)) / 1e6},
                                        {"p99", static_cast<double>(lat.percentile(0.99)) / 1e6},
                                        {"max", static_cast<double>(lat.max()) / 1e6}}},
              {"heap_allocations_in_steps", allocs}};
  std::cout << out.dump() << '\n';
  return 0;
}
}  // namespace

void register_can(CLI::App& app, int& rc) {
  CLI::App* can = app.add_subcommand("can", "DroneCAN logs: decode candump -L logs, encode transfers");
  can->require_subcommand(1);

  auto d = std::make_shared<DecodeOptions>();
  CLI::App* dec = can->add_subcommand("decode", "candump -L log (FILE, or stdin) → one JSON object per line per transfer or error");
  dec->add_option("file", d->file, "the log (default: standard input)");
  dec->add_flag("--strict", d->strict, "exit 2 when any line or transfer did not decode");
  dec->callback([d, &rc] { rc = run_decode(*d); });

  auto e = std::make_shared<EncodeOptions>();
  CLI::App* enc = can->add_subcommand("encode", "one transfer → candump -L lines (replay them with canplayer)");
  enc->add_option("type", e->req.type, "data type: full DSDL name or NodeStatus, esc.RawCommand, esc.Status, actuator.ArrayCommand, actuator.Status")->required();
  enc->add_option("--source", e->req.source, "source node ID (1..127)")->required();
  enc->add_option("--priority", e->req.priority, "priority 0..31 (default 16)");
  enc->add_option("--transfer-id", e->req.transfer_id, "transfer ID 0..31 (default 0)");
  enc->add_option("--iface", e->req.iface, "interface name in the log (default vcan0)");
  enc->add_option("--timestamp", e->req.timestamp, "timestamp in seconds (default 0)");
  enc->add_option("--json", e->json_fields, "the fields as a JSON object (as `tape can decode` prints them)");
  enc->add_option("fields", e->fields, "FIELD=VALUE (VALUE in JSON: 5, 22.5, [0,0,0,0], [{\"actuator_id\":0,…}])");
  enc->callback([e, &rc] { rc = run_encode(*e); });

  auto g = std::make_shared<RigOptions>();
  CLI::App* rig = can->add_subcommand("rig", "lock-step CAN run (our node, spool and 4 ESC emulators on the simulated bus) → outcome as JSON");
  rig->add_option("--duration", g->duration, "simulated seconds (default 600)")->check(CLI::Range(0.001, 1e6));
  rig->add_option("--step-us", g->step_us, "lock-step period in microseconds (default 1000)")->check(CLI::Range(10, 100000));
  rig->add_option("--can-faults", g->faults, "e.g. loss=0.3,corrupt=0.01,jitter_us=200,busoff_at=20,busoff_for=2,babble=0");
  rig->add_option("--seed", g->seed, "overrides the faults' seed")->check(seed_check());
  rig->callback([g, &rc] { rc = run_rig(*g); });
}

}  // namespace tape::hil
