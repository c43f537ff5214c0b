// tape-fc's program (see tape/fi/fc/daemon.h).
#include "tape/fi/fc/daemon.h"

#include <signal.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "tape/fi/fc/config.h"
#include "tape/fi/fc/core.h"
#include "tape/fi/fc/executive.h"
#include "tape/fi/link/socket.h"
#include "tape/hal/socketcan/can_bus.h"
#include "tape/rt/task.h"

namespace tape::fi::fc {

namespace {

constexpr const char* kUsage =
    "usage: tape-fc --config FILE [--check]\n"
    "  tape-fc: the TAPE planner on the flight computer (see firmware_iface/README.md)\n"
    "  --config FILE   the configuration (TOML; /etc/tape/fc.toml when installed)\n"
    "  --check         check the configuration, print the planner's memory, and exit\n"
    "  --version       print the version and exit\n"
    "signals: SIGINT/SIGTERM stop cleanly (spool held, state logged, histograms written);\n"
    "         SIGUSR1 writes the latency histograms (log.histograms) now\n";

int usage_error(const char* what, const char* arg) {
  std::fprintf(stderr, "tape-fc: error: %s%s%s (tape-fc --help)\n", what, arg ? " " : "", arg ? arg : "");
  return 2;
}

}  // namespace

int daemon_main(int argc, char** argv) {
  std::string config_path;
  bool check = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (a == "--version") {
      std::printf("%s\n", kSoftware);
      return 0;
    }
    if (a == "--check") {
      check = true;
    } else if (a == "--config") {
      if (i + 1 >= argc) return usage_error("--config needs a FILE", nullptr);
      config_path = argv[++i];
    } else if (a.rfind("--config=", 0) == 0) {
      config_path = a.substr(9);
    } else {
      return usage_error("unknown argument", argv[i]);
    }
  }
  if (config_path.empty()) return usage_error("--config FILE is required", nullptr);

  FcConfig config;
  std::string error;
  if (!load_config(config_path, &config, &error)) {
    std::fprintf(stderr, "tape-fc: error: %s\n", error.c_str());
    return 2;
  }
  if (check) {
    rt::MemoryPlan plan;
    planner::Explorer::plan(plan, explorer_limits(config));
    std::printf("tape-fc: %s: ok (link %s %s, can %s, planner memory %.1f MiB)\n", config_path.c_str(),
                config.link_address.c_str(), config.link_mode == LinkMode::kLockstep ? "lockstep" : "free",
                config.can_backend == CanBackend::kNone ? "none" : config.can_interface.c_str(),
                static_cast<double>(plan.total_bytes()) / (1 << 20));
    return 0;
  }

  // Signals go to this thread only (sigwaitinfo below); the workers inherit the blocked mask.
  sigset_t sigs;
  sigemptyset(&sigs);
  sigaddset(&sigs, SIGINT);
  sigaddset(&sigs, SIGTERM);
  sigaddset(&sigs, SIGUSR1);
  pthread_sigmask(SIG_BLOCK, &sigs, nullptr);
  signal(SIGPIPE, SIG_IGN);

  hal::SocketCanBus bus;
  char err[256];
  if (config.can_backend == CanBackend::kSocketCan && !bus.open(config.can_interface.c_str(), err, sizeof err)) {
    std::fprintf(stderr, "tape-fc: error: %s\n", err);
    return 1;
  }
  link::LinkAddress addr;
  link::parse_address(config.link_address.c_str(), &addr, err, sizeof err);  // checked with the config
  link::LinkSocket sock;
  if (!sock.open_server(addr, err, sizeof err)) {
    std::fprintf(stderr, "tape-fc: error: %s\n", err);
    return 1;
  }
  // The core holds ~2 MB of buffers and histograms inline: on the heap, once.
  auto core = std::make_unique<FlightCore>();
  if (!core->init(config, config.can_backend == CanBackend::kSocketCan ? &bus : nullptr, &error)) {
    std::fprintf(stderr, "tape-fc: error: %s\n", error.c_str());
    return 2;
  }
  core->set_link(&sock);
  const bool locked = config.lock_memory && rt::lock_memory();

  std::uint32_t rows = (1u << kRows) - 1;
  if (config.link_mode == LinkMode::kLockstep) rows &= ~((1u << kRowGlobal) | (1u << kRowLocal));
  if (config.can_backend == CanBackend::kNone) rows &= ~(1u << kRowCan);
  Executive exec;
  if (!exec.start(*core, rows, config.fifo, config.pin_cpus)) return 1;
  std::uint64_t rss = 0, hwm = 0;
  FlightCore::memory_kb(&rss, &hwm);
  FlightCore::log("started: %s, link %s (%s), can %s, planner memory %.1f MiB, %zu threads, SCHED_FIFO %s, "
                  "CPUs %s, memory %s; VmRSS %llu kB",
                  config_path.c_str(), config.link_address.c_str(),
                  config.link_mode == LinkMode::kLockstep ? "lockstep" : "free",
                  config.can_backend == CanBackend::kNone ? "none" : config.can_interface.c_str(),
                  static_cast<double>(core->planner_bytes()) / (1 << 20), exec.report().threads,
                  !config.fifo ? "off" : exec.report().fifo ? "granted" : "not permitted",
                  !config.pin_cpus ? "not pinned" : exec.report().pinned ? "pinned" : "partly pinned",
                  locked ? "locked" : "not locked", static_cast<unsigned long long>(rss));

  for (;;) {
    siginfo_t info;
    const int s = sigwaitinfo(&sigs, &info);
    if (s == SIGUSR1) {
      core->request_histograms();
      continue;
    }
    if (s == SIGINT || s == SIGTERM) {
      FlightCore::log("%s: stopping", s == SIGINT ? "SIGINT" : "SIGTERM");
      break;
    }
  }
  exec.stop();
  core->shutdown(rt::monotonic_now(), 20 * rt::kMillisecond, true);
  return 0;
}

}  // namespace tape::fi::fc
