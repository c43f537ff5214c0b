// Pictures: files are written whole (PNG and SVG), failures leave nothing; box statistics.
#include <gtest/gtest.h>

#include <dirent.h>
#include <sys/stat.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "sim/draw.h"
#include "sim/true_tether.h"
#include "sim/world.h"
#include "sim_fixture.h"

using namespace tape;
using namespace tape::hil;

namespace {

std::string temp_dir(const std::string& name) {
  const std::string d = std::string(::testing::TempDir()) + "tape_draw_" + name;
  mkdir(d.c_str(), 0755);
  return d;
}

std::vector<std::string> files_in(const std::string& dir) {
  std::vector<std::string> out;
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d))
      if (e->d_name[0] != '.') out.emplace_back(e->d_name);
    closedir(d);
  }
  return out;
}

std::string head(const std::string& path, std::size_t n) {
  std::ifstream f(path, std::ios::binary);
  std::string s(n, '\0');
  f.read(s.data(), static_cast<std::streamsize>(n));
  s.resize(static_cast<std::size_t>(f.gcount()));
  return s;
}

long file_size(const std::string& path) {
  struct stat st{};
  return stat(path.c_str(), &st) == 0 ? static_cast<long>(st.st_size) : -1;
}

void clear(const std::string& dir) {
  for (const std::string& f : files_in(dir)) std::remove((dir + "/" + f).c_str());
}

}  // namespace

TEST(Draw, BoxStats) {
  const BoxStats s = box_stats({1, 2, 3, 4, 5, 6, 7, 8, 100});
  EXPECT_DOUBLE_EQ(s.median, 5);
  EXPECT_DOUBLE_EQ(s.q1, 3);
  EXPECT_DOUBLE_EQ(s.q3, 7);
  EXPECT_DOUBLE_EQ(s.lo_whisker, 1);
  EXPECT_DOUBLE_EQ(s.hi_whisker, 8);
  ASSERT_EQ(s.outliers.size(), 1u);
  EXPECT_DOUBLE_EQ(s.outliers[0], 100);
  EXPECT_NEAR(s.mean, 136.0 / 9.0, 1e-12);
  EXPECT_EQ(box_stats({}).n, 0u);
  const BoxStats one = box_stats({2.5});
  EXPECT_DOUBLE_EQ(one.median, 2.5);
  EXPECT_DOUBLE_EQ(one.hi_whisker, 2.5);
}

TEST(Draw, ProjectionCountsColumns) {
  Projection p;
  p.reset({Vec3(0, 0, 0), Vec3(2, 2, 2)}, 1.0);
  EXPECT_EQ(p.nx, 2);
  p.add(Vec3(0.5, 0.5, 0.5), true);
  p.add(Vec3(0.5, 0.5, 1.5), true);
  p.add(Vec3(1.5, 0.5, 0.5), false);
  p.add(Vec3(5, 5, 5), true);  // outside: ignored
  EXPECT_EQ(p.top_occupied[0], 2u);
  EXPECT_EQ(p.top_free[1], 1u);
  EXPECT_EQ(p.side_occupied[0], 1u);
  EXPECT_EQ(p.side_occupied[2], 1u);
}

