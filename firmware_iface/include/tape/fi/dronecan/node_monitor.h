// Node monitoring: the NodeStatus of every node on the bus (IDs 1..127) and when each node was last
// heard. A node is online while it has been heard within kOfflineAfter (3 s, the DroneCAN rule for
// NodeStatus). "Heard" is any valid transfer from that node, not only NodeStatus: under heavy frame
// loss a node whose telemetry keeps arriving is alive even when three NodeStatus in a row are lost
// (the 30 %-loss run in tests/hil shows why). The last NodeStatus and its time are kept apart.
// A node whose uptime goes backwards restarted (counted).
// Time: O(1) per call. Memory: 128 entries · 32 bytes inline.
#pragma once

#include <cstdint>

#include "tape/fi/dronecan/codec.h"
#include "tape/fi/dronecan/wire.h"
#include "tape/rt/time.h"

namespace tape::fi::dronecan {

class NodeMonitor {
 public:
  static constexpr rt::Nanos kOfflineAfter = 3 * rt::kSecond;

  struct Entry {
    bool heard = false;          // any transfer ever
    bool has_status = false;     // a NodeStatus ever
    rt::Nanos last_heard = 0;
    rt::Nanos last_status = 0;
    NodeStatus status{};
    std::uint32_t restarts = 0;
  };

  void on_transfer(std::uint8_t node, rt::Nanos t) {
    if (node == 0 || node > kMaxNodeId) return;
    Entry& e = nodes_[node];
    e.heard = true;
    if (t > e.last_heard) e.last_heard = t;
  }
  void on_status(std::uint8_t node, const NodeStatus& s, rt::Nanos t) {
    if (node == 0 || node > kMaxNodeId) return;
    Entry& e = nodes_[node];
    if (e.has_status && s.uptime_sec < e.status.uptime_sec) ++e.restarts;
    e.has_status = true;
    e.status = s;
    e.last_status = t;
    on_transfer(node, t);
  }
  bool online(std::uint8_t node, rt::Nanos now) const {
    if (node == 0 || node > kMaxNodeId) return false;
    const Entry& e = nodes_[node];
    return e.heard && now - e.last_heard <= kOfflineAfter;
  }
  const Entry& entry(std::uint8_t node) const { return nodes_[node & 0x7F]; }
  std::uint32_t online_count(rt::Nanos now) const {
    std::uint32_t n = 0;
    for (std::uint8_t i = 1; i <= kMaxNodeId; ++i) n += online(i, now);
    return n;
  }

 private:
  Entry nodes_[kMaxNodeId + 1];
};

}  // namespace tape::fi::dronecan
