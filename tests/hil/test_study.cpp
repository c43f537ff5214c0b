// The study's pure pieces: the mission list and its shards, rows and results.csv, the summary's
// figures on hand-made rows, and the mission settings' way to the workers' command line.
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "mission_options.h"
#include "sim/study.h"

using namespace tape::hil;

namespace {

StudySpec small_spec() {
  StudySpec s;
  s.planners = {"tape", "tsp"};
  s.worlds = {"stope-narrow", "hall-cluttered"};
  s.seeds = 3;
  s.first_seed = 5;
  return s;
}

// A row as a worker's summary would give it.
ResultRow row(std::size_t mission, const std::string& world, const std::string& planner, int seed, double distance,
              double max_tether, double final_tether, double explored, bool completed, double l_max = 40) {
  StudyMission m;
  m.index = mission;
  m.world = world;
  m.planner = planner;
  m.seed = static_cast<std::uint64_t>(seed);
  WorkerOutcome w;
  w.ok = true;
  w.summary = {{"world", world},
               {"planner", planner},
               {"seed", seed},
               {"distance_m", distance},
               {"max_tether_m", max_tether},
               {"final_tether_m", final_tether},
               {"l_max_m", l_max},
               {"explored_fraction", explored},
               {"completed", completed},
               {"cpu_s", 1.0 + static_cast<double>(mission)},
               {"cycles", {{"global", {{"count", 10}, {"p50_us", 123.5}}}}},
               {"options_chosen", {{"T_G", 3}, {"T^t_HG", 1}}}};
  w.cpu_s = 2.0 + static_cast<double>(mission);
  return mission_row(m, w);
}

ResultRow failed_row(std::size_t mission, const std::string& world, const std::string& planner, int seed) {
  StudyMission m;
  m.index = mission;
  m.world = world;
  m.planner = planner;
  m.seed = static_cast<std::uint64_t>(seed);
  WorkerOutcome w;
  w.error = "killed by signal 11 (Segmentation fault): \"bad\", really";
  return mission_row(m, w);
}

const nlohmann::json& planner_entry(const nlohmann::json& summary, const std::string& p) {
  for (const nlohmann::json& g : summary["planners"])
    if (g["planner"] == p) return g;
  ADD_FAILURE() << "no planner " << p;
  static const nlohmann::json none;
  return none;
}

}  // namespace

TEST(StudyPlan, OrderIsWorldPlannerSeedWithConsecutiveIndices) {
  const auto ms = expand_study(small_spec());
  ASSERT_EQ(ms.size(), 12u);
  for (std::size_t i = 0; i < ms.size(); ++i) EXPECT_EQ(ms[i].index, i);
  EXPECT_EQ(ms[0].world, "stope-narrow");
  EXPECT_EQ(ms[0].planner, "tape");
  EXPECT_EQ(ms[0].seed, 5u);
  EXPECT_EQ(ms[2].seed, 7u);
  EXPECT_EQ(ms[3].planner, "tsp");
  EXPECT_EQ(ms[6].world, "hall-cluttered");
  EXPECT_EQ(ms[11].config.world, "hall-cluttered");
  EXPECT_EQ(ms[11].config.seed, 7u);
  EXPECT_EQ(ms[11].config.planner, tape::planner::PlannerKind::kTsp);
}

TEST(StudyPlan, SweepSetsOneKAndKeepsTheOthers) {
  StudySpec s = small_spec();
  s.worlds = {"stope-narrow"};
  s.planners = {"tape"};
  s.seeds = 2;
  s.sweep = 3;
  s.values = {0, 10, 100};
  s.base.k1 = 2;
  const auto ms = expand_study(s);
  ASSERT_EQ(ms.size(), 6u);
  EXPECT_EQ(ms[0].config.k3, 0);
  EXPECT_EQ(ms[2].config.k3, 10);
  EXPECT_EQ(ms[5].config.k3, 100);
  for (const auto& m : ms) {
    EXPECT_EQ(m.config.k1, 2);
    EXPECT_EQ(m.config.k2, 7);
    EXPECT_EQ(m.config.k4, 10);
  }
  for (int k = 1; k <= 4; ++k) EXPECT_GE(default_sweep_values(k).size(), 5u);
}

TEST(StudyPlan, ShardsPartitionTheMissions) {
  for (std::size_t n = 1; n <= 7; ++n) {
    std::vector<int> owner(23, 0);
    for (std::size_t i = 1; i <= n; ++i)
      for (std::size_t m = 0; m < owner.size(); ++m)
        if (in_shard(m, {i, n})) ++owner[m];
    for (std::size_t m = 0; m < owner.size(); ++m) EXPECT_EQ(owner[m], 1) << "mission " << m << " of " << n << " shards";
  }
}

