/* The C ABI from C (compiled as C11): every refusal, then a small exploration of a synthetic
 * 11 x 5 x 3 m room with a pillar, revealed around the drone as it flies the setpoints, until the
 * planner brings it home (no heap allocation from init to the end: the counting hooks say so);
 * then two more in the same memory, without and with a tether reserve.
 * Exit status 0 when every check holds; each failed check prints one line. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tape/tape_planner.h"

uint64_t tape_test_thread_allocations(void);
int tape_test_alloc_hooks_linked(void);

static int failures = 0;
#define CHECK(cond, ...)                                        \
  do {                                                          \
    if (!(cond)) {                                              \
      ++failures;                                               \
      fprintf(stderr, "test_c_abi: %s:%d: ", __FILE__, __LINE__); \
      fprintf(stderr, __VA_ARGS__);                             \
      fputc('\n', stderr);                                      \
    }                                                           \
  } while (0)

static int solid(double x, double y, double z) {
  const int inside = x > -1.5 && x < 9.5 && fabs(y) < 2.5 && z > -0.5 && z < 2.5;
  const int pillar = x > 4 && x < 5 && fabs(y - 0.5) < 0.5;
  return !inside || pillar;
}

#define MAX_VOXELS 20000
static unsigned char seen[MAX_VOXELS];
static tape_voxel_change pending[MAX_VOXELS];
static tape_local_output out;

/* One mission from home (0, 0, 1) until the planner says done or 150 s pass: global steps every
 * 100 ms with what the drone sees (3.5 m, no occlusion), local steps every 66.7 ms, the drone flying
 * the setpoints at 1 m/s. The map starts empty (init or restart). */
typedef struct flight {
  int done;
  int64_t t;
  double distance;
  uint32_t replans, max_contacts;
  size_t n_pending, offered;
} flight;

static flight fly(tape_planner* p, const double origin[3], double res, const int32_t dims[3]) {
  flight f;
  memset(&f, 0, sizeof f);
  memset(seen, 0, sizeof seen);
  tape_input in;
  memset(&in, 0, sizeof in);
  double pos[3] = {0, 0, 1};
  int64_t next_global = 0, next_local = 0;
  const int64_t ms = 1000000;
  out.setpoint_count = 0;
  for (; f.t < 150000 * ms && !f.done; f.t += 20 * ms) {
    const int64_t t = f.t;
    /* fly 20 ms */
    double left = 0.02;
    for (uint32_t i = 1; i < out.setpoint_count && left > 0;) {
      double d[3], n = 0;
      for (int k = 0; k < 3; ++k) {
        d[k] = out.setpoints[i][k] - pos[k];
        n += d[k] * d[k];
      }
      n = sqrt(n);
      if (n <= left) {
        for (int k = 0; k < 3; ++k) pos[k] = out.setpoints[i][k];
        left -= n;
        f.distance += n;
        ++i;
      } else {
        for (int k = 0; k < 3; ++k) pos[k] += d[k] * (left / n);
        f.distance += left;
        left = 0;
      }
    }
    if (t >= next_global) {
      next_global += 100 * ms;
      const int r = (int)(3.5 / res);
      const int cx = (int)floor((pos[0] - origin[0]) / res), cy = (int)floor((pos[1] - origin[1]) / res),
                cz = (int)floor((pos[2] - origin[2]) / res);
      for (int z = cz - r; z <= cz + r; ++z)
        for (int y = cy - r; y <= cy + r; ++y)
          for (int x = cx - r; x <= cx + r; ++x) {
            if (x < 0 || y < 0 || z < 0 || x >= dims[0] || y >= dims[1] || z >= dims[2]) continue;
            if ((x - cx) * (x - cx) + (y - cy) * (y - cy) + (z - cz) * (z - cz) > r * r) continue;
            const size_t i = (size_t)x + (size_t)dims[0] * ((size_t)y + (size_t)dims[1] * (size_t)z);
            if (seen[i]) continue;
            seen[i] = 1;
            const double wx = origin[0] + (x + 0.5) * res, wy = origin[1] + (y + 0.5) * res, wz = origin[2] + (z + 0.5) * res;
            tape_voxel_change c = {x, y, z, solid(wx, wy, wz) ? TAPE_VOXEL_OCCUPIED : TAPE_VOXEL_FREE};
            pending[f.n_pending++] = c;
          }
      tape_global_output g;
      in.time_ns = t;
      memcpy(in.position, pos, sizeof pos);
      in.changes = pending + f.offered;
      in.change_count = f.n_pending - f.offered;
      const tape_status gs = tape_planner_global_step(p, &in, &g);
      CHECK(gs == TAPE_OK, "global step: %s", tape_status_string(gs));
      f.offered += g.changes_accepted;
      in.changes = NULL;
      in.change_count = 0;
    }
    if (t >= next_local) {
      next_local += 66666667;
      in.time_ns = t;
      memcpy(in.position, pos, sizeof pos);
      const tape_status ls = tape_planner_local_step(p, &in, &out);
      CHECK(ls == TAPE_OK, "local step: %s", tape_status_string(ls));
      f.replans += (uint32_t)out.replanned;
      if (out.contacts > f.max_contacts) f.max_contacts = out.contacts;
      f.done = out.state == TAPE_STATE_DONE;
    }
  }
  return f;
}

