// tape-fc's configuration file: the shipped default loads, format → load is exact, and every bad
// file is refused with one line naming the file and the field.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <string>

#include "tape/fi/fc/config.h"
#include "tape/fi/fc/tasks.h"

using namespace tape::fi::fc;

namespace {

const char* kGood = R"(
[link]
address = "udp:127.0.0.1:14650"
mode = "lockstep"
[can]
backend = "none"
[map]
volume_min = [-6, -5, -1]
volume_max = [16, 5, 5]
[mission]
home = [0, 0, 1.5]
l_max = 14.2
)";

std::string write(const std::string& name, const std::string& text) {
  const std::string path = "/tmp/tape-test-fc-" + std::to_string(getpid()) + "-" + name + ".toml";
  std::ofstream(path) << text;
  return path;
}

// The one error line for `text` with `replace` substituted for `what` in kGood (or appended).
std::string error_for(const std::string& name, const std::string& text) {
  const std::string path = write(name, text);
  FcConfig c;
  std::string err;
  EXPECT_FALSE(load_config(path, &c, &err)) << name;
  std::remove(path.c_str());
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  EXPECT_EQ(err.rfind(path, 0), 0u) << "the line starts with the file: " << err;
  return err.substr(path.size());
}

std::string replaced(const std::string& what, const std::string& with) {
  std::string s = kGood;
  const std::size_t at = s.find(what);
  EXPECT_NE(at, std::string::npos) << what;
  return s.replace(at, what.size(), with);
}

}  // namespace

TEST(FcConfig, TheShippedDefaultLoads) {
  FcConfig c;
  std::string err;
  ASSERT_TRUE(load_config(TAPE_SOURCE_DIR "/firmware_iface/deploy/fc.toml", &c, &err)) << err;
  EXPECT_EQ(c.link_mode, LinkMode::kFree);
  EXPECT_EQ(c.can_backend, CanBackend::kSocketCan);
  EXPECT_EQ(c.esc_count, 4);
}

TEST(FcConfig, GoodFileAndDefaults) {
  const std::string path = write("good", kGood);
  FcConfig c;
  std::string err;
  ASSERT_TRUE(load_config(path, &c, &err)) << err;
  std::remove(path.c_str());
  EXPECT_EQ(c.link_mode, LinkMode::kLockstep);
  EXPECT_EQ(c.can_backend, CanBackend::kNone);
  EXPECT_EQ(c.resolution, 0.25);
  EXPECT_EQ(c.l_max, 14.2);
  EXPECT_EQ(c.volume.hi.x(), 16.0);
  EXPECT_EQ(c.node_id, 10);
  EXPECT_TRUE(c.fifo);
  // Unset, the reserve and the sorties are the planner's own defaults.
  const tape::planner::ExplorerConfig e = explorer_config(c);
  EXPECT_EQ(e.tether_reserve, tape::planner::ExplorerConfig{}.tether_reserve);
  EXPECT_EQ(e.max_sorties, tape::planner::ExplorerConfig{}.max_sorties);
}

TEST(FcConfig, ReserveAndSortiesReachThePlanner) {
  const std::string path = write("reserve", replaced("l_max = 14.2", "l_max = 14.2\ntether_reserve = 0.05\nsorties = 1"));
  FcConfig c;
  std::string err;
  ASSERT_TRUE(load_config(path, &c, &err)) << err;
  std::remove(path.c_str());
  const tape::planner::ExplorerConfig e = explorer_config(c);
  EXPECT_EQ(e.tether_reserve, 0.05);
  EXPECT_EQ(e.max_sorties, 1);
  // set_mission is explorer_config's inverse: the digest comes back the same.
  FcConfig d;
  set_mission(&d, explorer_limits(c).map, e, c.home);
  char why[200];
  EXPECT_TRUE(compare_digest(mission_digest(c), mission_digest(d), why, sizeof why)) << why;
  d.sorties = 2;
  EXPECT_FALSE(compare_digest(mission_digest(c), mission_digest(d), why, sizeof why));
  EXPECT_STREQ(why, "mission.sorties: fc 1, vehicle 2");
  d.sorties = 1;
  d.tether_reserve = 0.04;
  EXPECT_FALSE(compare_digest(mission_digest(c), mission_digest(d), why, sizeof why));
  EXPECT_NE(std::strstr(why, "mission.tether_reserve"), nullptr) << why;
}

