#include "sim/mission.h"

#include <octomap/OcTree.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <sstream>
#include <vector>

#include "sim/mapper.h"
#include "sim/planner_endpoint.h"
#include "sim/true_tether.h"
#include "tape/fi/octomap_ingest.h"
#include "tape/hil/can_rig.h"
#include "tape/rt/alloc_guard.h"

namespace tape::hil {

using planner::Explorer;
using planner::MissionState;

namespace {

constexpr rt::Nanos kGlobalPeriod = 100 * rt::kMillisecond;
constexpr rt::Nanos kLocalPeriod = 66'666'667;
constexpr rt::Nanos kVehiclePeriod = 20 * rt::kMillisecond;
constexpr rt::Nanos kCanPeriod = 2 * rt::kMillisecond;

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

CycleFigures figures(const rt::TaskStats& s) {
  CycleFigures f;
  f.count = s.cycles();
  f.p50_us = static_cast<double>(s.runtime().percentile(0.5)) / 1e3;
  f.p99_us = static_cast<double>(s.runtime().percentile(0.99)) / 1e3;
  f.max_us = static_cast<double>(s.runtime().max()) / 1e3;
  return f;
}

// The planner's limits for this world: the map covers V; the rest are the planner's defaults.
planner::ExplorerLimits limits_for(const World& w, const MissionConfig& c) {
  planner::ExplorerLimits l;
  l.map = w.map_limits(c.resolution);
  l.map.robot_radius = c.robot_radius;
  return l;
}

}  // namespace

std::string check_config(const MissionConfig& c) {
  auto finite_pos = [](double v) { return std::isfinite(v) && v > 0; };
  if (!finite_pos(c.speed) || c.speed > 20) return "--speed must be in (0, 20] m/s";
  // 0 is the world's own voxel: a built-in's or a mesh's is known here, a tree's once it is read
  // (the world's build then checks the robot radius against it).
  const double res = c.resolution == 0 ? default_resolution(c.world) : c.resolution;
  if (!std::isfinite(c.resolution) || (res != 0 && (res < 0.02 || res > 2.0)))
    return "--resolution must be in [0.02, 2] m, or 0 (the world's own)";
  if (!std::isfinite(c.robot_radius) || c.robot_radius < 0 || (res != 0 && c.robot_radius > 9 * res))
    return "--robot-radius must be in [0, 9 voxels]";
  const double ks[] = {c.k1, c.k2, c.k3, c.k4};
  for (double k : ks)
    if (!std::isfinite(k) || k < 0 || k > 1e4) return "--k: every k must be in [0, 10000]";
  if (!std::isfinite(c.l_max) || c.l_max < 0) return "--l-max must be >= 0 m (0: the world's L_MAX)";
  if (!finite_pos(c.scan_period) || c.scan_period > 60) return "--scan-period must be in (0, 60] s";
  if (!finite_pos(c.max_time)) return "--max-time must be > 0 s";
  if (c.sorties < 1 || c.sorties > 100) return "--sorties must be in [1, 100]";
  if (!(c.tether_reserve >= 0 && c.tether_reserve <= 0.5)) return "--tether-reserve must be in [0, 0.5] (a share of L_MAX)";
  const std::string lidar = Lidar::check(c.lidar);
  if (!lidar.empty()) return lidar;
  return check_endpoint_config(c);
}

Mission::~Mission() = default;

const octomap::OcTree& Mission::tree() const { return mapper_->tree(); }

std::unique_ptr<Mission> Mission::create(const MissionConfig& c, std::string* error) {
  *error = check_config(c);
  if (!error->empty()) return nullptr;
  std::unique_ptr<Mission> m(new Mission());
  m->config_ = c;
  WorldOptions wo;
  wo.resolution = c.resolution;
  wo.seed = c.seed;
  wo.home = c.home;
  wo.robot_radius = c.robot_radius;
  wo.sensor_range = c.lidar.range;
  m->world_ = make_world_cached(c.world, wo, c.world_cache, error);
  if (!m->world_) return nullptr;
  const World& w = *m->world_;
  m->config_.resolution = w.grid().resolution;  // 0 was the world's own

  // The planner, carved from one block, as on the flight computer.
  const planner::ExplorerLimits lim = limits_for(w, c);
  const planner::LimitsCheck lc = planner::check_limits(lim.map);
  if (!lc.ok) {
    *error = std::string(c.world) + ": " + lc.message;
    return nullptr;
  }
  Explorer::plan(m->plan_, lim);
  m->block_ = rt::MemoryBlock::allocate(m->plan_.total_bytes());
  rt::Carver carver(m->plan_, m->block_);
  m->explorer_ = std::make_unique<Explorer>();
  if (!m->explorer_->init(carver, lim) || !carver.complete()) {
    *error = std::string("planner: cannot set up the planner (") + carver.error() + ")";
    return nullptr;
  }
  planner::ExplorerConfig ec;
  ec.kind = c.planner;
  ec.k1 = c.k1;
  ec.k2 = c.k2;
  ec.k3 = c.k3;
  ec.k4 = c.k4;
  ec.l_max = c.l_max > 0 ? c.l_max : w.l_max();
  ec.seed = c.seed;
  ec.max_sorties = c.sorties;
  ec.tether_reserve = c.tether_reserve;
  if (const char* v = std::getenv("TAPE_DEBUG_IDLE_CYCLES")) ec.max_idle_global_cycles = std::atoi(v);  // experiments
  if (std::getenv("TAPE_DEBUG_NO_RETRACE")) ec.retrace_home = false;  // experiments
  if (std::getenv("TAPE_DEBUG_INCREMENTAL_CLUSTERS")) ec.incremental_clusters = true;  // experiments
  ec.goal_hold_radius = c.goal_hold_radius;
  ec.goal_hysteresis_share = c.goal_hysteresis_share;
  if (const char* v = std::getenv("TAPE_DEBUG_HOLD_RADIUS")) ec.goal_hold_radius = std::atof(v);  // experiments
  if (const char* v = std::getenv("TAPE_DEBUG_HOLD_SHARE")) ec.goal_hysteresis_share = std::atof(v);  // experiments
  ec.tight_chords = c.tight_chords;
  if (const char* v = std::getenv("TAPE_DEBUG_TIGHT_CHORDS")) ec.tight_chords = std::atoi(v) != 0;  // experiments
  ec.commit_retrace = c.commit_retrace;
  if (const char* v = std::getenv("TAPE_DEBUG_COMMIT_RETRACE")) ec.commit_retrace = std::atoi(v) != 0;  // experiments
  if (const char* v = std::getenv("TAPE_DEBUG_GREEDY_HOLD")) ec.greedy_hold = std::atoi(v) != 0;  // experiments
  if (const char* v = std::getenv("TAPE_DEBUG_POCKET_CELLS")) ec.grid_pocket_cells = static_cast<std::uint32_t>(std::atol(v));  // experiments
  ec.stand_in_cells = c.stand_in_cells;
  if (const char* v = std::getenv("TAPE_DEBUG_STAND_IN_CELLS")) ec.stand_in_cells = static_cast<std::uint32_t>(std::atol(v));  // experiments
  m->lidar_rng_.reseed(c.seed, 0x4C69444152ull);  // "LiDAR": its own stream, independent of the planner's
  m->explorer_->start(w.home(), ec);
  if (!(m->planner_ = make_endpoint(c, lim, ec, w.home(), *m->explorer_, error))) return nullptr;

  m->mapper_ = std::make_unique<Mapper>(w, c.lidar);
  m->ingest_ = std::make_unique<fi::OctomapIngest>(m->explorer_->map().grid());
  const std::string fit = m->ingest_->check(m->mapper_->tree());
  if (!fit.empty()) {
    *error = "map: " + fit;
    return nullptr;
  }
  m->queue_ = std::make_unique<planner::MapChangeQueue>();
  TrueTetherConfig ttc;
  if (const char* v = std::getenv("TAPE_DEBUG_TRUTH_CHECKS")) ttc.max_checks = std::atoi(v);  // experiments
  m->true_tether_ = std::make_unique<TrueTether>(w.truth(), w.home(), ttc);
  if (std::getenv("TAPE_DEBUG_SHADOW")) {
    const planner::TetherLimits tl = lim.tether;
    m->shadow_mem_.resize(tl.max_contacts * (1 + tl.max_relax_depth));
    m->shadow_ = std::make_unique<planner::TetherModel>();
    planner::TetherConfig tc;
    if (const char* v = std::getenv("TAPE_SHADOW_TC")) {  // name=value,… (experiments)
      char key[32];
      double val;
      int n = 0;
      while (std::sscanf(v, "%31[^=]=%lf%n", key, &val, &n) == 2) {
        const std::string k = key;
        if (k == "apex") tc.apex_fraction = val;
        else if (k == "band") tc.band_fraction = val;
        else if (k == "standoff") tc.standoff_fraction = val;
        else if (k == "slide") tc.slide = val != 0;
        else if (k == "step") tc.step_fraction = val;
        else if (k == "relax") tc.intermediate_relaxation = val != 0;
        else if (k == "folds") tc.release_folds = val != 0;
        else if (k == "passes") tc.slide_passes = static_cast<std::uint32_t>(val);
        else if (k == "prec") tc.bisection_precision = val;
        v += n;
        if (*v == ',') ++v;
      }
    }
    m->shadow_->init(m->shadow_mem_.data(), m->shadow_mem_.data() + tl.max_contacts, tl, tc);
    m->shadow_->reset(w.home());
    m->string_on_map_ = std::make_unique<TrueTether>(m->explorer_->map().obstacles(), w.home());
  }
  if (c.can || !c.can_faults.empty()) {
    CanRigConfig rc;
    std::string err;
    if (!parse_can_faults(c.can_faults, rc.faults, err)) {
      *error = err;
      return nullptr;
    }
    m->can_ = std::make_unique<CanRig>(rc);
  }
  m->pos_ = w.home();
  m->trajectory_.push_back(m->pos_);

  // The lock-step task table.
  const rt::Nanos scan = rt::from_seconds(c.scan_period);
  m->runner_.add({"sensor", scan, 0, 0, -1, scan, 0}, &Mission::sensor_task, m.get());
  m->runner_.add({"global", kGlobalPeriod, 0, 0, -1, kGlobalPeriod, 0}, &Mission::global_task, m.get());
  m->runner_.add({"local", kLocalPeriod, 0, 0, -1, kLocalPeriod, 0}, &Mission::local_task, m.get());
  m->runner_.add({"vehicle", kVehiclePeriod, 0, 0, -1, kVehiclePeriod, 0}, &Mission::vehicle_task, m.get());
  if (m->can_) m->runner_.add({"can", kCanPeriod, 0, 0, -1, kCanPeriod, 0}, &Mission::can_task, m.get());
  static const char* kGlobalPhases[] = {"map", "frontier", "costs", "tsp"};
  static const char* kLocalPhases[] = {"tether", "follow", "plan"};
  for (const char* p : kGlobalPhases) m->runner_.stats(1).add_phase(p);
  for (const char* p : kLocalPhases) m->runner_.stats(2).add_phase(p);
  m->recorders_.emplace_back(m->runner_.stats(1));
  m->recorders_.emplace_back(m->runner_.stats(2));
  m->result_.planner_memory_bytes = m->plan_.total_bytes();
  m->result_.l_max_m = ec.l_max;
  return m;
}

namespace {

// Debug lines: the true tether's vertices, '!' after one inside a solid voxel.
void print_true_tether(const World& w, const TrueTether& t) {
  for (const Vec3& q : t.polyline())
    std::fprintf(stderr, " (%.4f %.4f %.4f)%s", q.x(), q.y(), q.z(), w.truth().point_free(q) ? "" : "!");
}

// Debug: a copy of the true tether flown through [first, last) and settled.
template <class It>
TrueTether true_tether_along(const TrueTether& from, It first, It last) {
  TrueTether t = from;
  for (; first != last; ++first) t.step(*first);
  t.settle(100000);
  return t;
}

}  // namespace

void Mission::sensor_task(void* self, const rt::Tick&) {
  auto* m = static_cast<Mission*>(self);
  // The sensor's attitude at this scan: any heading, tilted by up to one elevation step.
  const double yaw = m->lidar_rng_.uniform(0.0, 2.0 * M_PI);
  const double tilt_axis = m->lidar_rng_.uniform(0.0, 2.0 * M_PI);
  const double tilt = m->lidar_rng_.uniform(0.0, m->config_.lidar.v_res_deg * M_PI / 180.0);
  const Eigen::Matrix3d attitude =
      (Eigen::AngleAxisd(tilt, Vec3(std::cos(tilt_axis), std::sin(tilt_axis), 0.0)) *
       Eigen::AngleAxisd(yaw, Vec3::UnitZ())).toRotationMatrix();
  m->mapper_->scan(m->pos_, attitude);
  ++m->result_.scans;
  m->ingest_->add_changes(m->mapper_->tree());
  m->ingest_->pump(*m->queue_);
}

void Mission::global_task(void* self, const rt::Tick& t) {
  auto* m = static_cast<Mission*>(self);
  if (m->done_) return;
  m->ingest_->pump(*m->queue_);  // what did not fit at the last scan
  planner::PlannerInput in;
  in.now = t.release;
  in.position = m->pos_;
  in.changes = m->queue_.get();
  in.device = m->device_;
  rt::PhaseRecorder& rec = m->recorders_[0];
  rt::AllocGuard guard;
  rec.begin();
  m->last_global_ = m->planner_->global_cycle(in, rec.probe());
  m->result_.heap_allocations_after_init += guard.allocations();
  if (std::getenv("TAPE_DEBUG_GLOBAL")) {
    const planner::GlobalOutput& g = m->last_global_;
    if (!g.idle)
      std::fprintf(stderr,
                   "g t=%.1f goal=%u (%.1f %.1f %.1f) held=%d margin=%.0f tour=%.1f clusters=%u reachable=%u aside=%u "
                   "abandoned=%u no_viewpoint=%u out_of_tether=%u home=%d\n",
                   rt::to_seconds(t.release), g.goal_id, g.goal.x(), g.goal.y(), g.goal.z(), g.goal_held ? 1 : 0,
                   g.goal_margin, g.tour_length, g.clusters, g.reachable, g.set_aside, g.abandoned, g.no_viewpoint,
                   g.out_of_tether, g.return_home ? 1 : 0);
  }
  if (m->snapshot_) m->snapshot_->maybe_capture(*m, rt::to_seconds(t.release));
}

void SnapshotRecorder::maybe_capture(const Mission& m, double t) {
  if (t - last_look_ < 5.0) return;
  last_look_ = t;
  const planner::GlobalOutput& g = m.last_global();
  if (snap_.taken && g.clusters <= snap_.clusters) return;
  const planner::Explorer& e = m.explorer();
  Snapshot s;
  s.taken = true;
  s.t = t;
  s.clusters = g.clusters;
  s.drone = m.trajectory().back();
  s.trajectory_points = m.trajectory().size();
  const auto& grid = e.map().grid();
  for (const planner::Cluster& c : e.global().frontiers().clusters())
    for (const planner::FrontierVoxel& v : e.global().frontiers().voxels(c)) s.frontiers.push_back(grid.center(v.index));
  for (std::size_t i = 0; i < g.tour.size(); ++i) {
    s.tour.push_back(g.tour[i]);
    if (i > 0 && i + 1 < g.tour.size()) s.viewpoints.push_back(g.tour[i]);
  }
  for (const planner::Contact& c : e.tether().contacts()) {
    s.tether.push_back(c.p);
    s.contacts.push_back(c.p);
  }
  s.tether.push_back(s.drone);
  for (int o = 0; o < planner::kPathOptions; ++o) {
    const auto p = e.local().option_path(static_cast<planner::PathOption>(o));
    s.options.emplace_back(p.begin(), p.end());
  }
  if (g.have_goal) s.goal = g.goal;
  snap_ = std::move(s);
}

void Mission::local_task(void* self, const rt::Tick& t) {
  auto* m = static_cast<Mission*>(self);
  if (m->done_) return;
  planner::PlannerInput in;
  in.now = t.release;
  in.position = m->pos_;
  in.device = m->device_;
  rt::PhaseRecorder& rec = m->recorders_[1];
  std::uint64_t allocs;
  const rt::Nanos c0 = rt::monotonic_now();
  {
    rt::AllocGuard guard;
    rec.begin();
    m->planner_->local_cycle(in, rec.probe());
    allocs = guard.allocations();
  }
  const double cycle_us = static_cast<double>(rt::monotonic_now() - c0) / 1e3;
  m->result_.heap_allocations_after_init += allocs;
  const planner::PlannerOutput& out = m->planner_->output();
  if (out.replanned && std::getenv("TAPE_DEBUG_LOCAL")) {
    const planner::LocalPlan& lp = m->explorer_->local().result();
    std::fprintf(stderr, "t=%.1f %s pos=(%.1f %.1f %.1f) goal=(%.1f %.1f %.1f) L=%.1f cp=%u chosen=%s q=%u fail=%u grid=%u snapfail=%u rebuilt=%u tight=%u us=%.0f |",
                 rt::to_seconds(t.release), planner::to_string(out.state), m->pos_.x(), m->pos_.y(), m->pos_.z(),
                 out.goal.x(), out.goal.y(), out.goal.z(), out.tether_length, out.contacts, planner::to_string(lp.chosen),
                 lp.rrt_queries, lp.rrt_failures, lp.rrt_grid_paths, lp.snap_failures, lp.retrace_rebuilt, lp.retrace_tight, cycle_us);
    for (int o = 0; o < planner::kPathOptions; ++o) {
      const planner::OptionScore& sc = lp.options[o];
      if (sc.built)
        std::fprintf(stderr, " %s:%s c=%.1f maxL=%.1f L=%.1f cp=%u f=%.0f", planner::to_string(static_cast<planner::PathOption>(o)),
                     sc.ok ? "ok" : "FAIL", sc.cost, sc.max_length, sc.end_length, sc.end_contacts, sc.f);
    }
    std::fprintf(stderr, "\n");
    if (std::getenv("TAPE_DEBUG_PATHS") && out.state == MissionState::kReturnHome) {
      std::fprintf(stderr, "  pos %.2f %.2f %.2f\n  contacts:", m->pos_.x(), m->pos_.y(), m->pos_.z());
      for (const auto& c : m->explorer_->tether().contacts()) std::fprintf(stderr, " (%.2f %.2f %.2f)", c.p.x(), c.p.y(), c.p.z());
      std::fprintf(stderr, "\n  true:");
      print_true_tether(*m->world_, *m->true_tether_);
      for (int o = 0; o < planner::kPathOptions; ++o) {
        std::fprintf(stderr, "\n  %s:", planner::to_string(static_cast<planner::PathOption>(o)));
        for (const Vec3& q : m->explorer_->local().option_path(static_cast<planner::PathOption>(o)))
          std::fprintf(stderr, " (%.2f %.2f %.2f)", q.x(), q.y(), q.z());
      }
      std::fprintf(stderr, "\n");
      {  // Two ways home from here, densified: the raw chain reversed (before the fan) and the
         // exact flight reversed; each flown by the model, by a copy of the true tether and (with
         // TAPE_DEBUG_SHADOW) by the model's algorithm on the truth's voxels.
        static std::vector<planner::Contact> cs2(64), snaps2(64 * 4);
        static std::vector<Vec3> mem(std::size_t{1} << 20), mem2(std::size_t{1} << 20);
        const planner::TetherConfig tc;
        auto predict = [&](const planner::TetherModel& from, const planner::CollisionSpace& space, const planner::Path& p) {
          planner::TetherModel scratch;
          scratch.init(cs2.data(), snaps2.data(), planner::TetherLimits{}, tc);
          return from.predict(space, p.span().subspan(1), scratch);
        };
        auto truth_along = [&](const planner::Path& p) {
          const auto rest = p.span().subspan(1);
          return true_tether_along(*m->true_tether_, rest.begin(), rest.end());
        };
        const auto crumbs = m->explorer_->global().roadmap().nodes();
        std::vector<Vec3> chain{m->pos_};
        chain.insert(chain.end(), crumbs.rbegin(), crumbs.rend());
        const std::vector<Vec3> back(m->trajectory_.rbegin(), m->trajectory_.rend());
        planner::Path dense, dense2;
        dense.init(mem.data(), mem.size());
        dense2.init(mem2.data(), mem2.size());
        planner::densify(chain, 0.1, dense);
        planner::densify(back, 0.1, dense2);
        const planner::TetherModel& model = m->explorer_->tether();
        const planner::CollisionSpace& obst = m->explorer_->map().obstacles();
        const planner::TetherPrediction pr = predict(model, obst, dense), pf = predict(model, obst, dense2);
        std::fprintf(stderr, "  raw chain (%zu crumbs): max %.1f end %.1f cp %u\n", crumbs.size(), pr.max_length, pr.end_length, pr.end_contacts);
        {  // The explorer's way home (the crumbs still ahead and the vias), reversed, unshortened,
           // predicted in 0.1 m steps and in the planner's 1 m ones.
          const auto wh = m->explorer_->way_home();
          std::vector<Vec3> wchain{m->pos_};
          wchain.insert(wchain.end(), wh.rbegin(), wh.rend());
          static std::vector<Vec3> memw(std::size_t{1} << 20);
          planner::Path dw;
          dw.init(memw.data(), memw.size());
          for (const double step : {0.1, 1.0}) {
            dw.clear();
            planner::densify(wchain, step, dw);
            const planner::TetherPrediction pw = predict(model, obst, dw);
            std::fprintf(stderr, "  way home (%zu points) at %.1f m steps: max %.1f end %.1f cp %u\n", wh.size(), step,
                         pw.max_length, pw.end_length, pw.end_contacts);
          }
        }
        int blocked_obst = 0, blocked_xi = 0, blocked_truth = 0;
        for (std::size_t i = 1; i < crumbs.size(); ++i) {
          blocked_obst += !obst.segment_free(crumbs[i - 1], crumbs[i]);
          blocked_xi += !m->explorer_->map().xi().segment_free(crumbs[i - 1], crumbs[i]);
          blocked_truth += !m->world_->truth().segment_free(crumbs[i - 1], crumbs[i]);
        }
        std::fprintf(stderr, "  chain chords blocked now: obstacles %d, xi %d, truth %d\n", blocked_obst, blocked_xi, blocked_truth);
        std::fprintf(stderr, "  flight reversed (%zu points): max %.1f end %.1f cp %u ok %d degraded %d\n", back.size(), pf.max_length,
                     pf.end_length, pf.end_contacts, pf.ok, pf.degraded);
        const TrueTether tf = truth_along(dense2), tc2 = truth_along(dense);
        std::fprintf(stderr, "  truth now %.1f; flight reversed: end %.1f (%zu contacts); raw chain reversed: end %.1f (%zu contacts)\n",
                     m->true_tether_->length(), tf.length(), tf.contact_count(), tc2.length(), tc2.contact_count());
        if (m->shadow_)
          std::fprintf(stderr, "  shadow now %.1f; flight reversed: end %.1f; raw chain reversed: end %.1f\n", m->shadow_->length(),
                       predict(*m->shadow_, m->world_->truth(), dense2).end_length,
                       predict(*m->shadow_, m->world_->truth(), dense).end_length);
      }
      // The prediction along T^t_CPG with other settings of the scratch model.
      static std::vector<planner::Contact> cs(64), snaps(64 * 4);
      const auto path = m->explorer_->local().option_path(planner::PathOption::kCPGt);
      if (path.size() > 1) {
        for (int variant = 0; variant < 4; ++variant) {
          planner::TetherConfig tc;
          tc.slide = variant >= 2;
          tc.step_fraction = variant % 2 ? 2.0 : 0.5;
          planner::TetherModel scratch;
          scratch.init(cs.data(), snaps.data(), planner::TetherLimits{}, tc);
          std::vector<Vec3> dense;
          for (std::size_t i = 1; i < path.size(); ++i) dense.push_back(path[i]);
          const planner::TetherPrediction pr = m->explorer_->tether().predict(m->explorer_->map().obstacles(), dense, scratch);
          std::fprintf(stderr, "  predict slide=%d step=%.1f: max %.1f end %.1f cp %u ok %d degraded %d\n", tc.slide, tc.step_fraction,
                       pr.max_length, pr.end_length, pr.end_contacts, pr.ok, pr.degraded);
        }
      }
    }
  }
  if (const char* uw = std::getenv("TAPE_DEBUG_UNWIND")) {
    // PERIOD[,FROM] seconds: a copy of the true tether flown back along the exact flight so far.
    // Finds the moment the flight reversed stops bringing the tether home (stope-large seed 1:
    // 0 m up to t = 944.3 s, 149 m from 944.4 s, after a release on a huge pillar 5 m below the
    // dome whose triangle was free by a dense check).
    double per = 50, from = 0;
    std::sscanf(uw, "%lf,%lf", &per, &from);
    const double now = rt::to_seconds(t.release);
    if (per > 0 && now >= from && now >= m->debug_unwind_next_) {
      m->debug_unwind_next_ = now + per;
      const TrueTether back = true_tether_along(*m->true_tether_, m->trajectory_.rbegin(), m->trajectory_.rend());
      std::fprintf(stderr, "unwind t=%.1f pos (%.1f %.1f %.1f) true L=%.2f (%zu vertices); the flight reversed ends with %.2f (%zu vertices)\n",
                   now, m->pos_.x(), m->pos_.y(), m->pos_.z(), m->true_tether_->length(), m->true_tether_->polyline().size(),
                   back.length(), back.polyline().size());
    }
  }
  if (std::getenv("TAPE_DEBUG_TRUTH")) {
    const auto cs = m->explorer_->tether().contacts();
    static bool bad_before = false;
    bool bad = false;
    for (std::size_t i = 0; i < cs.size(); ++i) {
      const Vec3& a = cs[i].p;
      const Vec3& b = i + 1 < cs.size() ? cs[i + 1].p : m->pos_;
      if (!m->world_->truth().segment_free(a, b)) {
        Vec3 fe, bl;
        m->world_->truth().first_blocked(a, b, &fe, &bl);
        if (!bad_before) {
          std::fprintf(stderr, "t=%.2f model segment %zu (%.2f %.2f %.2f)-(%.2f %.2f %.2f) blocked in truth at (%.2f %.2f %.2f); planner map there: %d\n",
                       rt::to_seconds(t.release), i, a.x(), a.y(), a.z(), b.x(), b.y(), b.z(), bl.x(), bl.y(), bl.z(),
                       static_cast<int>(m->explorer_->map().state_at(bl)));
        }
        bad = true;
      }
    }
    bad_before = bad;
    static bool tbad_before = false;
    bool tbad = false;
    const auto& tp = m->true_tether_->polyline();
    for (std::size_t i = 0; i + 1 < tp.size(); ++i) {
      Vec3 fe, bl;
      if (m->world_->truth().first_blocked(tp[i], tp[i + 1], &fe, &bl) && (bl - tp[i]).norm() > 0.02 && (bl - tp[i + 1]).norm() > 0.02) {
        if (!tbad_before)
          std::fprintf(stderr, "t=%.2f TRUE segment %zu (%.3f %.3f %.3f)-(%.3f %.3f %.3f) blocked in truth at (%.3f %.3f %.3f)\n",
                       rt::to_seconds(t.release), i, tp[i].x(), tp[i].y(), tp[i].z(), tp[i + 1].x(), tp[i + 1].y(), tp[i + 1].z(),
                       bl.x(), bl.y(), bl.z());
        tbad = true;
      }
    }
    tbad_before = tbad;
  }
  if (const char* w = std::getenv("TAPE_DEBUG_TETHER")) {
    double t0 = 0, t1 = 0;
    if (std::sscanf(w, "%lf,%lf", &t0, &t1) == 2 && rt::to_seconds(t.release) >= t0 && rt::to_seconds(t.release) <= t1) {
      std::fprintf(stderr, "t=%.2f pos (%.2f %.2f %.2f) model L=%.2f:", rt::to_seconds(t.release), m->pos_.x(), m->pos_.y(), m->pos_.z(), out.tether_length);
      for (const auto& c : m->explorer_->tether().contacts()) std::fprintf(stderr, " (%.2f %.2f %.2f)", c.p.x(), c.p.y(), c.p.z());
      {
        const auto cs = m->explorer_->tether().contacts();
        Vec3 fe, bl;
        if (!cs.empty() && m->world_->truth().first_blocked(cs.back().p, m->pos_, &fe, &bl))
          std::fprintf(stderr, " [last leg blocked in truth at (%.2f %.2f %.2f), map %d]", bl.x(), bl.y(), bl.z(),
                       static_cast<int>(m->explorer_->map().state_at(bl)));
      }
      std::fprintf(stderr, "\n      true L=%.2f:", m->true_tether_->length());
      print_true_tether(*m->world_, *m->true_tether_);
      std::fprintf(stderr, "\n");
      if (m->shadow_) {
        std::fprintf(stderr, "      shadow L=%.2f:", m->shadow_->length());
        for (const auto& c : m->shadow_->contacts()) std::fprintf(stderr, " (%.2f %.2f %.2f)", c.p.x(), c.p.y(), c.p.z());
        std::fprintf(stderr, "\n");
      }
    }
  }
  m->setpoints_.assign(out.setpoints.begin(), out.setpoints.end());
  m->samples_.push_back({rt::to_seconds(t.release), m->pos_, m->true_tether_->length(), out.tether_length,
                         out.contacts, out.state, out.chosen});
  if (out.state == MissionState::kDone) m->done_ = true;
}

void Mission::vehicle_task(void* self, const rt::Tick& t) {
  auto* m = static_cast<Mission*>(self);
  m->now_ = t.release;
  if (m->done_) return;
  // A holonomic point flying the setpoint path at constant speed.
  double left = m->config_.speed * rt::to_seconds(kVehiclePeriod);
  std::size_t i = 1;
  Vec3 p = m->pos_;
  while (left > 0 && i < m->setpoints_.size()) {
    const Vec3 d = m->setpoints_[i] - p;
    const double n = d.norm();
    if (n <= left) {
      p = m->setpoints_[i];
      left -= n;
      ++i;
    } else {
      p += d * (left / n);
      left = 0;
    }
  }
  if ((p - m->pos_).squaredNorm() > 0) {
    m->result_.distance_m += (p - m->pos_).norm();
    m->pos_ = p;
    m->trajectory_.push_back(p);
    m->true_tether_->step(p);
    if (m->shadow_) {
      m->shadow_->update(m->world_->truth(), p);
      m->string_on_map_->step(p);
      static int k = 0;
      if (++k % 50 == 0 || std::fabs(m->shadow_->length() - m->true_tether_->length()) > 1.0) {
        static bool said = false;
        if (k % 50 == 0 || !said) {
          std::fprintf(stderr, "shadow t=%.2f pos (%.2f %.2f %.2f) shadow L=%.2f cp=%zu true L=%.2f cp=%zu\n", rt::to_seconds(t.release), p.x(), p.y(), p.z(),
                       m->shadow_->length(), m->shadow_->contact_count(), m->true_tether_->length(), m->true_tether_->contact_count());
          if ((std::fabs(m->shadow_->length() - m->true_tether_->length()) > 1.0 && !said) ||
              std::getenv("TAPE_DEBUG_SHADOW_ALL")) {
            said = true;
            for (const auto& c : m->shadow_->contacts()) std::fprintf(stderr, " (%.2f %.2f %.2f)", c.p.x(), c.p.y(), c.p.z());
            std::fprintf(stderr, "\n true:");
            print_true_tether(*m->world_, *m->true_tether_);
            std::fprintf(stderr, "\n");
          }
        }
      }
    }
  }
}

void Mission::can_task(void* self, const rt::Tick& t) {
  auto* m = static_cast<Mission*>(self);
  // The modelled length from the planner that flies (under --fc the local explorer only mirrors the map).
  const CanRigState& s = m->can_->step(t.release, m->planner_->tether_length(), m->true_tether_->length());
  switch (s.health.action) {
    case fi::SafeAction::None: m->device_ = planner::DeviceRequest::kNone; break;
    case fi::SafeAction::Hold: m->device_ = planner::DeviceRequest::kHold; break;
    case fi::SafeAction::ReturnHome: m->device_ = planner::DeviceRequest::kReturnHome; break;
  }
}

const MissionResult& Mission::run(const ProgressFn& progress, SnapshotRecorder* snapshot) {
  snapshot_ = snapshot;
  const double cpu0 = cpu_seconds();
  const rt::Nanos end = rt::from_seconds(config_.max_time);
  rt::Nanos next_report = 0;
  while (!done_ && runner_.now() < end && planner_->ok()) {
    runner_.step();
    if (progress && runner_.now() >= next_report) {
      progress(mapper_->explored_fraction(), rt::to_seconds(runner_.now()),
               planner::to_string(planner_->output().state));
      next_report = runner_.now() + 2 * rt::kSecond;
    }
  }
  result_.timed_out = !done_;
  result_.cpu_s = cpu_seconds() - cpu0;
  if (std::getenv("TAPE_DEBUG_TASKS")) {
    const rt::TaskStats* t[rt::LockstepRunner::kMaxTasks];
    for (std::size_t i = 0; i < runner_.task_count(); ++i) t[i] = &runner_.stats(i);
    rt::print_task_table(stderr, t, runner_.task_count());
    for (std::size_t i = 0; i < runner_.task_count(); ++i)
      std::fprintf(stderr, "%s total %.2f s\n", t[i]->name(), t[i]->runtime().mean() * static_cast<double>(t[i]->cycles()) * 1e-9);
  }
  finish();
  return result_;
}

void Mission::finish() {
  MissionResult& r = result_;
  const planner::PlannerOutput& out = planner_->output();
  r.world = world_->name();
  r.planner = planner::to_string(config_.planner);
  r.seed = config_.seed;
  r.resolution_m = config_.resolution;
  r.end_state = planner::to_string(out.state);
  r.return_reason = planner::to_string(out.reason);
  r.returned_home = out.state == MissionState::kDone;
  r.mission_time_s = rt::to_seconds(runner_.now());
  true_tether_->settle(20000);  // the final length, fully relaxed
  r.max_tether_m = true_tether_->max_length();
  r.final_tether_m = true_tether_->length();
  if (std::getenv("TAPE_DEBUG_TRUTH_CHECKS")) {
    const TrueTetherStats& ts = true_tether_->stats();
    std::fprintf(stderr, "truth: steps %llu checks %llu out_of_budget %llu removed %llu slides %llu final %.2f m, %zu contacts\n",
                 static_cast<unsigned long long>(ts.steps), static_cast<unsigned long long>(ts.checks),
                 static_cast<unsigned long long>(ts.out_of_budget), static_cast<unsigned long long>(ts.removed),
                 static_cast<unsigned long long>(ts.slides), true_tether_->length(), true_tether_->contact_count());
    for (const Vec3& q : true_tether_->polyline()) std::fprintf(stderr, " (%.17g %.17g %.17g)", q.x(), q.y(), q.z());
    std::fprintf(stderr, "\n");
  }
  r.model_max_tether_m = planner_->tether_max_length();
  r.model_final_tether_m = planner_->tether_length();
  if (string_on_map_) {
    string_on_map_->settle(20000);
    std::fprintf(stderr, "string pulling on the map: final %.2f max %.2f contacts %zu\n", string_on_map_->length(), string_on_map_->max_length(), string_on_map_->contact_count());
  }
  if (shadow_)
    std::fprintf(stderr, "shadow (model on truth): final %.2f max %.2f contacts %zu | true final %.2f max %.2f | model final %.2f max %.2f\n",
                 shadow_->length(), shadow_->max_length(), shadow_->contact_count(), r.final_tether_m, r.max_tether_m,
                 r.model_final_tether_m, r.model_max_tether_m);
  r.explored_fraction = explored_fraction(*world_, explorer_->map());
  if (std::getenv("TAPE_DEBUG_UNSEEN")) {  // the observable voxels the planner's map never knew, per 2 m cell
    std::map<std::array<int, 3>, int> cells;
    for (const std::uint32_t i : world_->observable()) {
      const Vec3 c = world_->grid().center(i);
      if (explorer_->map().state_at(c) != planner::Occupancy::kUnknown) continue;
      ++cells[{static_cast<int>(std::floor(c.x() / 2)), static_cast<int>(std::floor(c.y() / 2)),
               static_cast<int>(std::floor(c.z() / 2))}];
    }
    std::vector<std::pair<int, std::array<int, 3>>> by;
    for (const auto& [k, n] : cells) by.push_back({n, k});
    std::sort(by.rbegin(), by.rend());
    std::fprintf(stderr, "unseen observable voxels: %zu cells of 2 m\n", by.size());
    for (std::size_t k = 0; k < by.size() && k < 25; ++k)
      std::fprintf(stderr, "  %5d at (%d..%d, %d..%d, %d..%d)\n", by[k].first, 2 * by[k].second[0], 2 * by[k].second[0] + 2,
                   2 * by[k].second[1], 2 * by[k].second[1] + 2, 2 * by[k].second[2], 2 * by[k].second[2] + 2);
  }
  r.contact_points_max = planner_->diagnostics().contacts_max;
  r.completed = r.returned_home && out.reason == planner::ReturnReason::kExplored;
  r.global = figures(runner_.stats(1));
  r.local = figures(runner_.stats(2));
  r.diagnostics = planner_->diagnostics();
  planner_->finish(r);
  if (can_) {
    r.can = true;
    const fi::DeviceHealth& h = can_->state().health;
    r.can_holds = static_cast<std::uint32_t>(h.holds);
    r.can_return_homes = static_cast<std::uint32_t>(h.return_homes);
    std::ostringstream reasons;
    for (std::uint32_t bit = 1; bit; bit <<= 1)
      if (h.cause & bit) reasons << (reasons.tellp() > 0 ? "," : "") << fi::health::name(bit);
    r.can_reasons = reasons.str();
  }
}

}  // namespace tape::hil