int main(void) {
  tape_limits limits = {{-2, -3, -1}, {10, 3, 3}, 0.25, 0.5, 0};
  tape_config config = {{0, 0, 1}, 40.0, {1, 7, 1, 10}, 5, TAPE_PLANNER_TAPE, 0, 0.0}; /* 0 sorties: the default */
  CHECK(tape_test_alloc_hooks_linked(), "the allocation hooks are not linked");

  /* Refusals. */
  const size_t size = tape_planner_memory_size(&limits);
  CHECK(size > 0, "memory size 0 for good limits");
  CHECK(size % TAPE_MEMORY_ALIGN == 0, "memory size %zu is not a multiple of %d (aligned_alloc)", size, TAPE_MEMORY_ALIGN);
  CHECK(tape_planner_memory_size(NULL) == 0, "NULL limits have a size");
  tape_limits bad = limits;
  bad.resolution = 0;
  CHECK(tape_planner_memory_size(&bad) == 0, "resolution 0 has a size");
  bad = limits;
  bad.volume_max[1] = -5;
  CHECK(tape_planner_memory_size(&bad) == 0, "an empty volume has a size");
  char* raw = aligned_alloc(TAPE_MEMORY_ALIGN, size + TAPE_MEMORY_ALIGN);
  CHECK(raw != NULL, "no memory");
  if (!raw) return 1;
  tape_planner* p = NULL;
  CHECK(tape_planner_abi_version() == TAPE_PLANNER_ABI_VERSION, "library ABI %u, header %d",
        (unsigned)tape_planner_abi_version(), TAPE_PLANNER_ABI_VERSION);
  CHECK(tape_planner_init(NULL, size, &limits, &config, &p) == TAPE_ERR_NULL, "NULL memory");
  CHECK(tape_planner_init(raw, size - 1, &limits, &config, &p) == TAPE_ERR_MEMORY_SIZE, "short block");
  CHECK(tape_planner_init(raw + 8, size, &limits, &config, &p) == TAPE_ERR_MEMORY_ALIGN, "misaligned block");
  CHECK(tape_planner_init(raw, size, &bad, &config, &p) == TAPE_ERR_LIMITS, "bad limits");
  tape_config badc = config;
  badc.home[2] = 7;
  CHECK(tape_planner_init(raw, size, &limits, &badc, &p) == TAPE_ERR_CONFIG, "home outside V");
  badc = config;
  badc.planner = 9;
  CHECK(tape_planner_init(raw, size, &limits, &badc, &p) == TAPE_ERR_CONFIG, "planner kind 9");
  badc = config;
  badc.l_max = (double)NAN;
  CHECK(tape_planner_init(raw, size, &limits, &badc, &p) == TAPE_ERR_CONFIG, "l_max NaN");
  badc = config;
  badc.max_sorties = 101;
  CHECK(tape_planner_init(raw, size, &limits, &badc, &p) == TAPE_ERR_CONFIG, "101 sorties");
  badc.max_sorties = -1;
  CHECK(tape_planner_init(raw, size, &limits, &badc, &p) == TAPE_ERR_CONFIG, "-1 sorties");
  badc = config;
  badc.tether_reserve = 0.6;
  CHECK(tape_planner_init(raw, size, &limits, &badc, &p) == TAPE_ERR_CONFIG, "reserve 0.6");
  badc.tether_reserve = (double)NAN;
  CHECK(tape_planner_init(raw, size, &limits, &badc, &p) == TAPE_ERR_CONFIG, "reserve NaN");
  CHECK(p == NULL, "*out set on failure");
  CHECK(strcmp(tape_status_string(TAPE_ERR_MEMORY_ALIGN), "the memory block is not TAPE_MEMORY_ALIGN-aligned") == 0,
        "status string");

  const uint64_t allocs0 = tape_test_thread_allocations();
  const tape_status st = tape_planner_init(raw, size, &limits, &config, &p);
  CHECK(st == TAPE_OK, "init: %s", tape_status_string(st));
  if (st != TAPE_OK) return 1;
  double origin[3], res;
  int32_t dims[3];
  CHECK(tape_planner_grid(p, origin, &res, dims) == TAPE_OK, "grid");
  CHECK((size_t)dims[0] * (size_t)dims[1] * (size_t)dims[2] <= MAX_VOXELS, "grid larger than the test's");
  tape_input in;
  memset(&in, 0, sizeof in);
  in.position[0] = (double)NAN;
  CHECK(tape_planner_local_step(p, &in, &out) == TAPE_ERR_INPUT, "NaN position accepted");
  in.position[0] = 0;
  in.device = 3;
  CHECK(tape_planner_local_step(p, &in, &out) == TAPE_ERR_INPUT, "device 3 accepted");
  in.device = 0;
  CHECK(tape_planner_local_step((tape_planner*)(raw + 64 * 1024), &in, &out) == TAPE_ERR_NOT_INITIALISED,
        "a pointer into the block taken for a planner");

  const flight f = fly(p, origin, res, dims);
  const uint64_t allocs = tape_test_thread_allocations() - allocs0;
  CHECK(f.done, "the mission did not end in %.0f s (state %d)", (double)f.t / 1e9, out.state);
  CHECK(out.reason == TAPE_REASON_EXPLORED, "return reason %d, not explored", out.reason);
  CHECK(f.offered == f.n_pending, "%zu of %zu changes taken", f.offered, f.n_pending);
  CHECK(f.distance > 8.0, "flew only %.1f m", f.distance);
  CHECK(f.replans > 0, "never replanned");
  CHECK(allocs == 0, "%llu heap allocations from init to the end", (unsigned long long)allocs);
  const int reason = out.reason;

  /* Missions again in the same memory: the reserve reaches the planner. The room's far corner is
   * 9.9 m from home: with l_max 12 all of it is in reach, with half of it kept in reserve the
   * plans may use 6 m, and what is farther is left for the tether. */
  badc = config;
  badc.tether_reserve = 2.0;
  CHECK(tape_planner_restart(p, &badc) == TAPE_ERR_CONFIG, "restart with reserve 2");
  config.l_max = 12.0;
  config.max_sorties = 1;
  CHECK(tape_planner_restart(p, &config) == TAPE_OK, "restart");
  const flight all = fly(p, origin, res, dims);
  CHECK(all.done && out.reason == TAPE_REASON_EXPLORED, "l_max 12 m, no reserve: done %d, reason %d", all.done,
        out.reason);
  config.tether_reserve = 0.5;
  CHECK(tape_planner_restart(p, &config) == TAPE_OK, "restart with a reserve");
  const flight half = fly(p, origin, res, dims);
  CHECK(half.done && out.reason == TAPE_REASON_TETHER, "l_max 12 m, reserve 0.5: done %d, reason %d, not tether",
        half.done, out.reason);
  CHECK(out.tether_max <= 6.0, "l_max 12 m, reserve 0.5: the tether reached %.2f m", out.tether_max);
  CHECK(half.distance < all.distance, "the reserve flew %.1f m, without it %.1f m", half.distance, all.distance);
  printf("test_c_abi: %zu bytes, mission done (reason %d) in %.1f s, %.1f m flown, %u replans, %u contacts max, "
         "%zu map changes, %llu allocations; l_max 12 m: %.1f m flown, with half in reserve %.1f m (tether at "
         "most %.2f m); %d failures\n",
         size, reason, (double)f.t / 1e9, f.distance, f.replans, f.max_contacts, f.n_pending,
         (unsigned long long)allocs, all.distance, half.distance, out.tether_max, failures);
  free(raw);
  return failures == 0 ? 0 : 1;
}
