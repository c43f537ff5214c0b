// The C ABI (tape/tape_planner.h): the Explorer and its map-change queue placed in the caller's
// block, the planner's memory plan carved from the rest. Every function is noexcept: nothing
// unwinds into C.
#include "tape/tape_planner.h"

#include <cmath>
#include <cstdint>
#include <new>

#include "tape/planner/explorer.h"
#include "tape/rt/memory_plan.h"

namespace {

using tape::planner::Explorer;
using tape::planner::ExplorerConfig;
using tape::planner::ExplorerLimits;
using tape::planner::Vec3;

constexpr std::uint64_t kMagic = 0x54415045504c4e52ull;  // "TAPEPLNR"

struct alignas(TAPE_MEMORY_ALIGN) Impl {
  std::uint64_t magic = kMagic;
  ExplorerLimits limits;
  Explorer explorer;
  tape::planner::MapChangeQueue queue;
};
static_assert(tape::planner::MapChangeQueue::capacity() == TAPE_MAP_QUEUE);
static_assert(tape::planner::kMaxSetpoints == TAPE_MAX_SETPOINTS);

constexpr std::size_t round_up(std::size_t n) { return (n + TAPE_MEMORY_ALIGN - 1) / TAPE_MEMORY_ALIGN * TAPE_MEMORY_ALIGN; }
constexpr std::size_t kImplBytes = round_up(sizeof(Impl));

bool limits_of(const tape_limits* in, ExplorerLimits* out) {
  if (!in) return false;
  ExplorerLimits l;
  l.map.volume.lo = Vec3(in->volume_min[0], in->volume_min[1], in->volume_min[2]);
  l.map.volume.hi = Vec3(in->volume_max[0], in->volume_max[1], in->volume_max[2]);
  l.map.resolution = in->resolution;
  l.map.robot_radius = in->robot_radius;
  if (in->max_changes_per_cycle > 0) l.max_changes_per_cycle = in->max_changes_per_cycle;
  if (!l.map.volume.lo.allFinite() || !l.map.volume.hi.allFinite()) return false;
  for (int i = 0; i < 3; ++i)
    if (!(l.map.volume.hi[i] > l.map.volume.lo[i])) return false;
  if (!(in->resolution >= 0.02 && in->resolution <= 2.0)) return false;
  if (!(in->robot_radius >= 0 && in->robot_radius <= 9 * in->resolution)) return false;
  if (!tape::planner::check_limits(l.map).ok) return false;
  *out = l;
  return true;
}

bool config_of(const tape_config* in, const ExplorerLimits& l, ExplorerConfig* out, Vec3* home) {
  if (!in) return false;
  const Vec3 h(in->home[0], in->home[1], in->home[2]);
  if (!h.allFinite() || !l.map.volume.contains(h)) return false;
  if (!(std::isfinite(in->l_max) && in->l_max > 0)) return false;
  for (double k : in->k)
    if (!(k >= 0 && k <= 1e4)) return false;
  if (in->planner < 0 || in->planner > TAPE_PLANNER_GTAPE_LOCAL) return false;
  if (in->max_sorties < 0 || in->max_sorties > 100) return false;
  if (!(in->tether_reserve >= 0 && in->tether_reserve <= 0.5)) return false;
  ExplorerConfig c;
  c.kind = static_cast<tape::planner::PlannerKind>(in->planner);
  c.k1 = in->k[0];
  c.k2 = in->k[1];
  c.k3 = in->k[2];
  c.k4 = in->k[3];
  c.l_max = in->l_max;
  c.seed = in->seed;
  if (in->max_sorties > 0) c.max_sorties = in->max_sorties;
  c.tether_reserve = in->tether_reserve;
  *out = c;
  *home = h;
  return true;
}

Impl* impl_of(tape_planner* p) {
  Impl* i = reinterpret_cast<Impl*>(p);
  return i && i->magic == kMagic ? i : nullptr;
}

bool input_ok(const tape_input* in) {
  if (in->time_ns < 0 || in->device < 0 || in->device > TAPE_DEVICE_RETURN_HOME) return false;
  for (double v : in->position)
    if (!std::isfinite(v)) return false;
  return in->change_count == 0 || in->changes != nullptr;
}

tape::planner::PlannerInput planner_input(const tape_input* in) {
  tape::planner::PlannerInput p;
  p.now = in->time_ns;
  p.position = Vec3(in->position[0], in->position[1], in->position[2]);
  p.device = static_cast<tape::planner::DeviceRequest>(in->device);
  return p;
}

// The block for a plan: the Impl, then the plan, rounded up to a multiple of the alignment (C11's
// aligned_alloc takes no other size, and ASan refuses one).
std::size_t block_bytes(const tape::rt::MemoryPlan& plan) {
  const std::size_t n = kImplBytes + plan.total_bytes();
  return (n + TAPE_MEMORY_ALIGN - 1) / TAPE_MEMORY_ALIGN * TAPE_MEMORY_ALIGN;
}

}  // namespace

