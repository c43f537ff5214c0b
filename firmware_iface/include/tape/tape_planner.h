/* tape_planner.h: the TAPE planner as a C library, for flight firmware that embeds it instead of
 * running tape-fc. The whole API is this header.
 *
 * Model: the caller owns all memory. tape_planner_memory_size() says how many bytes a set of
 * limits needs; tape_planner_init() builds the planner inside a block of that size that the caller
 * hands in (TAPE_MEMORY_ALIGN-aligned: static storage, a linker section, or one allocation at
 * start-up). Nothing in this library calls malloc, new or any allocator, at init or afterwards,
 * and no C++ exception crosses this interface (a bug inside terminates instead of unwinding
 * into C). The planner never reads a clock: time is an input. Same inputs, same outputs, bit for
 * bit (randomness is seeded from tape_config.seed).
 *
 * Each mission: init (or restart), then call tape_planner_global_step() at 10 Hz and
 * tape_planner_local_step() at 15 Hz from ONE thread (they share the map; never concurrently).
 * Map changes (from SLAM: voxels that became free or occupied) are offered to the global step;
 * what does not fit the planner's queue this time is reported so the caller offers it again.
 *
 *   size_t n = tape_planner_memory_size(&limits);           // 0: limits refused
 *   void* mem = aligned_alloc(TAPE_MEMORY_ALIGN, n);        // or static storage
 *   tape_planner* p;
 *   if (tape_planner_init(mem, n, &limits, &config, &p) != TAPE_OK) ...
 *   every 100 ms: in.changes = ..; tape_planner_global_step(p, &in, &g);  // g.changes_accepted
 *   every 66.7 ms: tape_planner_local_step(p, &in, &out);   // out.setpoints, out.state
 *
 * Time: memory_size O(1); init O(size of the block) (it zeroes the map); global step bounded by
 * the limits (map changes per cycle, frontier and TSP work bounds; paper Alg. 2); local step
 * bounded by the RRT node and iteration limits (paper Alg. 3). Typical figures are in
 * firmware_iface/README.md.
 * Memory: the block only (21.9 MB for a 12 x 6 x 4 m volume at 0.25 m: mostly the planner's
 * default capacities, the voxel store grows with the volume; 1 MiB of it is the change queue);
 * a few kB of stack per call.
 */