TEST(StudyPlan, ShardParsing) {
  Shard s;
  EXPECT_EQ(parse_shard("2/8", &s), "");
  EXPECT_EQ(s.index, 2u);
  EXPECT_EQ(s.count, 8u);
  EXPECT_EQ(parse_shard("1/1", &s), "");
  for (const char* bad : {"0/0", "3/2", "0/2", "a/b", "1", "/2", "1/", "1/2/3", "-1/2", "1/-2", " 1/2", "1.5/2", ""})
    EXPECT_NE(parse_shard(bad, &s), "") << bad;
  EXPECT_EQ(s.index, 1u);  // refused input leaves the shard as it was
}

TEST(StudyPlan, SpecRoundTripsThroughJson) {
  StudySpec s = small_spec();
  s.sweep = 2;
  s.values = {0, 3.5};
  s.base.k4 = 12.25;
  StudySpec back;
  std::string err;
  ASSERT_TRUE(spec_from_json(spec_json(s), &back, &err)) << err;
  EXPECT_EQ(back.planners, s.planners);
  EXPECT_EQ(back.worlds, s.worlds);
  EXPECT_EQ(back.seeds, 3u);
  EXPECT_EQ(back.first_seed, 5u);
  EXPECT_EQ(back.sweep, 2);
  EXPECT_EQ(back.values, s.values);
  EXPECT_EQ(back.base.k4, 12.25);
  EXPECT_FALSE(spec_from_json(nlohmann::json{{"planners", 3}}, &back, &err));
  EXPECT_NE(err, "");
}

TEST(StudyMissionOptions, WorkerArgumentsReproduceTheConfiguration) {
  MissionConfig c;
  c.home = tape::planner::Vec3(1.25, -2.0 / 3.0, 0.1);
  c.k1 = 0.3;
  c.k2 = 1.0 / 7.0;
  c.k3 = 100;
  c.k4 = 0;
  c.l_max = 33.3;
  c.speed = 1.7;
  c.resolution = 0.5;
  c.robot_radius = 0.4;
  c.lidar.range = 15;
  c.lidar.h_res_deg = c.lidar.v_res_deg = 3;
  c.scan_period = 0.25;
  c.max_time = 123.456;
  c.sorties = 2;
  c.tether_reserve = 0.035;
  c.can = true;
  c.can_faults = "loss=0.1";
  std::vector<std::string> args = mission_arguments(c);
  CLI::App app;
  MissionOptions o;
  add_mission_options(&app, o);
  std::reverse(args.begin(), args.end());  // CLI11 takes a reversed argument vector
  app.parse(args);
  ASSERT_EQ(apply_mission_options(o), "");
  const MissionConfig& b = o.mission;
  ASSERT_TRUE(b.home.has_value());
  EXPECT_EQ(*b.home, *c.home);  // bit for bit: %.17g
  EXPECT_EQ(b.k1, c.k1);
  EXPECT_EQ(b.k2, c.k2);
  EXPECT_EQ(b.k3, c.k3);
  EXPECT_EQ(b.k4, c.k4);
  EXPECT_EQ(b.l_max, c.l_max);
  EXPECT_EQ(b.speed, c.speed);
  EXPECT_EQ(b.resolution, c.resolution);
  EXPECT_EQ(b.robot_radius, c.robot_radius);
  EXPECT_EQ(b.lidar.range, c.lidar.range);
  EXPECT_EQ(b.lidar.h_res_deg, 3);
  EXPECT_EQ(b.lidar.v_res_deg, 3);
  EXPECT_EQ(b.scan_period, c.scan_period);
  EXPECT_EQ(b.max_time, c.max_time);
  EXPECT_EQ(b.sorties, 2);
  EXPECT_EQ(b.tether_reserve, c.tether_reserve);
  EXPECT_TRUE(b.can);
  EXPECT_EQ(b.can_faults, "loss=0.1");
}

// A study's workers get the hidden flags; the command that reproduces a failed mission does not.
TEST(StudyMissionOptions, WorkerArgumentsForTheStudyAndForAReproduction) {
  const std::vector<StudyMission> ms = expand_study(small_spec());
  const std::vector<std::string> alone = worker_arguments(ms[0]);
  const std::string cache = "/tmp/w/0";
  const std::vector<std::string> worker = worker_arguments(ms[0], &cache);
  ASSERT_EQ(worker.size(), alone.size() + 3);
  EXPECT_TRUE(std::equal(alone.begin(), alone.end(), worker.begin()));
  EXPECT_EQ(std::vector<std::string>(worker.end() - 3, worker.end()),
            (std::vector<std::string>{"--study-worker", "--world-cache", "/tmp/w/0"}));
  EXPECT_EQ(std::count(alone.begin(), alone.end(), "--study-worker"), 0);
  const std::string none;
  EXPECT_EQ(worker_arguments(ms[0], &none).back(), "--study-worker");
}

