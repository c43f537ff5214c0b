// Worlds from files: OctoMap trees (.bt/.ot: occupied and unknown space are solid, known free space
// is free) and triangle meshes (STL binary/ASCII, OBJ, PLY through assimp: the surface is
// voxelized conservatively and the free space is the region connected to home; a closed tank is
// its inside, an open mesh floods its box plus the margin).
#include <octomap/OcTree.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>

#include "sim/voxelize.h"
#include "sim/world.h"
#include "tape/fi/octomap_ingest.h"

#if defined(TAPE_HAVE_DESK_TOOLS)
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#endif

namespace tape::hil {

namespace {

constexpr double kMeshResolution = 0.25;  // m, a mesh world's voxel when none is asked for

std::string lower_ext(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return {};
  std::string e = path.substr(dot);
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

bool need_home(const std::string& path, const WorldOptions& o, std::string* error) {
  if (o.home) return true;
  *error = path + ": a world from a file needs a home inside its free space (--home X,Y,Z)";
  return false;
}

Entrance entrance_of(const WorldOptions& o) {
  Entrance e = o.entrance ? *o.entrance : Entrance{};
  if (e.enabled) e.forward.normalize();
  return e;
}

}  // namespace

bool mesh_worlds_available() {
#if defined(TAPE_HAVE_DESK_TOOLS)
  return true;
#else
  return false;
#endif
}

double default_resolution(const std::string& name_or_path) {
  const std::string ext = lower_ext(name_or_path);
  if (ext == ".bt" || ext == ".ot") return 0;
  if (ext == ".stl" || ext == ".obj" || ext == ".ply") return kMeshResolution;
  return builtin_world_resolution(name_or_path);
}

std::unique_ptr<World> make_world(const std::string& name_or_path, const WorldOptions& o, std::string* error) {
  const std::string ext = lower_ext(name_or_path);
  if (ext == ".bt" || ext == ".ot") return load_octomap_world(name_or_path, o, error);
  if (ext == ".stl" || ext == ".obj" || ext == ".ply") return load_mesh_world(name_or_path, o, error);
  if (!ext.empty() || name_or_path.find('/') != std::string::npos) {
    *error = name_or_path + ": unsupported world file (expected .bt, .ot, .stl, .obj or .ply)";
    return nullptr;
  }
  return make_builtin_world(name_or_path, o, error);
}

std::unique_ptr<World> load_octomap_world(const std::string& path, const WorldOptions& o, std::string* error) {
  std::unique_ptr<octomap::OcTree> tree = fi::load_octree(path, error);
  if (!tree) return nullptr;
  if (!need_home(path, o, error)) return nullptr;
  const double tres = tree->getResolution();
  WorldOptions opt = o;
  if (!(opt.resolution > 0)) opt.resolution = tres;
  const double ratio = opt.resolution / tres;
  const int k = static_cast<int>(std::lround(std::log2(ratio)));
  if (!std::isfinite(ratio) || k < 0 || k > 6 || std::abs(ratio - std::ldexp(1.0, k)) > 1e-6 * ratio) {
    char b[256];
    std::snprintf(b, sizeof b, ": field 'resolution': %.4g m is not the tree's %.4g m times 1, 2, 4, … 64 (or 0: the tree's own)",
                  opt.resolution, tres);
    *error = path + b;
    return nullptr;
  }
  if (tree->getNumLeafNodes() == 0) {
    *error = path + ": the tree holds no voxels";
    return nullptr;
  }
  double x0, y0, z0, x1, y1, z1;
  tree->getMetricMin(x0, y0, z0);
  tree->getMetricMax(x1, y1, z1);
  // Two voxels beyond the tree: unknown, hence solid (the grid's closed outer layer).
  const Vec3 pad = Vec3::Constant(2 * opt.resolution);
  WorldBuilder b(path, {Vec3(x0, y0, z0) - pad, Vec3(x1, y1, z1) + pad}, opt);
  if (!b.ok()) {
    *error = b.error();
    return nullptr;
  }
  const planner::GridGeometry& g = b.grid();
  // A world voxel is free iff the tree knows all of it as free: count the free tree voxels that
  // fall in each; any occupied part makes it solid.
  const auto full = static_cast<std::uint32_t>(1u << (3 * k));
  constexpr std::uint32_t kOcc = UINT32_MAX;
  BigBuffer<std::uint32_t> count(g.voxel_count(), 0);
  for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it) {
    const double s = it.getSize();
    const bool occ = tree->isNodeOccupied(*it);
    const Vec3 c(it.getX(), it.getY(), it.getZ());
    if (s >= opt.resolution * (1 - 1e-9)) {
      int lo[3], hi[3];
      g.voxel_of(c - Vec3::Constant(0.5 * s - 0.25 * opt.resolution), &lo[0], &lo[1], &lo[2]);
      g.voxel_of(c + Vec3::Constant(0.5 * s - 0.25 * opt.resolution), &hi[0], &hi[1], &hi[2]);
      for (int z = std::max(lo[2], 0); z <= std::min(hi[2], g.nz - 1); ++z)
        for (int y = std::max(lo[1], 0); y <= std::min(hi[1], g.ny - 1); ++y)
          for (int x = std::max(lo[0], 0); x <= std::min(hi[0], g.nx - 1); ++x) {
            std::uint32_t& n = count[g.index(x, y, z)];
            n = occ ? kOcc : (n == kOcc ? kOcc : full);
          }
    } else {
      int x, y, z;
      g.voxel_of(c, &x, &y, &z);
      if (!g.in_bounds(x, y, z)) continue;
      std::uint32_t& n = count[g.index(x, y, z)];
      if (occ) {
        n = kOcc;
      } else if (n != kOcc) {
        n += static_cast<std::uint32_t>(std::llround(std::pow(s / tres, 3)));
      }
    }
  }
  auto& cells = b.cells();
  for (std::size_t i = 0; i < count.size(); ++i) cells[i] = count[i] == full ? 0 : World::kSolid;
  count.reset();
  tree.reset();
  return b.build(*o.home, std::nullopt, entrance_of(o), -std::numeric_limits<double>::infinity(), error);
}

std::unique_ptr<World> load_mesh_world(const std::string& path, const WorldOptions& o, std::string* error) {
  {
    std::ifstream f(path, std::ios::binary);
    if (!f) {
      *error = path + ": cannot open";
      return nullptr;
    }
    f.seekg(0, std::ios::end);
    if (f.tellg() <= 0) {
      *error = path + ": the file is empty";
      return nullptr;
    }
  }
#if defined(TAPE_HAVE_DESK_TOOLS)
  Assimp::Importer imp;
  imp.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene = imp.ReadFile(path, aiProcess_Triangulate | aiProcess_SortByPType);
  if (!scene || !scene->mRootNode) {
    std::string why = imp.GetErrorString();
    while (!why.empty() && (why.back() == '\n' || why.back() == '.')) why.pop_back();
    for (char& c : why)
      if (c == '\n') c = ' ';
    *error = path + ": cannot read the mesh (" + (why.empty() ? std::string("unknown error") : why) + ")";
    return nullptr;
  }
  std::vector<Vec3> tris;
  // Walk the node tree with its transforms.
  struct Item {
    const aiNode* node;
    aiMatrix4x4 m;
  };
  std::vector<Item> stack{{scene->mRootNode, scene->mRootNode->mTransformation}};
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    for (unsigned k = 0; k < it.node->mNumMeshes; ++k) {
      const aiMesh* mesh = scene->mMeshes[it.node->mMeshes[k]];
      for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
        const aiFace& face = mesh->mFaces[f];
        if (face.mNumIndices != 3) continue;
        for (unsigned v = 0; v < 3; ++v) {
          const aiVector3D p = it.m * mesh->mVertices[face.mIndices[v]];
          tris.emplace_back(p.x, p.y, p.z);
        }
      }
    }
    for (unsigned c = 0; c < it.node->mNumChildren; ++c)
      stack.push_back({it.node->mChildren[c], it.m * it.node->mChildren[c]->mTransformation});
  }
  if (tris.empty()) {
    *error = path + ": the mesh holds no triangles";
    return nullptr;
  }
  Vec3 lo = tris[0], hi = tris[0];
  for (const Vec3& p : tris) {
    if (!p.allFinite()) {
      *error = path + ": the mesh has a vertex that is not a finite number";
      return nullptr;
    }
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  if ((hi - lo).maxCoeff() <= 0) {
    *error = path + ": the mesh is degenerate (all its vertices coincide)";
    return nullptr;
  }
  if (!need_home(path, o, error)) return nullptr;
  if (!(o.margin >= 0) || !std::isfinite(o.margin)) {
    *error = path + ": field 'margin' must be >= 0 metres";
    return nullptr;
  }
  WorldOptions own = o;
  if (own.resolution == 0) own.resolution = kMeshResolution;
  const double res = own.resolution;
  const Vec3 pad = Vec3::Constant(std::max(o.margin, 2.0 * (res > 0 ? res : 0)));
  WorldBuilder b(path, {lo - pad, hi + pad}, own);
  if (!b.ok()) {
    *error = b.error();
    return nullptr;
  }
  auto& cells = b.cells();
  std::fill(cells.begin(), cells.end(), 0);
  voxelize_triangles(b.grid(), tris, cells.data(), World::kSolid);
  tris.clear();
  tris.shrink_to_fit();
  return b.build(*o.home, std::nullopt, entrance_of(o), -std::numeric_limits<double>::infinity(), error);
#else
  (void)o;
  *error = path + ": meshes need the desk tools (this build has no assimp)";
  return nullptr;
#endif
}

}  // namespace tape::hil
