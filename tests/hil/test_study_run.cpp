// `tape study` end to end, running the real tool (TAPE_BIN) and its `tape sim` workers:
// failed workers become rows with their error (never dropped), a worker past --worker-timeout is
// killed and reported, an interrupted study leaves nothing, and (StudyTiny, label slow) a tiny
// study's results.csv, figures, and shards 1/2 + 2/2 merged equal to the unsharded run.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "sim/draw.h"
#include "sim/study.h"

extern char** environ;

namespace fs = std::filesystem;
using namespace tape::hil;

namespace {

struct Result {
  int rc = -1;
  std::string out, err;
};

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

class StudyDir : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    root_ = fs::path(::testing::TempDir()) / ("tape_study_" + name + "_" + std::to_string(getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(root_);
  }
  std::string path(const std::string& rel) const { return (root_ / rel).string(); }

  // Runs `tape ARGS` through the shell, stdout and stderr to files.
  Result tape(const std::string& args) const {
    const std::string o = path("stdout.txt"), e = path("stderr.txt");
    const std::string cmd = std::string(TAPE_BIN) + " " + args + " >" + o + " 2>" + e;
    const int st = std::system(cmd.c_str());
    Result r;
    r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    r.out = slurp(o);
    r.err = slurp(e);
    return r;
  }

  std::vector<ResultRow> rows(const std::string& dir) const {
    std::vector<ResultRow> r;
    std::string err;
    EXPECT_TRUE(parse_results_csv(slurp(dir + "/results.csv"), &r, &err)) << dir << ": " << err;
    return r;
  }

  fs::path root_;
};

// The row without what depends on the machine's speed.
ResultRow deterministic(ResultRow r) {
  std::erase_if(r, [](const auto& kv) { return is_timing_column(kv.first); });
  return r;
}

}  // namespace

TEST_F(StudyDir, FailedWorkersAreRowsWithTheirError) {
  std::ofstream(path("bad.bt")) << "# Octomap OcTree binary file\nthis is not a tree\n";
  const std::string out = path("out");
  const std::string args = "study --planners tape,tsp --worlds " + path("bad.bt") + " --home 0,0,0 --seeds 1 --out " + out;
  Result r = tape(args);
  EXPECT_EQ(r.rc, 1) << r.err;
  EXPECT_NE(r.err.find("2 of 2 missions failed"), std::string::npos) << r.err;
  std::vector<ResultRow> rs = rows(out);
  ASSERT_EQ(rs.size(), 2u);
  for (std::size_t i = 0; i < rs.size(); ++i) {
    EXPECT_EQ(rs[i]["mission"], std::to_string(i));
    EXPECT_EQ(rs[i]["error"].rfind("exit 2: tape: error: sim: ", 0), 0u) << rs[i]["error"];
    EXPECT_EQ(rs[i].count("distance_m"), 0u);
  }
  EXPECT_EQ(rs[1]["planner"], "tsp");
  EXPECT_TRUE(fs::exists(out + "/logs/mission-0.txt"));
  EXPECT_TRUE(fs::exists(out + "/logs/mission-1.txt"));
  const nlohmann::json s = nlohmann::json::parse(slurp(out + "/summary.json"));
  EXPECT_EQ(s["failed"], 2);
  EXPECT_FALSE(fs::exists(out + "/fig3-distance.png"));  // nothing succeeded, nothing to draw
  // Again into the same folder with one planner: the earlier study's files go (no stale log).
  r = tape("study --planners tape --worlds " + path("bad.bt") + " --home 0,0,0 --seeds 1 --out " + out);
  EXPECT_EQ(r.rc, 1);
  EXPECT_EQ(rows(out).size(), 1u);
  EXPECT_TRUE(fs::exists(out + "/logs/mission-0.txt"));
  EXPECT_FALSE(fs::exists(out + "/logs/mission-1.txt"));
  for (const auto& e : fs::directory_iterator(out)) EXPECT_NE(e.path().filename().string().rfind(".tape-study", 0), 0u);
}

