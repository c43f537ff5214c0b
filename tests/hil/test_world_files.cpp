// Worlds from files: the shared OctoMap and ballast-tank meshes, meshes written here in each
// format, and every kind of bad input.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "shared_data.h"
#include "sim/draw.h"
#include "sim/voxelize.h"
#include "sim/world.h"

using namespace tape;
using namespace tape::hil;

namespace {

std::string temp_path(const std::string& name) { return std::string(::testing::TempDir()) + "tape_hil_" + name; }

void write(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

// A closed box room 4 × 3 × 2.5 m: 8 vertices, 12 triangles.
const double kV[8][3] = {{0, 0, 0}, {4, 0, 0}, {4, 3, 0}, {0, 3, 0}, {0, 0, 2.5}, {4, 0, 2.5}, {4, 3, 2.5}, {0, 3, 2.5}};
const int kF[12][3] = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                       {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};

std::string obj_text() {
  std::string s = "# a box room\n";
  char b[96];
  for (const auto& v : kV) {
    std::snprintf(b, sizeof b, "v %g %g %g\n", v[0], v[1], v[2]);
    s += b;
  }
  for (const auto& f : kF) {
    std::snprintf(b, sizeof b, "f %d %d %d\n", f[0] + 1, f[1] + 1, f[2] + 1);
    s += b;
  }
  return s;
}

std::string ply_text(int faces = 12) {
  std::string s = "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n";
  s += "element face " + std::to_string(faces) + "\nproperty list uchar int vertex_indices\nend_header\n";
  char b[96];
  for (const auto& v : kV) {
    std::snprintf(b, sizeof b, "%g %g %g\n", v[0], v[1], v[2]);
    s += b;
  }
  for (int k = 0; k < faces; ++k) {
    std::snprintf(b, sizeof b, "3 %d %d %d\n", kF[k][0], kF[k][1], kF[k][2]);
    s += b;
  }
  return s;
}

std::string stl_ascii_text() {
  std::string s = "solid room\n";
  char b[128];
  for (const auto& f : kF) {
    s += " facet normal 0 0 0\n  outer loop\n";
    for (int k = 0; k < 3; ++k) {
      std::snprintf(b, sizeof b, "   vertex %g %g %g\n", kV[f[k]][0], kV[f[k]][1], kV[f[k]][2]);
      s += b;
    }
    s += "  endloop\n endfacet\n";
  }
  return s + "endsolid room\n";
}

std::string stl_binary_bytes() {
  std::string s(80, '\0');
  std::memcpy(s.data(), "binary box room", 15);
  const std::uint32_t n = 12;
  s.append(reinterpret_cast<const char*>(&n), 4);
  for (const auto& f : kF) {
    float v[12] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) v[3 + 3 * k + a] = static_cast<float>(kV[f[k]][a]);
    s.append(reinterpret_cast<const char*>(v), sizeof v);
    s.append(2, '\0');
  }
  return s;
}

WorldOptions with_home(const Vec3& h, double res) {
  WorldOptions o;
  o.home = h;
  o.resolution = res;
  return o;
}

void expect_error(const std::string& path, const WorldOptions& o, const std::string& needle) {
  std::string err;
  auto w = make_world(path, o, &err);
  EXPECT_FALSE(w) << path;
  EXPECT_NE(err.find(path), std::string::npos) << "the error names the file: " << err;
  EXPECT_NE(err.find(needle), std::string::npos) << "error for " << path << ": " << err;
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
}

}  // namespace