extern "C" {

size_t tape_planner_memory_size(const tape_limits* limits) noexcept {
  ExplorerLimits l;
  if (!limits_of(limits, &l)) return 0;
  tape::rt::MemoryPlan plan;
  Explorer::plan(plan, l);
  return plan.overflowed() ? 0 : block_bytes(plan);
}

tape_status tape_planner_init(void* memory, size_t size, const tape_limits* limits, const tape_config* config,
                              tape_planner** out) noexcept {
  if (!memory || !limits || !config || !out) return TAPE_ERR_NULL;
  *out = nullptr;
  if (reinterpret_cast<std::uintptr_t>(memory) % TAPE_MEMORY_ALIGN != 0) return TAPE_ERR_MEMORY_ALIGN;
  ExplorerLimits l;
  if (!limits_of(limits, &l)) return TAPE_ERR_LIMITS;
  ExplorerConfig c;
  Vec3 home;
  if (!config_of(config, l, &c, &home)) return TAPE_ERR_CONFIG;
  tape::rt::MemoryPlan plan;
  Explorer::plan(plan, l);
  if (plan.overflowed() || size < block_bytes(plan)) return TAPE_ERR_MEMORY_SIZE;
  Impl* impl = ::new (memory) Impl();
  impl->limits = l;
  tape::rt::Carver carver(plan, static_cast<unsigned char*>(memory) + kImplBytes, size - kImplBytes);
  if (!impl->explorer.init(carver, l) || !carver.complete()) {
    impl->magic = 0;
    return TAPE_ERR_LIMITS;
  }
  impl->explorer.start(home, c);
  *out = reinterpret_cast<tape_planner*>(impl);
  return TAPE_OK;
}

tape_status tape_planner_restart(tape_planner* planner, const tape_config* config) noexcept {
  if (!planner || !config) return TAPE_ERR_NULL;
  Impl* impl = impl_of(planner);
  if (!impl) return TAPE_ERR_NOT_INITIALISED;
  ExplorerConfig c;
  Vec3 home;
  if (!config_of(config, impl->limits, &c, &home)) return TAPE_ERR_CONFIG;
  tape::planner::VoxelChange v;
  while (impl->queue.try_pop(v)) {
  }
  impl->explorer.start(home, c);
  return TAPE_OK;
}

tape_status tape_planner_global_step(tape_planner* planner, const tape_input* in, tape_global_output* out) noexcept {
  if (!planner || !in || !out) return TAPE_ERR_NULL;
  Impl* impl = impl_of(planner);
  if (!impl) return TAPE_ERR_NOT_INITIALISED;
  if (!input_ok(in)) return TAPE_ERR_INPUT;
  for (size_t i = 0; i < in->change_count; ++i)
    if (in->changes[i].state > TAPE_VOXEL_OCCUPIED) return TAPE_ERR_INPUT;
  size_t accepted = 0;
  while (accepted < in->change_count) {
    const tape_voxel_change& c = in->changes[accepted];
    if (!impl->queue.try_push({c.x, c.y, c.z, static_cast<tape::planner::Occupancy>(c.state)})) break;
    ++accepted;
  }
  tape::planner::PlannerInput p = planner_input(in);
  p.changes = &impl->queue;
  const tape::planner::GlobalOutput& g = impl->explorer.global_cycle(p);
  out->changes_accepted = accepted;
  out->changes_applied = g.map_changes;
  out->have_goal = g.have_goal ? 1 : 0;
  for (int i = 0; i < 3; ++i) out->goal[i] = g.goal[i];
  out->clusters = g.clusters;
  out->tour_length = g.tour_length;
  out->return_home = g.return_home ? 1 : 0;
  return TAPE_OK;
}

tape_status tape_planner_local_step(tape_planner* planner, const tape_input* in, tape_local_output* out) noexcept {
  if (!planner || !in || !out) return TAPE_ERR_NULL;
  Impl* impl = impl_of(planner);
  if (!impl) return TAPE_ERR_NOT_INITIALISED;
  if (!input_ok(in)) return TAPE_ERR_INPUT;
  const tape::planner::PlannerOutput& o = impl->explorer.local_cycle(planner_input(in));
  out->state = static_cast<int32_t>(o.state);
  out->reason = static_cast<int32_t>(o.reason);
  out->chosen = static_cast<int32_t>(o.chosen);
  out->replanned = o.replanned ? 1 : 0;
  out->have_goal = o.have_goal ? 1 : 0;
  for (int i = 0; i < 3; ++i) out->goal[i] = o.goal[i];
  out->tether_length = o.tether_length;
  out->tether_max = o.tether_max;
  out->contacts = o.contacts;
  out->setpoint_count = static_cast<uint32_t>(o.setpoints.size());
  for (std::size_t i = 0; i < o.setpoints.size(); ++i)
    for (int k = 0; k < 3; ++k) out->setpoints[i][k] = o.setpoints[i][k];
  return TAPE_OK;
}

tape_status tape_planner_grid(const tape_planner* planner, double origin[3], double* resolution, int32_t dims[3]) noexcept {
  if (!planner || !origin || !resolution || !dims) return TAPE_ERR_NULL;
  const Impl* impl = impl_of(const_cast<tape_planner*>(planner));
  if (!impl) return TAPE_ERR_NOT_INITIALISED;
  const tape::planner::GridGeometry& g = impl->explorer.map().grid();
  for (int i = 0; i < 3; ++i) origin[i] = g.origin[i];
  *resolution = g.resolution;
  dims[0] = g.nx;
  dims[1] = g.ny;
  dims[2] = g.nz;
  return TAPE_OK;
}

uint32_t tape_planner_abi_version(void) noexcept { return TAPE_PLANNER_ABI_VERSION; }

const char* tape_status_string(tape_status s) noexcept {
  switch (s) {
    case TAPE_OK: return "ok";
    case TAPE_ERR_NULL: return "a required pointer is NULL";
    case TAPE_ERR_LIMITS: return "the limits are refused (volume, resolution, robot radius)";
    case TAPE_ERR_CONFIG: return "the mission configuration is refused (home, l_max, k, planner, sorties, reserve)";
    case TAPE_ERR_MEMORY_SIZE: return "the memory block is smaller than tape_planner_memory_size()";
    case TAPE_ERR_MEMORY_ALIGN: return "the memory block is not TAPE_MEMORY_ALIGN-aligned";
    case TAPE_ERR_INPUT: return "an input is out of range (position, time, device, voxel state)";
    case TAPE_ERR_NOT_INITIALISED: return "not a planner made by tape_planner_init()";
  }
  return "unknown status";
}

}  // extern "C"
