// Path costs for the global TSP: geodesic distances in Ξ^E between the drone, home and the
// viewpoints, cached and refreshed with bounded work per cycle.
//
// How: the flown trajectory is the backbone. Every `breadcrumb_spacing` metres of flight a
// breadcrumb node is added and joined by straight Ξ^E edges to the breadcrumbs it can see within
// `connect_radius` (at most max_degree, nearest first). Viewpoints live in slots that persist across
// cycles (a new cluster's viewpoint takes the slot of an old one within `match_distance`): each slot
// attaches to the breadcrumbs it sees and keeps a row of Dijkstra distances over the breadcrumb
// graph. Because the graph only grows while Ξ^E grows, an old row is still an upper bound on the
// geodesic: rows are refreshed in order of age, at most `rows_per_cycle` per cycle, and all rows are
// invalidated when an edge has to be removed (Ξ^E lost voxels along it). The drone's row is computed
// every cycle; home is breadcrumb 0. cost(a, b) = |a − b| when the segment is in Ξ^E (cached per slot
// pair), else min over b's attachments k of row_a[k] + |k − b| (and symmetrically). Slot-to-slot
// costs are kept in a matrix and recomputed only for slots whose row, attachments or visibility
// changed this cycle, so a cycle costs O(changed slots · slots) of them, not O(slots²).
//
// FUEL-like planners refresh a full A* matrix and a user log of one shows that matrix, not the TSP,
// dominating the cycle (208 ms for 64 nodes); here a cycle costs O(rows_per_cycle + 1) Dijkstras over
// the breadcrumb graph (O(E log E), E ≤ max_nodes · max_degree) plus O(new slots · (nodes + slots))
// visibility checks, each O(length / resolution), at most attach_checks_per_cycle of them (slot
// pairs nearest first) and O(slots²) to find the pairs not checked yet.
//
// Memory: O(max_nodes · (max_degree + max_slots) + max_slots²) — 4096 nodes and 256 slots: ~5 MB.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "tape/planner/collision.h"
#include "tape/planner/geometry.h"
#include "tape/rt/binary_heap.h"
#include "tape/rt/fixed_vector.h"
#include "tape/rt/memory_plan.h"

namespace tape::planner {

struct RoadmapLimits {
  std::size_t max_nodes = 4096;      // breadcrumbs
  std::size_t max_slots = 256;       // viewpoints tracked across cycles (at most 65536)
  int max_degree = 12;
  int max_attachments = 6;           // breadcrumbs per viewpoint
  double breadcrumb_spacing = 1.5;   // metres of flight between breadcrumbs
  double connect_radius = 25.0;      // longest straight edge, metres (about the sensor range)
  double match_distance = 0.6;       // a viewpoint this close to a slot's keeps the slot
  int rows_per_cycle = 6;            // Dijkstra refreshes of stale viewpoint rows per cycle
  int attach_checks_per_cycle = 3000;  // visibility checks for attachments per cycle
  int forget_after_cycles = 50;      // a slot unseen this long is freed
  // A breadcrumb also where the chord from the last one would cut across what the drone flew
  // round (one triangle check per observe_drone): the chain stays homotopic to the flight.
  bool homotopic_chain = true;
};

inline constexpr float kUnreachable = 1e30f;

struct RoadmapStats {
  std::uint32_t nodes = 0;
  std::uint32_t edges = 0;
  std::uint32_t slots_alive = 0;
  std::uint64_t dijkstras = 0;
  std::uint64_t visibility_checks = 0;
  std::uint64_t nodes_refused = 0;   // breadcrumbs not added: max_nodes reached
  std::uint64_t homotopy_breadcrumbs = 0;  // … added by RoadmapLimits::homotopic_chain
  std::uint64_t slots_evicted = 0;   // slots reused while still remembered
  std::uint64_t edges_removed = 0;   // edges that left Ξ^E
  std::uint32_t stale_rows = 0;      // rows older than the graph after this cycle's budget
};

class Roadmap {
 public:
  static void plan(rt::MemoryPlan& plan, const RoadmapLimits& l);
  bool init(rt::Carver& carver, const RoadmapLimits& l);

  // Starts a mission: home is breadcrumb 0.
  void reset(const Vec3& home);

  // Adds a breadcrumb when the drone is breadcrumb_spacing from the last one, or at its last
  // position when the triangle from the last breadcrumb over the move is not in Ξ^E
  // (homotopic_chain), and joins it to the breadcrumbs it sees. `xi` is the Ξ^E view.
  // O(nodes) distance tests + O(max_degree) visibility + one triangle check.
  void observe_drone(const CollisionSpace& xi, const Vec3& drone);
  // Metres flown since the last breadcrumb (the chain edge's weight when the next one is added).
  double flown_since_breadcrumb() const { return flown_since_; }

  // Re-checks up to `budget` edges against Ξ^E (call when the map reports Ξ^E losses).
  void revalidate(const CollisionSpace& xi, int budget);

  // One cycle's targets. Assigns every viewpoint a slot (returned in slot_of[k]), attaches new
  // slots, computes the drone's row and refreshes stale rows within budget.
  void update_targets(const CollisionSpace& xi, const Vec3& drone, std::span<const Vec3> viewpoints,
                      std::int32_t* slot_of);