#ifndef TAPE_TAPE_PLANNER_H
#define TAPE_TAPE_PLANNER_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
#define TAPE_NOEXCEPT noexcept
extern "C" {
#else
#define TAPE_NOEXCEPT
#endif

#define TAPE_PLANNER_ABI_VERSION 2 /* 2: tape_config.tether_reserve, max_sorties */
#define TAPE_MEMORY_ALIGN 64
#define TAPE_MAX_SETPOINTS 256
#define TAPE_MAP_QUEUE 65536 /* map changes the planner holds before a global step takes them */

typedef enum tape_status {
  TAPE_OK = 0,
  TAPE_ERR_NULL = 1,            /* a required pointer is NULL */
  TAPE_ERR_LIMITS = 2,          /* limits refused: volume empty or too large, resolution, radius */
  TAPE_ERR_CONFIG = 3,          /* mission refused: home outside V, l_max <= 0, k, planner kind, sorties, reserve */
  TAPE_ERR_MEMORY_SIZE = 4,     /* the block is smaller than tape_planner_memory_size() */
  TAPE_ERR_MEMORY_ALIGN = 5,    /* the block is not TAPE_MEMORY_ALIGN-aligned */
  TAPE_ERR_INPUT = 6,           /* non-finite position, negative time, device or voxel state out of range */
  TAPE_ERR_NOT_INITIALISED = 7  /* not a planner made by tape_planner_init() */
} tape_status;

typedef enum tape_planner_kind {
  TAPE_PLANNER_TAPE = 0,          /* the paper's planner: TSP tour + five local path options */
  TAPE_PLANNER_TSP = 1,           /* baselines (paper Fig. 3) */
  TAPE_PLANNER_NEAREST = 2,
  TAPE_PLANNER_NEAREST_LOCAL = 3,
  TAPE_PLANNER_BIGGEST = 4,
  TAPE_PLANNER_GTAPE = 5,
  TAPE_PLANNER_GTAPE_LOCAL = 6
} tape_planner_kind;

typedef enum tape_mission_state {
  TAPE_STATE_EXPLORE = 0,
  TAPE_STATE_RETURN_HOME = 1,
  TAPE_STATE_DONE = 2,   /* back home: the mission is over */
  TAPE_STATE_HOLD = 3    /* the devices asked to hold */
} tape_mission_state;

typedef enum tape_return_reason {
  TAPE_REASON_NONE = 0,
  TAPE_REASON_EXPLORED = 1,  /* no frontier left */
  TAPE_REASON_TETHER = 2,    /* what is left is beyond the tether */
  TAPE_REASON_NO_PATH = 3,
  TAPE_REASON_DEVICE = 4     /* the devices asked to return home */
} tape_return_reason;

typedef enum tape_device_request { TAPE_DEVICE_NONE = 0, TAPE_DEVICE_HOLD = 1, TAPE_DEVICE_RETURN_HOME = 2 } tape_device_request;

typedef enum tape_occupancy { TAPE_VOXEL_UNKNOWN = 0, TAPE_VOXEL_FREE = 1, TAPE_VOXEL_OCCUPIED = 2 } tape_occupancy;

/* The planner's capacities. The voxel grid covers volume_min..volume_max (metres, map frame, z up;
 * the corner is snapped down to a multiple of the resolution): tape_planner_grid() says where. */
typedef struct tape_limits {
  double volume_min[3];
  double volume_max[3];
  double resolution;               /* voxel edge, m (0.02 .. 2) */
  double robot_radius;             /* free space is eroded by this, m (0 .. 9 voxels) */
  uint32_t max_changes_per_cycle;  /* map changes applied per global step; 0: 20000 */
} tape_limits;

typedef struct tape_config {
  double home[3];       /* inside the volume */
  double l_max;         /* usable tether length, m (> 0) */
  double k[4];          /* decision function weights k1..k4, each in [0, 10000] (paper: 1, 7, 1, 10) */
  uint64_t seed;        /* RRT seed */
  int32_t planner;      /* tape_planner_kind */
  int32_t max_sorties;  /* flights out from home at most, 1 .. 100; 0: the planner's default (3) */
  double tether_reserve; /* share of l_max the plans keep unused, [0, 0.5]; 0: none (the paper's) */
} tape_config;

/* One voxel of the grid changed to `state` (tape_occupancy). Out of the grid: ignored. */
typedef struct tape_voxel_change {
  int32_t x, y, z;
  uint8_t state;
} tape_voxel_change;

typedef struct tape_input {
  int64_t time_ns;                   /* the caller's monotonic time (>= 0) */
  double position[3];                /* the drone, m */
  int32_t device;                    /* tape_device_request: what the spool/ESC supervision asks */
  const tape_voxel_change* changes;  /* global step: offered to the map (may be NULL with count 0) */
  size_t change_count;
} tape_input;

typedef struct tape_global_output {
  size_t changes_accepted;   /* the first this many of the offered changes were taken; offer the rest again */
  uint32_t changes_applied;  /* voxels that changed state in the map this step */
  int32_t have_goal;
  double goal[3];            /* the next viewpoint */
  uint32_t clusters;         /* frontier clusters */
  double tour_length;        /* m, drone -> viewpoints -> home */
  int32_t return_home;       /* nothing left to explore (or reach) */
} tape_global_output;

typedef struct tape_local_output {
  int32_t state;     /* tape_mission_state */
  int32_t reason;    /* tape_return_reason */
  int32_t chosen;    /* the path option taken at the last replan (0 T_G .. 4 T^t_CPG) */
  int32_t replanned; /* this step replanned */
  int32_t have_goal;
  double goal[3];
  double tether_length;  /* the tether model, m */
  double tether_max;     /* its longest so far, m */
  uint32_t contacts;     /* contact points, home included */
  uint32_t setpoint_count;
  double setpoints[TAPE_MAX_SETPOINTS][3]; /* [0] is the drone; fly them in order */
} tape_local_output;

typedef struct tape_planner tape_planner; /* opaque; lives inside the caller's block */

/* Bytes of memory the planner needs for these limits, a multiple of TAPE_MEMORY_ALIGN (as
 * aligned_alloc requires); 0 if they are refused (or NULL). O(1). */
size_t tape_planner_memory_size(const tape_limits* limits) TAPE_NOEXCEPT;

/* Builds the planner in `memory` (`size` bytes, TAPE_MEMORY_ALIGN-aligned) and starts a mission
 * from config->home; *out is the planner (it points into `memory`). The block must stay valid
 * and untouched by the caller while the planner is in use; there is nothing to free. */
tape_status tape_planner_init(void* memory, size_t size, const tape_limits* limits,
                              const tape_config* config, tape_planner** out) TAPE_NOEXCEPT;

/* A new mission: the map cleared, the tether at home. */
tape_status tape_planner_restart(tape_planner* planner, const tape_config* config) TAPE_NOEXCEPT;

/* 10 Hz: the offered map changes into the queue (as many as fit), then paper Alg. 2 (frontiers,
 * clusters, viewpoints, open-path TSP). */
tape_status tape_planner_global_step(tape_planner* planner, const tape_input* in, tape_global_output* out) TAPE_NOEXCEPT;

/* 15 Hz: paper Alg. 3 (tether model with the newest pose, path options, decision function);
 * the setpoints and the mission state. */
tape_status tape_planner_local_step(tape_planner* planner, const tape_input* in, tape_local_output* out) TAPE_NOEXCEPT;

/* The voxel grid: voxel (x, y, z) spans origin + [x, x + 1) * resolution, ...; 0 <= x < dims[0]. */
tape_status tape_planner_grid(const tape_planner* planner, double origin[3], double* resolution, int32_t dims[3]) TAPE_NOEXCEPT;

/* The TAPE_PLANNER_ABI_VERSION this library was built with. A caller built against another
 * header must not call it further (the structs differ): check at start-up that it equals the
 * header's. O(1). */
uint32_t tape_planner_abi_version(void) TAPE_NOEXCEPT;

/* "ok", "a required pointer is NULL", ...: a static string. */
const char* tape_status_string(tape_status status) TAPE_NOEXCEPT;

#ifdef __cplusplus
}
#endif

#endif /* TAPE_TAPE_PLANNER_H */