TEST(FcConfig, FormatThenLoadIsExact) {
  FcConfig c;
  c.link_address = "unix:/run/tape/link.sock";
  c.can_interface = "vcan0";
  c.volume.lo = tape::planner::Vec3(-8.0, -10.75, -1.25);
  c.volume.hi = tape::planner::Vec3(44.0, 10.75, 18.0);
  c.home = tape::planner::Vec3(0.1, 1.0 / 3.0, 1.75);
  c.l_max = 44.785010039218484;
  c.k[1] = 7.000000000000001;
  c.seed = 123456789012345ull;
  c.esc_count = 2;
  c.esc_nodes[0] = 40;
  c.esc_nodes[1] = 41;
  c.status_period_s = 0;
  c.tether_reserve = 0.1 / 3.0;
  c.sorties = 7;
  ASSERT_EQ(check_config(c), "");
  const std::string path = write("format", format_config(c));
  FcConfig d;
  std::string err;
  ASSERT_TRUE(load_config(path, &d, &err)) << err;
  std::remove(path.c_str());
  char why[200];
  EXPECT_TRUE(compare_digest(mission_digest(c), mission_digest(d), why, sizeof why)) << why;
  EXPECT_EQ(d.esc_count, 2);
  EXPECT_EQ(d.esc_nodes[1], 41);
  EXPECT_EQ(d.can_interface, "vcan0");
  EXPECT_EQ(d.sorties, 7);
  d.l_max = std::nextafter(d.l_max, 100.0);  // one ulp is a different mission
  EXPECT_FALSE(compare_digest(mission_digest(c), mission_digest(d), why, sizeof why));
  EXPECT_NE(std::strstr(why, "mission.l_max"), nullptr) << why;
}

