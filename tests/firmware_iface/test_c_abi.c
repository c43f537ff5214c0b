/* The C ABI from C (compiled as C11): every refusal, then a small exploration of a synthetic
 * 11 x 5 x 3 m room with a pillar, revealed around the drone as it flies the setpoints, until the
 * planner brings it home. No heap allocation from init to the end (the counting hooks say so).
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

int main(void) {
  tape_limits limits = {{-2, -3, -1}, {10, 3, 3}, 0.25, 0.5, 0};
  tape_config config = {{0, 0, 1}, 40.0, {1, 7, 1, 10}, 5, TAPE_PLANNER_TAPE, 0, 0.0}; /* 0 sorties: the default */
  CHECK(tape_test_alloc_hooks_linked(), "the allocation hooks are not linked");

  /* Refusals. */
  const size_t size = tape_planner_memory_size(&limits);
  CHECK(size > 0, "memory size 0 for good limits");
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

  /* The mission: global steps every 100 ms with what the drone sees (3.5 m, no occlusion), local
   * steps every 66.7 ms, the drone flying the setpoints at 1 m/s. */
  double pos[3] = {0, 0, 1};
  size_t n_pending = 0, offered = 0;
  int64_t t = 0, next_global = 0, next_local = 0;
  const int64_t ms = 1000000;
  int done = 0;
  uint32_t replans = 0, max_contacts = 0;
  double distance = 0;
  out.setpoint_count = 0;
  for (; t < 150000 * ms && !done; t += 20 * ms) {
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
        distance += n;
        ++i;
      } else {
        for (int k = 0; k < 3; ++k) pos[k] += d[k] * (left / n);
        distance += left;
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
            pending[n_pending++] = c;
          }
      tape_global_output g;
      in.time_ns = t;
      memcpy(in.position, pos, sizeof pos);
      in.changes = pending + offered;
      in.change_count = n_pending - offered;
      const tape_status gs = tape_planner_global_step(p, &in, &g);
      CHECK(gs == TAPE_OK, "global step: %s", tape_status_string(gs));
      offered += g.changes_accepted;
      in.changes = NULL;
      in.change_count = 0;
    }
    if (t >= next_local) {
      next_local += 66666667;
      in.time_ns = t;
      memcpy(in.position, pos, sizeof pos);
      const tape_status ls = tape_planner_local_step(p, &in, &out);
      CHECK(ls == TAPE_OK, "local step: %s", tape_status_string(ls));
      replans += (uint32_t)out.replanned;
      if (out.contacts > max_contacts) max_contacts = out.contacts;
      done = out.state == TAPE_STATE_DONE;
    }
  }
  const uint64_t allocs = tape_test_thread_allocations() - allocs0;
  CHECK(done, "the mission did not end in %.0f s (state %d)", (double)t / 1e9, out.state);
  CHECK(out.reason == TAPE_REASON_EXPLORED, "return reason %d, not explored", out.reason);
  CHECK(offered == n_pending, "%zu of %zu changes taken", offered, n_pending);
  CHECK(distance > 8.0, "flew only %.1f m", distance);
  CHECK(replans > 0, "never replanned");
  CHECK(allocs == 0, "%llu heap allocations from init to the end", (unsigned long long)allocs);
  const int reason = out.reason;
  /* A second mission in the same memory, with a reserve and one sortie. */
  badc = config;
  badc.tether_reserve = 2.0;
  CHECK(tape_planner_restart(p, &badc) == TAPE_ERR_CONFIG, "restart with reserve 2");
  config.max_sorties = 1;
  config.tether_reserve = 0.1;
  CHECK(tape_planner_restart(p, &config) == TAPE_OK, "restart");
  in.position[0] = 0;
  in.position[1] = 0;
  in.position[2] = 1;
  CHECK(tape_planner_local_step(p, &in, &out) == TAPE_OK && out.state == TAPE_STATE_EXPLORE, "after restart");
  printf("test_c_abi: %zu bytes, mission done (reason %d) in %.1f s, %.1f m flown, %u replans, %u contacts max, "
         "%zu map changes, %llu allocations; %d failures\n",
         size, reason, (double)t / 1e9, distance, replans, max_contacts, n_pending, (unsigned long long)allocs, failures);
  free(raw);
  return failures == 0 ? 0 : 1;
}