// Longest first: a world not started yet, then the world whose missions take longest; within a
// world, seed by seed.
TEST(StudyRun, WorkersStartLongestFirst) {
  std::vector<StudyMission> ms(7);
  const char* worlds[] = {"a", "a", "a", "a", "b", "b", "c"};
  const std::uint64_t seeds[] = {1, 2, 1, 2, 1, 1, 1};  // a: two planners × seeds 1, 2
  for (std::size_t i = 0; i < ms.size(); ++i) {
    ms[i].index = i;
    ms[i].world = worlds[i];
    ms[i].seed = seeds[i];
  }
  SpawnOrder order(ms);
  using Running = std::vector<std::pair<std::size_t, double>>;
  EXPECT_EQ(order.next({}), 0u);                    // every world unstarted: the plan's first
  EXPECT_EQ(order.next(Running{{0, 1.0}}), 4u);     // b and c unstarted: b, the first of them
  EXPECT_EQ(order.next(Running{{0, 2.0}, {4, 1.0}}), 6u);  // c unstarted
  // None done: a's running mission has taken longer than b's (lower bounds 4 s and 3 s); a's
  // seed 1 again before its seed 2.
  EXPECT_EQ(order.next(Running{{0, 4.0}, {4, 3.0}}), 2u);
  order.finished(0, 10.0);
  order.finished(4, 20.0);  // b's missions take twice a's
  EXPECT_EQ(order.next(Running{{2, 1.0}}), 5u);
  EXPECT_FALSE(order.empty());
  EXPECT_EQ(order.next(Running{{2, 2.0}, {5, 1.0}}), 1u);  // only a is left: seed 2
  EXPECT_EQ(order.next(Running{{2, 2.0}, {5, 1.0}}), 3u);
  EXPECT_TRUE(order.empty());
}

TEST(StudyMissionOptions, BadValuesNameTheField) {
  MissionOptions o;
  o.home = "1,2";
  EXPECT_EQ(apply_mission_options(o).rfind("--home:", 0), 0u);
  o.home.clear();
  o.k = "1,2,3";
  EXPECT_EQ(apply_mission_options(o).rfind("--k:", 0), 0u);
  o.k = "1,2,3,-4";
  EXPECT_EQ(apply_mission_options(o).rfind("--k:", 0), 0u);
  o.k.clear();
  o.mission.speed = -1;
  EXPECT_EQ(apply_mission_options(o).rfind("--speed", 0), 0u);
}

TEST(StudyRows, FlattenedSummaryWithIdentityColumnsFirst) {
  const ResultRow r = row(4, "stope-narrow", "tape", 9, 100, 30, 0.2, 0.995, true);
  EXPECT_EQ(r.at("mission"), "4");
  EXPECT_EQ(r.at("seed"), "9");
  EXPECT_EQ(r.at("k2"), "7.0");
  EXPECT_EQ(r.at("cycles.global.p50_us"), "123.5");
  EXPECT_EQ(r.at("options_chosen.T^t_HG"), "1");
  EXPECT_EQ(r.at("completed"), "true");
  EXPECT_EQ(r.count("error"), 0u);  // empty cells are absent, as they read back
  const std::vector<std::string> cols = result_columns({r});
  ASSERT_GE(cols.size(), 10u);
  EXPECT_EQ(cols[0], "mission");
  EXPECT_EQ(cols[1], "world");
  EXPECT_EQ(cols[2], "planner");
  EXPECT_EQ(cols[3], "seed");
  for (const char* need : {"distance_m", "max_tether_m", "final_tether_m", "l_max_m", "explored_fraction", "completed",
                           "error", "cycles.local.p99_us", "worker_cpu_s"})
    EXPECT_NE(std::find(cols.begin(), cols.end(), need), cols.end()) << need;
  // The ones the fixed list does not know come last, sorted.
  EXPECT_EQ(cols[cols.size() - 2], "options_chosen.T^t_HG");
  EXPECT_EQ(cols.back(), "options_chosen.T_G");
}

TEST(StudyRows, CsvRoundTripKeepsQuotesCommasAndNewlines) {
  std::vector<ResultRow> rows = {row(0, "stope-narrow", "tape", 1, 10, 5, 0, 1, true), failed_row(1, "a,b \"c\"", "tsp", 1)};
  rows[1]["error"] += "\nsecond line";
  const std::string csv = results_csv(rows);
  std::vector<ResultRow> back;
  std::string err;
  ASSERT_TRUE(parse_results_csv(csv, &back, &err)) << err;
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0], rows[0]);
  EXPECT_EQ(back[1], rows[1]);
  EXPECT_EQ(results_csv(back), csv);
}