TEST(FcConfig, BadFilesNameTheField) {
  struct Case {
    const char* name;
    std::string text;
    const char* expect;
  };
  const Case cases[] = {
      {"syntax", replaced("l_max = 14.2", "l_max = = 3"), ":12:"},
      {"unknown_table", std::string(kGood) + "[planer]\nx = 1\n", ": planer: unknown table"},
      {"unknown_key", replaced("mode = \"lockstep\"", "mode = \"lockstep\"\nadress = \"x\""), ": link.adress: unknown key"},
      {"mode", replaced("\"lockstep\"", "\"fast\""), ": link.mode: 'fast' is not free or lockstep"},
      {"address", replaced("udp:127.0.0.1:14650", "udp:1.2.3:1"), ": link.address: 'udp:1.2.3:1': '1.2.3' is not a dotted IPv4"},
      {"backend", replaced("\"none\"", "\"can\""), ": can.backend: 'can' is not socketcan or none"},
      {"node_type", replaced("backend = \"none\"", "backend = \"none\"\nnode_id = \"10\""), ": can.node_id: expected an integer, got a string"},
      {"node_range", replaced("backend = \"none\"", "backend = \"none\"\nnode_id = 200"), ": can.node_id: a node ID is 1..127 (got 200)"},
      {"esc_twice", replaced("backend = \"none\"", "backend = \"none\"\nesc_nodes = [30, 30]"), ": can.esc_nodes[1]: node 30 given twice"},
      {"esc_is_spool", replaced("backend = \"none\"", "backend = \"none\"\nesc_nodes = [20]"), ": can.esc_nodes[0]: is can.spool_node"},
      {"esc_many", replaced("backend = \"none\"", "backend = \"none\"\nesc_nodes = [1,2,3,4,5,6,7,8,9]"), ": can.esc_nodes: at most 8"},
      {"iface", replaced("backend = \"none\"", "backend = \"socketcan\"\ninterface = \"averyveryverylongname\""), ": can.interface: an interface name is 1..15"},
      {"vol_missing", replaced("volume_min = [-6, -5, -1]\n", ""), ": map.volume_min: required"},
      {"vol_short", replaced("[-6, -5, -1]", "[-6, -5]"), ": map.volume_min: expected 3 numbers, got 2"},
      {"vol_type", replaced("[-6, -5, -1]", "[-6, \"a\", -1]"), ": map.volume_min[1]: expected a number, got a string"},
      {"vol_order", replaced("[16, 5, 5]", "[16, -6, 5]"), ": map.volume_max: y must exceed map.volume_min's"},
      {"resolution", replaced("[map]", "[map]\nresolution = 5"), ": map.resolution: must be in [0.02, 2] m (got 5)"},
      {"radius", replaced("[map]", "[map]\nrobot_radius = -1"), ": map.robot_radius: must be in [0, 9 voxels]"},
      {"nan", replaced("l_max = 14.2", "l_max = nan"), ": mission.l_max: must be finite"},
      {"l_max", replaced("l_max = 14.2", "l_max = 0"), ": mission.l_max: must be > 0 m"},
      {"l_max_missing", replaced("l_max = 14.2", ""), ": mission.l_max: required"},
      {"home", replaced("[0, 0, 1.5]", "[0, 0, 9]"), ": mission.home: must be inside"},
      {"planner", replaced("[mission]", "[mission]\nplanner = \"fuel\""), ": mission.planner: 'fuel' is not tape, tsp"},
      {"k", replaced("[mission]", "[mission]\nk = [1, 2, 3, -4]"), ": mission.k[3]: must be in [0, 10000]"},
      {"seed", replaced("[mission]", "[mission]\nseed = -1"), ": mission.seed: must be >= 0"},
      {"reserve", replaced("[mission]", "[mission]\ntether_reserve = 0.6"), ": mission.tether_reserve: must be in [0, 0.5] (a share of l_max; got 0.6)"},
      {"reserve_type", replaced("[mission]", "[mission]\ntether_reserve = \"5%\""), ": mission.tether_reserve: expected a number, got a string"},
      {"sorties", replaced("[mission]", "[mission]\nsorties = 0"), ": mission.sorties: must be in 1..100"},
      {"sorties_big", replaced("[mission]", "[mission]\nsorties = 5000000000"), ": mission.sorties: must be in 1..100"},
      {"sorties_type", replaced("[mission]", "[mission]\nsorties = 2.5"), ": mission.sorties: expected an integer, got a number"},
      {"fifo", std::string(kGood) + "[rt]\nfifo = 1\n", ": rt.fifo: expected true or false, got an integer"},
      {"hist", std::string(kGood) + "[log]\nhistograms = \"\"\n", ": log.histograms: must be a file name"},
      {"table_type", "rt = 3\n" + std::string(kGood), ": rt: must be a table"},
  };
  for (const Case& c : cases) {
    const std::string e = error_for(c.name, c.text);
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.name << ": got '" << e << "', want '" << c.expect << "'";
  }
}

TEST(FcConfig, MissingFile) {
  FcConfig c;
  std::string err;
  EXPECT_FALSE(load_config("/nonexistent/fc.toml", &c, &err));
  EXPECT_EQ(err, "/nonexistent/fc.toml: cannot open (No such file or directory)");
}

TEST(FcTasks, TheTableIsWhatTheIssueAsksFor) {
  EXPECT_STREQ(kTasks[kRowGlobal].name, "global");
  EXPECT_EQ(kTasks[kRowGlobal].period, 100 * tape::rt::kMillisecond);  // 10 Hz
  EXPECT_NEAR(1e9 / static_cast<double>(kTasks[kRowLocal].period), 15.0, 1e-6);
  EXPECT_EQ(kTasks[kRowGlobal].thread, kTasks[kRowLocal].thread);
  EXPECT_GT(kTasks[kRowCan].priority, kTasks[kRowGlobal].priority);  // devices first
  EXPECT_GT(kTasks[kRowLink].priority, kTasks[kRowGlobal].priority);
  EXPECT_LT(kTasks[kRowTelemetry].priority, kTasks[kRowGlobal].priority);
}