TEST_F(StudyDir, WorkerPastTheTimeoutIsKilledAndReported) {
  const std::string out = path("out");
  const Result r = tape("study --planners tape --worlds stope-large --seeds 1 --worker-timeout 0.3 --out " + out);
  EXPECT_EQ(r.rc, 1) << r.err;
  std::vector<ResultRow> rs = rows(out);
  ASSERT_EQ(rs.size(), 1u);
  EXPECT_NE(rs[0]["error"].find("--worker-timeout of 0.3 s"), std::string::npos) << rs[0]["error"];
  EXPECT_LT(std::stod(rs[0]["worker_wall_s"]), 30.0);
}

// Without --worlds a study flies the paper's four environments (32 samples per planner at the
// default 8 seeds), not the HIL rig's room. Every worker is killed at once: only the plan counts.
TEST_F(StudyDir, DefaultWorldsAreThePapersFour) {
  const std::string out = path("out");
  const Result r = tape("study --planners tsp --seeds 1 --worker-timeout 0.05 --no-progress --out " + out);
  EXPECT_EQ(r.rc, 1) << r.err;
  std::vector<ResultRow> rs = rows(out);
  ASSERT_EQ(rs.size(), 4u);
  const char* expect[] = {"stope-incline", "stope-narrow", "stope-large", "hall-cluttered"};
  for (std::size_t i = 0; i < rs.size(); ++i) EXPECT_EQ(rs[i]["world"], expect[i]);
}

TEST_F(StudyDir, InterruptedStudyLeavesNothing) {
  const std::string out = path("out");
  std::vector<std::string> args{TAPE_BIN, "study", "--planners", "tape", "--worlds", "stope-large", "--seeds", "2",
                                "--jobs", "1", "--out", out};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid;
  ASSERT_EQ(posix_spawn(&pid, TAPE_BIN, nullptr, nullptr, argv.data(), environ), 0);
  // Wait for the study to set up its folder and start a worker, then interrupt it.
  for (int i = 0; i < 200 && !fs::exists(out); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  kill(pid, SIGINT);
  int st = 0;
  ASSERT_EQ(waitpid(pid, &st, 0), pid);
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 130);
  EXPECT_FALSE(fs::exists(out));  // made by this study, so removed again
}

// Shard folders made by hand (no missions flown): the merge checks them against the plan.
TEST_F(StudyDir, MergeChecksTheShardsAgainstThePlan) {
  StudySpec spec;
  spec.planners = {"tape", "tsp"};
  spec.worlds = {"stope-narrow"};
  spec.seeds = 2;
  const std::vector<StudyMission> plan = expand_study(spec);
  ASSERT_EQ(plan.size(), 4u);
  auto write_shard = [&](const std::string& dir, std::size_t index, std::vector<ResultRow> rows,
                         const StudySpec& sp) {
    fs::create_directories(dir);
    nlohmann::json m = {{"tape_study", 1}, {"spec", spec_json(sp)}, {"missions_total", expand_study(sp).size()},
                        {"shard", {{"index", index}, {"count", 2}}}, {"files", {"results.csv", "study.json"}}};
    std::ofstream(dir + "/study.json") << m.dump(2);
    std::ofstream(dir + "/results.csv") << results_csv(rows);
  };
  std::vector<ResultRow> rows;
  for (const StudyMission& m : plan) {
    WorkerOutcome w;
    w.ok = true;
    w.summary = {{"distance_m", 100.0 + static_cast<double>(m.index)}, {"max_tether_m", 20.0}, {"final_tether_m", 0.1},
                 {"l_max_m", 40.0}, {"explored_fraction", 0.995}, {"completed", true}};
    rows.push_back(mission_row(m, w));
  }
  write_shard(path("a"), 1, {rows[0], rows[2]}, spec);
  write_shard(path("b"), 2, {rows[1], rows[3]}, spec);
  Result r = tape("study merge " + path("b") + " " + path("a") + " --out " + path("out"));
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(slurp(path("out/results.csv")), results_csv(rows));  // in the plan's order
  const nlohmann::json s = nlohmann::json::parse(slurp(path("out/summary.json")));
  EXPECT_DOUBLE_EQ(s["planners"][0]["distance_overhead_vs_tsp_pct"].get<double>(), 0.5 * (-200.0 / 102 - 200.0 / 103));
  EXPECT_EQ(nlohmann::json::parse(slurp(path("out/study.json")))["shard"]["count"], 1);

  // A row that is not the plan's mission at its index.
  ResultRow odd = rows[1];
  odd["seed"] = "9";
  write_shard(path("b"), 2, {odd, rows[3]}, spec);
  r = tape("study merge " + path("a") + " " + path("b") + " --out " + path("bad"));
  EXPECT_EQ(r.rc, 2);
  EXPECT_EQ(r.err, "tape: error: study merge: results.csv: mission 1 is stope-narrow tape seed 9, the plan has "
                   "stope-narrow tape seed 2\n");
  // A row missing.
  write_shard(path("b"), 2, {rows[3]}, spec);
  r = tape("study merge " + path("a") + " " + path("b") + " --out " + path("bad"));
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("b/results.csv: 1 rows for the shard's 2 missions"), std::string::npos) << r.err;
  // A row twice.
  write_shard(path("b"), 2, {rows[1], rows[1], rows[3]}, spec);
  r = tape("study merge " + path("a") + " " + path("b") + " --out " + path("bad"));
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("mission 1 appears twice"), std::string::npos) << r.err;
  // Another study's shard.
  StudySpec other = spec;
  other.base.speed = 2;
  write_shard(path("b"), 2, {rows[1], rows[3]}, other);
  r = tape("study merge " + path("a") + " " + path("b") + " --out " + path("bad"));
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("not the same study as " + path("a") + " (mission_arguments differ)"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("bad")));
}