TEST(StudyRows, MalformedCsvIsRefusedWithTheLine) {
  std::vector<ResultRow> rows;
  std::string err;
  EXPECT_FALSE(parse_results_csv("", &rows, &err));
  EXPECT_FALSE(parse_results_csv("mission,world,planner,seed,error\n0,w,p,1\n", &rows, &err));
  EXPECT_EQ(err, "line 2: 4 fields, the header has 5");
  EXPECT_FALSE(parse_results_csv("mission,world,planner,seed,error\n0,w,p,1,\"x\n", &rows, &err));
  EXPECT_EQ(err.rfind("line 2:", 0), 0u);
  EXPECT_FALSE(parse_results_csv("mission,world,planner,seed,error\nx,w,p,1,\n", &rows, &err));
  EXPECT_FALSE(parse_results_csv("mission,world,planner,seed\n", &rows, &err));  // no error column
  EXPECT_TRUE(parse_results_csv("mission,world,planner,seed,error\r\n0,w,p,1,\r\n", &rows, &err)) << err;
  EXPECT_EQ(rows.size(), 1u);
}

TEST(StudySummary, PercentagesOverheadAndFailures) {
  StudySpec s;
  s.planners = {"tape", "tsp"};
  s.worlds = {"w"};
  s.seeds = 3;
  std::vector<ResultRow> rows = {
      row(0, "w", "tape", 1, 104, 30, 0.1, 0.995, true),   // +4 % against tsp seed 1
      row(1, "w", "tape", 2, 90, 45, 0.9, 0.98, true),     // -10 %; above L_MAX; not recovered
      failed_row(2, "w", "tape", 3),
      row(3, "w", "tsp", 1, 100, 50, 3, 0.999, true),
      row(4, "w", "tsp", 2, 100, 38, 0.5, 0.99, true),
      row(5, "w", "tsp", 3, 80, 30, 0.0, 0.5, false),      // not completed: no pair
  };
  const nlohmann::json j = study_summary(s, rows);
  EXPECT_EQ(j["missions"], 6);
  EXPECT_EQ(j["failed"], 1);
  const nlohmann::json& t = planner_entry(j, "tape");
  EXPECT_EQ(t["runs"], 3);
  EXPECT_EQ(t["failed"], 1);
  EXPECT_DOUBLE_EQ(t["within_l_max_pct"].get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(t["final_tether_le_0_5_m_pct"].get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(t["explored_ge_0_99_pct"].get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(t["distance_overhead_vs_tsp_pct"].get<double>(), -3.0);
  EXPECT_EQ(t["overhead_pairs"], 2);
  EXPECT_DOUBLE_EQ(t["median_cpu_s"].get<double>(), 2.5);  // workers' CPU of missions 0 and 1
  const nlohmann::json& p = planner_entry(j, "tsp");
  EXPECT_EQ(p["failed"], 0);
  EXPECT_NEAR(p["within_l_max_pct"].get<double>(), 200.0 / 3.0, 1e-9);  // 38 and 30 <= 40
  EXPECT_NEAR(p["final_tether_le_0_5_m_pct"].get<double>(), 200.0 / 3.0, 1e-9);
  EXPECT_NEAR(p["completed_pct"].get<double>(), 200.0 / 3.0, 1e-9);
  EXPECT_DOUBLE_EQ(p["distance_overhead_vs_tsp_pct"].get<double>(), 0.0);
  ASSERT_EQ(j["by_world"].size(), 2u);
  // Without tsp in the study there is no overhead to report.
  s.planners = {"tape"};
  rows.resize(3);
  EXPECT_TRUE(planner_entry(study_summary(s, rows), "tape")["distance_overhead_vs_tsp_pct"].is_null());
}

TEST(StudySummary, AllFailedGivesNoPercentages) {
  StudySpec s;
  s.planners = {"tape"};
  s.worlds = {"w"};
  const nlohmann::json j = study_summary(s, {failed_row(0, "w", "tape", 1)});
  const nlohmann::json& t = planner_entry(j, "tape");
  EXPECT_EQ(t["runs"], 1);
  EXPECT_EQ(t["failed"], 1);
  EXPECT_TRUE(t["within_l_max_pct"].is_null());
  EXPECT_TRUE(t["median_cpu_s"].is_null());
}

TEST(StudyRows, TimingColumns) {
  EXPECT_TRUE(is_timing_column("cycles.global.p50_us"));
  EXPECT_TRUE(is_timing_column("cpu_s"));
  EXPECT_TRUE(is_timing_column("worker_wall_s"));
  EXPECT_FALSE(is_timing_column("cycles.global.count"));
  EXPECT_FALSE(is_timing_column("distance_m"));
  EXPECT_FALSE(is_timing_column("heap_allocations_after_init"));
}