TEST(WorldFiles, OctoMapBuildingFloor) {
  const std::string path = tape::test::shared_path("worlds/geb079.bt");
  std::string err;
  // The corridor (2.4 m wide) narrows at x = 3.5 below what a 0.5 m robot passes: a 0.3 m one.
  WorldOptions o = with_home(Vec3(-5.44, -0.64, 1.2), 0.16);
  o.robot_radius = 0.3;
  auto w = make_world(path, o, &err);
  ASSERT_TRUE(w) << err;
  EXPECT_DOUBLE_EQ(w->grid().resolution, 0.16);
  EXPECT_FALSE(w->solid_at(w->home()));
  EXPECT_GT(w->free_voxels(), 10'000u);
  EXPECT_GT(w->xi_voxels(), 10'000u);
  EXPECT_FALSE(w->entrance().enabled);
  // V: inside the tree's box (-8 … 31 × -7.5 … 7.4 × -0.3 … 2.8) plus the walls.
  EXPECT_GE(w->volume().lo.x(), -8.5);
  EXPECT_LE(w->volume().hi.x(), 31.5);
  EXPECT_GT(w->l_max(), 25.0) << "along the corridor from home";
  EXPECT_LT(w->l_max(), 80.0);
  std::printf("geb079.bt at 0.16 m: %zu free, %zu Xi, L_MAX %.1f m, %zu observable, built in %.3f s\n", w->free_voxels(),
              w->xi_voxels(), w->l_max(), w->observable().size(), w->timings().total);
  // (The tree's own resolution, 0.08 m, is checked in test_hil_world_large: 4 M voxels.)
  expect_error(path, with_home(Vec3(-5.44, -0.64, 1.2), 0.25), "field 'resolution': 0.25 m is not the tree's 0.08 m");
}

TEST(WorldFiles, BallastTanks) {
  if (!mesh_worlds_available()) GTEST_SKIP() << "built without the desk tools (assimp)";
  struct Case {
    const char* file;
    Vec3 home;
  } cases[] = {{"worlds/ballast_tank_parametric.stl", Vec3(9.75, 0, 2.5)},
               {"worlds/bwt_4x3.stl", Vec3(6, -3.4, 4.5)},
               {"worlds/bwt_4x3_bottom_mh.stl", Vec3(6, -3.9, 3.5)}};
  for (const Case& c : cases) {
    const std::string path = tape::test::shared_path(c.file);
    std::string err;
    auto w = make_world(path, with_home(c.home, 0.1), &err);
    ASSERT_TRUE(w) << err;
    EXPECT_TRUE(w->in_xi_at(w->home())) << c.file << ": home should be in a bay's open space";
    // No note that home was moved to Ξ; the one note says how little a drone of 0.5 m radius
    // reaches: its bay, through holes narrower than itself to no other.
    ASSERT_EQ(w->notes().size(), 1u) << c.file;
    EXPECT_NE(w->notes()[0].find("reaches only"), std::string::npos) << w->notes()[0];
    EXPECT_GT(w->xi_voxels(), 5'000u) << c.file;
    EXPECT_GT(w->l_max(), 1.5) << c.file;
    EXPECT_TRUE(std::isfinite(w->l_max()));
    // The grid is the mesh's box plus the 1 m margin.
    EXPECT_LT(w->grid().bounds().size().x(), 23.0) << c.file;
    std::printf("%s at 0.1 m: grid %.2f M voxels, free %.1f m3, Xi %.1f m3, L_MAX %.2f m, built in %.3f s\n", c.file,
                static_cast<double>(w->grid().voxel_count()) / 1e6, static_cast<double>(w->free_voxels()) * 1e-3,
                static_cast<double>(w->xi_voxels()) * 1e-3, w->l_max(), w->timings().total);
    if (&c == &cases[0]) {
      // The parametric tank is closed: its free space is its inside, less than its 16 × 3 × 5 m box.
      EXPECT_LT(static_cast<double>(w->free_voxels()) * 1e-3, 16.0 * 3.0 * 5.0);
    }
  }
}

TEST(WorldFiles, EveryMeshFormatGivesTheSameRoom) {
  if (!mesh_worlds_available()) GTEST_SKIP() << "built without the desk tools (assimp)";
  const std::string obj = temp_path("room.obj"), ply = temp_path("room.ply"), stla = temp_path("room_ascii.stl"),
                    stlb = temp_path("room_binary.stl");
  write(obj, obj_text());
  write(ply, ply_text());
  write(stla, stl_ascii_text());
  write(stlb, stl_binary_bytes());
  std::size_t free = 0;
  for (const std::string& p : {obj, ply, stla, stlb}) {
    std::string err;
    auto w = make_world(p, with_home(Vec3(2, 1.5, 1.25), 0.25), &err);
    ASSERT_TRUE(w) << err;
    const double m3 = static_cast<double>(w->free_voxels()) * 0.25 * 0.25 * 0.25;
    EXPECT_GT(m3, 3.5 * 2.5 * 2.0 - 1e-9) << p << ": the inside, less a voxel of shell on each side";
    EXPECT_LT(m3, 4.0 * 3.0 * 2.5) << p << ": closed: not the margin outside";
    if (free == 0) free = w->free_voxels();
    EXPECT_EQ(w->free_voxels(), free) << p;
    EXPECT_TRUE(w->volume().contains(Vec3(0.3, 0.3, 0.3)));
    EXPECT_FALSE(w->volume().contains(Vec3(-0.6, 0, 0)));
  }
  // An open mesh (one face of the room): the flood fills the box plus the margin.
  const std::string open = temp_path("open.ply");
  write(open, ply_text(2));
  std::string err;
  WorldOptions wide = with_home(Vec3(2, 1.5, 1.0), 0.25);
  wide.margin = 2.0;
  auto w = make_world(open, wide, &err);
  ASSERT_TRUE(w) << err;
  const auto& g = w->grid();
  const std::size_t inner = static_cast<std::size_t>(g.nx - 2) * (g.ny - 2) * (g.nz - 2);
  EXPECT_GT(w->free_voxels(), inner * 8 / 10);
}

TEST(WorldFiles, VoxelizationIsConservative) {
  // A triangle touching a voxel only at one corner region is still marked.
  planner::GridGeometry g;
  g.resolution = 1.0;
  g.nx = g.ny = g.nz = 4;
  std::vector<std::uint8_t> cells(g.voxel_count(), 0);
  const std::vector<Vec3> tri = {Vec3(0.9, 0.9, 0.5), Vec3(3.5, 0.95, 0.5), Vec3(0.95, 3.5, 0.5)};
  voxelize_triangles(g, tri, cells.data(), 1);
  EXPECT_EQ(cells[g.index(0, 0, 0)], 1);
  EXPECT_EQ(cells[g.index(1, 1, 0)], 1);
  EXPECT_EQ(cells[g.index(2, 2, 0)], 1);  // its corner (2, 2) is inside: x + y < 4.45
  EXPECT_EQ(cells[g.index(3, 3, 0)], 0);  // beyond the hypotenuse x + y = 4.45
  EXPECT_EQ(cells[g.index(0, 0, 1)], 0);
  EXPECT_TRUE(triangle_box_overlap(Vec3(0.5, 0.5, 0.5), Vec3::Constant(0.5), Vec3(1, 1, 1), Vec3(2, 1, 1), Vec3(1, 2, 1)));
  EXPECT_FALSE(triangle_box_overlap(Vec3(0.5, 0.5, 0.5), Vec3::Constant(0.5), Vec3(1.01, 1, 1), Vec3(2, 1, 1), Vec3(1.01, 2, 1)));
  // A tilted plane crossing the box's interior but no vertex inside.
  EXPECT_TRUE(triangle_box_overlap(Vec3(0, 0, 0), Vec3::Constant(0.5), Vec3(-5, -5, 0.1), Vec3(5, -5, 0.1), Vec3(0, 5, -0.1)));
}

TEST(WorldFiles, BadFilesGiveOneLineErrorsNamingTheFile) {
  WorldOptions o = with_home(Vec3(2, 1.5, 1.25), 0.25);
  expect_error(temp_path("missing.stl"), o, "cannot open");
  expect_error(temp_path("missing.bt"), o, "cannot open");
  const std::string empty = temp_path("empty.stl");
  write(empty, "");
  expect_error(empty, o, "empty");
  const std::string text = temp_path("garbage.bt");
  write(text, "hello, not a tree\n");
  expect_error(text, o, "not an OctoMap file");
  const std::string other = temp_path("room.xyz");
  write(other, "1 2 3\n");
  expect_error(other, o, "unsupported world file");
  expect_error("some/dir/world", o, "unsupported world file");
  if (!mesh_worlds_available()) {
    const std::string obj = temp_path("room_nodesk.obj");
    write(obj, obj_text());
    expect_error(obj, o, "desk tools");
    return;
  }
  const std::string garbage = temp_path("garbage.stl");
  write(garbage, std::string("\x01\x02\x03 not a mesh at all", 22));
  expect_error(garbage, o, "cannot read the mesh");
  const std::string no_faces = temp_path("no_faces.obj");
  write(no_faces, "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  {
    std::string err;
    EXPECT_FALSE(make_world(no_faces, o, &err));
    EXPECT_NE(err.find(no_faces), std::string::npos) << err;
    EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  }
  const std::string point = temp_path("point.obj");
  write(point, "v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n");
  {
    std::string err;
    EXPECT_FALSE(make_world(point, o, &err));
    EXPECT_NE(err.find(point), std::string::npos) << err;
  }
  const std::string obj = temp_path("room_bad.obj");
  write(obj, obj_text());
  expect_error(obj, with_home(Vec3(0, 0, 0), 0.25), "not in free space");      // on the shell
  expect_error(obj, with_home(Vec3(50, 0, 0), 0.25), "outside the world's grid");
  WorldOptions fine = with_home(Vec3(2, 1.5, 1.25), 0.001);
  expect_error(obj, fine, "max_voxels");
  WorldOptions no_home;
  expect_error(obj, no_home, "needs a home");
  WorldOptions bad_margin = o;
  bad_margin.margin = -1;
  expect_error(obj, bad_margin, "margin");
}