// The runner hands a world and seed flown more than once a cache folder, and removes it after
// the last of them; a world flown once gets none.
TEST_F(StudyDir, TheWorldCacheIsGivenThenRemoved) {
  StudySpec s;
  s.planners = {"tape", "tsp"};
  s.worlds = {"stope-narrow"};
  s.seeds = 1;
  s.base.max_time = 4;
  RunnerOptions ro;
  ro.exe = TAPE_BIN;
  ro.jobs = 1;
  ro.work_dir = path("work");
  ro.world_cache = path("work/worlds");
  fs::create_directories(ro.work_dir);
  std::vector<WorkerOutcome> out;
  ASSERT_TRUE(run_missions(expand_study(s), ro, &out));
  for (const WorkerOutcome& w : out) EXPECT_TRUE(w.ok) << w.error;
  EXPECT_TRUE(fs::is_directory(ro.world_cache)) << "the workers were given the folder";
  EXPECT_TRUE(fs::is_empty(ro.world_cache)) << "the world and seed's folder is gone after its last mission";
  s.planners = {"tape"};
  ro.world_cache = path("work/worlds-once");
  ASSERT_TRUE(run_missions(expand_study(s), ro, &out));
  EXPECT_TRUE(out[0].ok) << out[0].error;
  EXPECT_FALSE(fs::exists(ro.world_cache)) << "a world flown once is not written";
}