TEST(Draw, MissionPictureFiles) {
  if (!drawing_available()) GTEST_SKIP() << "built without cairo";
  auto w = tape::test::box_world(Vec3(20, 20, 6), 0.25, Vec3(4, 10, 3), {{Vec3(8, 8, -1), Vec3(12, 12, 7)}});
  ASSERT_TRUE(w);
  TrueTether t(w->truth(), w->home());
  std::vector<Vec3> traj = {w->home(), Vec3(4, 4, 3), Vec3(14, 4, 3), Vec3(14, 6, 3)};
  for (std::size_t k = 1; k < traj.size(); ++k)
    for (int i = 1; i <= 40; ++i) t.step(traj[k - 1] + (traj[k] - traj[k - 1]) * (i / 40.0));
  MissionPicture pic;
  pic.title = "test mission";
  add_world_layers(pic, *w);
  pic.trajectory = traj;
  pic.tether = t.polyline();
  pic.contacts = t.contacts();
  pic.frontiers = {Vec3(18, 18, 3), Vec3(18.2, 18, 3), Vec3(18, 18.2, 3)};
  pic.viewpoints = {Vec3(17, 17, 3), Vec3(2, 17, 3)};
  pic.tour = {Vec3(14, 6, 3), Vec3(17, 17, 3), Vec3(2, 17, 3), w->home()};
  pic.goal = Vec3(17, 17, 3);
  pic.drone = Vec3(14, 6, 3);
  pic.paths.push_back({"T_G", {0.1, 0.3, 0.9}, {Vec3(14, 6, 3), Vec3(16, 12, 3), Vec3(17, 17, 3)}, true});
  pic.notes = {"L 10.8 m", "contacts 1"};
  const std::string dir = temp_dir("mission");
  clear(dir);
  std::string err;
  ASSERT_TRUE(draw_mission(pic, dir + "/m.png", dir + "/m.svg", &err)) << err;
  EXPECT_EQ(head(dir + "/m.png", 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_GT(file_size(dir + "/m.png"), 10'000);
  EXPECT_NE(head(dir + "/m.svg", 400).find("<svg"), std::string::npos);
  EXPECT_EQ(files_in(dir).size(), 2u) << "no temporary files left";
  // Only one format.
  ASSERT_TRUE(draw_mission(pic, "", dir + "/only.svg", &err)) << err;
  EXPECT_GT(file_size(dir + "/only.svg"), 1000);
  // An empty picture still draws (bounds from its contents).
  MissionPicture bare;
  bare.home = Vec3(0, 0, 0);
  bare.trajectory = {Vec3(0, 0, 0), Vec3(3, 1, 1)};
  EXPECT_TRUE(draw_mission(bare, dir + "/bare.png", "", &err)) << err;
}

TEST(Draw, FailuresLeaveNothing) {
  if (!drawing_available()) GTEST_SKIP() << "built without cairo";
  MissionPicture pic;
  pic.trajectory = {Vec3(0, 0, 0), Vec3(3, 1, 1)};
  std::string err;
  EXPECT_FALSE(draw_mission(pic, "/nonexistent-dir/x.png", "", &err));
  EXPECT_NE(err.find("/nonexistent-dir/x.png"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos);
  EXPECT_FALSE(draw_mission(pic, "", "", &err));
  // PNG fine, SVG unwritable: the PNG written by the same call is removed.
  const std::string dir = temp_dir("fail");
  clear(dir);
  EXPECT_FALSE(draw_mission(pic, dir + "/a.png", "/nonexistent-dir/a.svg", &err));
  EXPECT_NE(err.find("a.svg"), std::string::npos) << err;
  EXPECT_TRUE(files_in(dir).empty()) << "nothing in the folder after a failure";
  BoxPlotChart empty;
  EXPECT_FALSE(draw_box_plots(empty, dir + "/b.png", "", &err));
  EXPECT_TRUE(files_in(dir).empty());
}

TEST(Draw, StudyPlots) {
  if (!drawing_available()) GTEST_SKIP() << "built without cairo";
  BoxPlotChart c;
  c.title = "maximum tether length";
  c.y_label = "L max (m)";
  const char* planners[] = {"biggest", "nearest", "nearest*", "TSP", "TAPE"};
  const char* worlds[] = {"stope-incline", "stope-narrow", "stope-large", "hall-cluttered"};
  for (int wi = 0; wi < 4; ++wi) {
    for (int p = 0; p < 5; ++p)
      for (int s = 0; s < 8; ++s)
        c.rows.push_back({worlds[wi], planners[p], 30.0 + 10 * wi + 3 * p + ((s * 37 + p * 11) % 9) - (s == 7 ? -25 : 0)});
    c.references.emplace_back(worlds[wi], 45.0 + 10 * wi);
  }
  c.columns = 2;
  const std::string dir = temp_dir("study");
  clear(dir);
  std::string err;
  ASSERT_TRUE(draw_box_plots(c, dir + "/box.png", dir + "/box.svg", &err)) << err;
  EXPECT_GT(file_size(dir + "/box.png"), 10'000);
  SweepChart sw;
  sw.title = "covered distance vs k1";
  sw.x_label = "k1";
  sw.y_label = "distance (m)";
  for (const char* k : {"0.1", "1", "10", "100"})
    for (int s = 0; s < 5; ++s) {
      sw.rows.push_back({k, "T_G", 100.0 + 5 * s + std::stod(k) * 0.1});
      sw.rows.push_back({k, "T_HG", 110.0 - 3 * s});
    }
  ASSERT_TRUE(draw_sweep(sw, dir + "/sweep.png", dir + "/sweep.svg", &err)) << err;
  sw.style = SweepChart::Style::kLines;
  ASSERT_TRUE(draw_sweep(sw, dir + "/lines.png", "", &err)) << err;
  EXPECT_EQ(files_in(dir).size(), 5u);
}
