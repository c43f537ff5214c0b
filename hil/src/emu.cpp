// `tape emu --can IFACE [--spool-node N] [--esc-nodes a,b,…]`: the spool and ESC emulators on a
// SocketCAN interface (vcan0 in the HIL guest), in a 1 kHz real-time loop on the monotonic clock,
// until --duration passes or SIGINT/SIGTERM. Each emulator has its own CAN_RAW socket, as separate
// devices would; the emulated tether geometry is a constant --geometric-length.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "tape/hal/socketcan/can_bus.h"
#include "tape/hil/can_emulators.h"
#include "tape/rt/time.h"

namespace tape::hil {

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct EmuOptions {
  std::string iface;
  int spool_node = 20;
  std::string esc_nodes = "30,31,32,33";
  double geometric_length = 10.0;
  double duration = 0.0;
};

// "30,31,32" → node IDs; false and one line in err.
bool parse_nodes(const std::string& s, int spool, std::vector<int>& out, std::string& err) {
  out.clear();
  if (s.empty()) return true;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || v < 1 || v > 127) {
      err = "emu: --esc-nodes: '" + item + "' is not a node ID (1..127)";
      return false;
    }
    for (int o : out)
      if (o == v) {
        err = "emu: --esc-nodes: node " + item + " given twice";
        return false;
      }
    if (v == spool) {
      err = "emu: --esc-nodes: node " + item + " is the spool's";
      return false;
    }
    out.push_back(static_cast<int>(v));
  }
  if (out.size() > 8) {
    err = "emu: --esc-nodes: at most 8 ESCs";
    return false;
  }
  return true;
}

int run(const EmuOptions& o) {
  std::vector<int> escs;
  std::string perr;
  if (!parse_nodes(o.esc_nodes, o.spool_node, escs, perr)) {
    std::fprintf(stderr, "tape: error: %s\n", perr.c_str());
    return 1;
  }
  const std::size_t n = 1 + escs.size();
  std::vector<std::unique_ptr<hal::SocketCanBus>> buses;
  for (std::size_t i = 0; i < n; ++i) {
    auto b = std::make_unique<hal::SocketCanBus>();
    char err[256];
    if (!b->open(o.iface.c_str(), err, sizeof err)) {
      std::fprintf(stderr, "tape: error: %s\n", err);
      return 1;
    }
    buses.push_back(std::move(b));
  }
  SpoolEmuConfig sc;
  sc.node_id = static_cast<std::uint8_t>(o.spool_node);
  sc.initial_paid_out = o.geometric_length;
  SpoolEmulator spool(*buses[0], sc);
  std::vector<std::unique_ptr<EscEmulator>> emus;
  for (std::size_t i = 0; i < escs.size(); ++i) {
    EscEmuConfig ec;
    ec.node_id = static_cast<std::uint8_t>(escs[i]);
    ec.esc_index = static_cast<std::uint8_t>(i);
    ec.phase = static_cast<std::uint32_t>(i * 11);
    emus.push_back(std::make_unique<EscEmulator>(*buses[i + 1], ec));
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::printf("emu: %s: spool node %d, %zu ESCs; Ctrl-C stops\n", o.iface.c_str(), o.spool_node, escs.size());
  std::fflush(stdout);
  const rt::Nanos start = rt::monotonic_now();
  const rt::Nanos end = o.duration > 0 ? start + rt::from_seconds(o.duration) : -1;
  rt::Nanos next = start;
  while (!g_stop && (end < 0 || next < end)) {
    const rt::Nanos now = rt::monotonic_now();
    spool.step(now, o.geometric_length);
    for (auto& e : emus) e->step(now);
    next += rt::kMillisecond;
    const timespec ts = rt::to_timespec(next);
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
  }
  const hal::CanStats s = buses[0]->stats();
  std::printf("emu: stopped: spool sent %llu statuses, received %llu commands; bus tx %llu rx %llu tx drops %llu\n",
              static_cast<unsigned long long>(spool.statuses_sent()),
              static_cast<unsigned long long>(spool.commands_received()), static_cast<unsigned long long>(s.tx),
              static_cast<unsigned long long>(s.rx), static_cast<unsigned long long>(s.tx_timeouts + s.tx_full));
  return 0;
}
}  // namespace

void register_emu(CLI::App& app, int& rc) {
  auto o = std::make_shared<EmuOptions>();
  CLI::App* c = app.add_subcommand("emu", "run the spool and ESC emulators on a SocketCAN interface (real time)");
  c->add_option("--can", o->iface, "SocketCAN interface, e.g. vcan0")->required();
  c->add_option("--spool-node", o->spool_node, "the spool's node ID")->check(CLI::Range(1, 127));
  c->add_option("--esc-nodes", o->esc_nodes, "the ESCs' node IDs, comma-separated (default 30,31,32,33)");
  c->add_option("--geometric-length", o->geometric_length, "tether geometry seen by the spool (m)")->check(CLI::Range(0.0, 1000.0));
  c->add_option("--duration", o->duration, "stop after S seconds (0: until Ctrl-C)")->check(CLI::Range(0.0, 1e7));
  c->callback([o, &rc] { rc = run(*o); });
}

}  // namespace tape::hil