// Label slow: about 10 missions of a few seconds of CPU each.
TEST_F(StudyDir, StudyTinyShardsMergeAndFigures) {
  const std::string base = "study --planners tape,tsp --worlds stope-narrow --seeds 2 --max-time 8 --no-progress";
  const Result whole = tape(base + " --out " + path("whole"));
  ASSERT_EQ(whole.rc, 0) << whole.err;
  EXPECT_EQ(whole.err, "");  // not a terminal: no progress bar
  EXPECT_NE(whole.out.find("tape "), std::string::npos);  // the summary table
  const std::vector<ResultRow> all = rows(path("whole"));
  ASSERT_EQ(all.size(), 4u);
  const char* expect[][2] = {{"tape", "1"}, {"tape", "2"}, {"tsp", "1"}, {"tsp", "2"}};
  for (std::size_t i = 0; i < all.size(); ++i) {
    const ResultRow& r = all[i];
    EXPECT_EQ(r.at("mission"), std::to_string(i));
    EXPECT_EQ(r.at("world"), "stope-narrow");
    EXPECT_EQ(r.at("planner"), expect[i][0]);
    EXPECT_EQ(r.at("seed"), expect[i][1]);
    EXPECT_EQ(r.count("error"), 0u) << r.at("error");
    for (const char* c : {"distance_m", "max_tether_m", "final_tether_m", "l_max_m", "explored_fraction", "completed",
                          "cycles.global.count", "cycles.local.p99_us", "heap_allocations_after_init", "worker_cpu_s"})
      EXPECT_EQ(r.count(c), 1u) << c;
    EXPECT_GT(std::stod(r.at("distance_m")), 1.0);  // it flew
    EXPECT_GT(std::stod(r.at("l_max_m")), 10.0);
  }
  // The header holds the required columns.
  const std::string head = slurp(path("whole/results.csv")).substr(0, slurp(path("whole/results.csv")).find('\n'));
  EXPECT_EQ(head.rfind("mission,world,planner,seed,", 0), 0u) << head;
  const nlohmann::json s = nlohmann::json::parse(slurp(path("whole/summary.json")));
  EXPECT_EQ(s["missions"], 4);
  EXPECT_EQ(s["failed"], 0);
  ASSERT_EQ(s["planners"].size(), 2u);
  EXPECT_EQ(s["planners"][0]["planner"], "tape");
  EXPECT_EQ(s["planners"][0]["runs"], 2);
  if (drawing_available()) {
    for (const char* f : {"fig3-distance", "fig3-max-tether", "fig5-final-tether"})
      for (const char* ext : {".png", ".svg"}) EXPECT_GT(fs::file_size(path("whole/") + f + ext), 1000u) << f << ext;
  }

  // Shards 1/2 and 2/2, merged: the same rows (timings aside), in the same order.
  for (const char* sh : {"1", "2"}) {
    const Result r = tape(base + " --shard " + sh + "/2 --out " + path(std::string("shard") + sh));
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(rows(path(std::string("shard") + sh)).size(), 2u);
    EXPECT_FALSE(fs::exists(path(std::string("shard") + sh + "/summary.json")));  // only a merge summarises
  }
  const Result m = tape("study merge " + path("shard2") + " " + path("shard1") + " --out " + path("merged"));
  ASSERT_EQ(m.rc, 0) << m.err;
  const std::vector<ResultRow> merged = rows(path("merged"));
  ASSERT_EQ(merged.size(), all.size());
  for (std::size_t i = 0; i < all.size(); ++i) EXPECT_EQ(deterministic(merged[i]), deterministic(all[i])) << "row " << i;
  EXPECT_EQ(result_columns(merged), result_columns(all));
  if (drawing_available()) {
    EXPECT_TRUE(fs::exists(path("merged/fig3-max-tether.svg")));
  }
  const nlohmann::json ms = nlohmann::json::parse(slurp(path("merged/summary.json")));
  EXPECT_EQ(ms["planners"][1]["within_l_max_pct"], s["planners"][1]["within_l_max_pct"]);
  // A shard left out is refused, naming it.
  const Result part = tape("study merge " + path("shard1") + " --out " + path("part"));
  EXPECT_EQ(part.rc, 2);
  EXPECT_EQ(part.err, "tape: error: study merge: shard 2/2 missing\n");
  EXPECT_FALSE(fs::exists(path("part")));

  // A sweep of k1 over two values: its figures against the value.
  const Result sw = tape("study --sweep k1 --values 0,10 --seeds 1 --max-time 8 --out " + path("sweep"));
  ASSERT_EQ(sw.rc, 0) << sw.err;
  const std::vector<ResultRow> sr = rows(path("sweep"));
  ASSERT_EQ(sr.size(), 2u);
  EXPECT_EQ(sr[0].at("k1"), "0.0");
  EXPECT_EQ(sr[1].at("k1"), "10.0");
  EXPECT_EQ(sr[1].at("k2"), "7.0");
  EXPECT_EQ(sr[0].at("world"), "stope-narrow");
  if (drawing_available()) {
    for (const char* f : {"distance", "max-tether", "final-tether"})
      EXPECT_TRUE(fs::exists(path("sweep/sweep-k1-") + f + ".png")) << f;
  }
}