  // Visibility checks per cycle (at most attach_checks_per_cycle; ≤ 0: that many), and which
  // unchecked slot pairs they go to: the nearest (default), or in slot order.
  void set_check_budget(int checks, bool nearest_first) {
    check_budget_ = checks;
    nearest_first_ = nearest_first;
  }

  // The geodesic estimate between targets after update_targets(). Targets: kDrone, kHome, or a slot.
  static constexpr std::int32_t kDrone = -1;
  static constexpr std::int32_t kHome = -2;
  float cost(std::int32_t a, std::int32_t b) const;
  // Breadcrumb-graph distance from home to a slot (the tether's lower bound to get there).
  float home_distance(std::int32_t slot) const { return cost(kHome, slot); }
  // Stable identity of a slot across cycles (changes when the slot is reused).
  std::uint32_t slot_id(std::int32_t slot) const { return slots_[static_cast<std::size_t>(slot)].id; }

  // The breadcrumb path from the drone's best attachment back to home (parents of home's
  // Dijkstra). Writes at most `cap` points, drone side first, home last; returns the count.
  std::size_t path_to_home(Vec3* out, std::size_t cap) const;

  std::size_t node_count() const { return n_nodes_; }
  // The breadcrumbs in the order they were flown (home first).
  std::span<const Vec3> nodes() const { return {pos_, n_nodes_}; }
  const Vec3& node(std::size_t i) const { return pos_[i]; }
  int degree(std::size_t i) const { return deg_[i]; }
  std::uint32_t neighbour(std::size_t i, int k) const { return nbr_[i * stride_ + static_cast<std::size_t>(k)]; }
  const RoadmapStats& stats() const { return stats_; }
  const RoadmapLimits& limits() const { return limits_; }

 private:
  void add_breadcrumb(const CollisionSpace& xi, const Vec3& at);
  struct Slot {
    Vec3 pos = Vec3::Zero();
    bool alive = false;
    bool seen = false;          // seen this cycle
    std::int32_t last_seen = 0;
    std::uint32_t id = 0;
    std::uint64_t row_version = 0;  // graph version the row was computed on (0: never)
    std::int32_t n_attach = 0;
    std::uint32_t attach[8] = {};
    float attach_d[8] = {};
    std::uint32_t next_scan = 0;  // attachment search resumes here over the node list
    bool dirty = true;            // its pair costs must be recomputed
  };
  struct HeapItem {
    float d;
    std::uint32_t node;
  };
  struct HeapLess {
    bool operator()(const HeapItem& a, const HeapItem& b) const {
      return a.d != b.d ? a.d < b.d : a.node < b.node;
    }
  };

  bool add_edge(std::uint32_t a, std::uint32_t b, float w);
  void connect_node(const CollisionSpace& xi, std::uint32_t n);
  void attach(const CollisionSpace& xi, Slot& s, int* checks_left, bool drone);
  void dijkstra(const std::uint32_t* seeds, const float* seed_d, int n_seeds, float* row,
                std::uint32_t* parent);
  void remove_edge(std::uint32_t a, std::uint32_t b);
  int nearest_nodes(const Vec3& p, double radius, double* beyond2, std::uint32_t* out, int cap) const;
  float via_row(const float* row, const Slot& target) const;
  float compute_cost(std::int32_t a, std::int32_t b) const;
  std::int8_t& visibility(std::size_t a, std::size_t b) { return vis_[a * limits_.max_slots + b]; }
  std::int8_t visibility(std::size_t a, std::size_t b) const { return vis_[a * limits_.max_slots + b]; }

  RoadmapLimits limits_{};
  std::size_t stride_ = 0;
  Vec3* pos_ = nullptr;
  std::uint8_t* deg_ = nullptr;
  std::uint32_t* nbr_ = nullptr;
  float* w_ = nullptr;
  std::size_t n_nodes_ = 0;
  Slot* slots_ = nullptr;
  float* rows_ = nullptr;          // max_slots × max_nodes
  std::int8_t* vis_ = nullptr;     // slot × slot: 0 unknown, 1 visible, -1 blocked
  float* pair_cost_ = nullptr;     // slot × slot, refreshed for dirty slots only
  float* home_row_ = nullptr;
  std::uint32_t* home_parent_ = nullptr;
  float* drone_row_ = nullptr;
  std::int8_t* drone_vis_ = nullptr;  // per slot, this cycle
  Slot drone_{};
  rt::BinaryHeap<HeapItem, HeapLess> heap_;
  rt::BoundedVector<std::uint64_t> pairs_;  // this cycle's unchecked slot pairs: distance, a, b
  int check_budget_ = 0;
  bool nearest_first_ = true;
  std::uint64_t graph_version_ = 1;
  std::uint64_t home_version_ = 0;
  std::int32_t cycle_ = 0;
  std::uint32_t next_id_ = 1;
  std::size_t revalidate_cursor_ = 0;
  Vec3 last_drone_ = Vec3::Zero();
  double flown_since_ = 0.0;
  RoadmapStats stats_{};
};

}  // namespace tape::planner
