#include "tape/fi/octomap_ingest.h"

#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace tape::fi {

using planner::Occupancy;
using planner::VoxelChange;

namespace {

// Occupancy of a node's whole cube: occupied if any known part is occupied, free if every part is
// known and free, unknown otherwise.
Occupancy classify_node(const octomap::OcTree& tree, const octomap::OcTreeNode* n) {
  if (!n) return Occupancy::kUnknown;
  if (!tree.nodeHasChildren(n)) return tree.isNodeOccupied(n) ? Occupancy::kOccupied : Occupancy::kFree;
  bool all_free = true;
  for (unsigned i = 0; i < 8; ++i) {
    if (!tree.nodeChildExists(n, i)) {
      all_free = false;
      continue;
    }
    const Occupancy c = classify_node(tree, tree.getNodeChild(n, i));
    if (c == Occupancy::kOccupied) return Occupancy::kOccupied;
    if (c == Occupancy::kUnknown) all_free = false;
  }
  return all_free ? Occupancy::kFree : Occupancy::kUnknown;
}

bool starts_with(const std::string& s, const char* p) { return s.rfind(p, 0) == 0; }

// OctoMap's readers trust the data: a truncated or crafted body makes them read past the end and
// recurse without bound (a stack overflow). These walk the serialised tree without building it,
// iteratively, and accept it only if it ends where the data ends and nests at most 16 levels.
// Binary (.bt): 2 bytes per inner node, two bits per child (01 occupied leaf, 10 free leaf,
// 11 inner). Full (.ot, OcTree): a 4-byte float value and a child bitmask byte per node.
constexpr int kMaxDepth = 16;

bool check_binary_body(const std::string& d, std::size_t pos, std::size_t* nodes) {
  struct Frame {
    std::uint8_t codes[8];
    int next;
  };
  Frame stack[kMaxDepth + 1];
  int top = -1;
  *nodes = 1;
  auto open = [&](int depth) -> bool {
    if (depth > kMaxDepth || pos + 2 > d.size()) return false;
    const auto a = static_cast<std::uint8_t>(d[pos]), b = static_cast<std::uint8_t>(d[pos + 1]);
    pos += 2;
    Frame& f = stack[depth];
    for (int i = 0; i < 4; ++i) {
      f.codes[i] = static_cast<std::uint8_t>((a >> (2 * i)) & 3);
      f.codes[i + 4] = static_cast<std::uint8_t>((b >> (2 * i)) & 3);
    }
    f.next = 0;
    for (std::uint8_t c : f.codes) *nodes += c != 0;
    top = depth;
    return true;
  };
  if (!open(0)) return false;
  while (top >= 0) {
    Frame& f = stack[top];
    while (f.next < 8 && f.codes[f.next] != 3) ++f.next;
    if (f.next == 8) {
      --top;
      continue;
    }
    ++f.next;
    if (top + 1 >= kMaxDepth || !open(top + 1)) return false;  // an inner node at depth 16
  }
  return pos == d.size();
}

bool check_full_body(const std::string& d, std::size_t pos, std::size_t* nodes) {
  std::uint8_t mask[kMaxDepth + 1];
  int next[kMaxDepth + 1];
  int top = -1;
  *nodes = 0;
  auto open = [&](int depth) -> bool {
    if (depth > kMaxDepth || pos + 5 > d.size()) return false;
    mask[depth] = static_cast<std::uint8_t>(d[pos + 4]);
    pos += 5;
    next[depth] = 0;
    ++*nodes;
    top = depth;
    return !(depth == kMaxDepth && mask[depth] != 0);
  };
  if (!open(0)) return false;
  while (top >= 0) {
    while (next[top] < 8 && !(mask[top] & (1u << next[top]))) ++next[top];
    if (next[top] == 8) {
      --top;
      continue;
    }
    ++next[top];
    if (!open(top + 1)) return false;
  }
  return pos <= d.size();  // an .ot may carry more after the tree
}

}  // namespace

std::unique_ptr<octomap::OcTree> load_octree(const std::string& path, std::string* error) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    *error = path + ": cannot open";
    return nullptr;
  }
  // Check the header ourselves before OctoMap parses the body: a clear line instead of whatever a
  // truncated or foreign file would do inside the library.
  std::string line;
  std::getline(f, line);
  const bool binary = starts_with(line, "# Octomap OcTree binary file");
  const bool general = starts_with(line, "# Octomap OcTree file");
  if (!binary && !general) {
    *error = path + ": line 1: not an OctoMap file (expected '# Octomap OcTree binary file' or '# Octomap OcTree file')";
    return nullptr;
  }
  std::string id;
  std::size_t size = 0;
  double res = 0;
  bool have_size = false, have_res = false, have_data = false;
  for (int ln = 2; std::getline(f, line); ++ln) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "id") {
      ls >> id;
    } else if (key == "size") {
      have_size = static_cast<bool>(ls >> size);
      if (!have_size) {
        *error = path + ": line " + std::to_string(ln) + ": field 'size' is not a number";
        return nullptr;
      }
    } else if (key == "res") {
      have_res = static_cast<bool>(ls >> res) && res > 0 && std::isfinite(res);
      if (!have_res) {
        *error = path + ": line " + std::to_string(ln) + ": field 'res' is not a positive number";
        return nullptr;
      }
    } else if (key == "data") {
      have_data = true;
      break;
    } else {
      *error = path + ": line " + std::to_string(ln) + ": unknown header field '" + key + "'";
      return nullptr;
    }
  }
  if (!have_data || !have_res || (general && id.empty())) {
    *error = path + ": header incomplete (needs " + std::string(general ? "id, " : "") + "res, data)";
    return nullptr;
  }
  if (general && id != "OcTree") {
    *error = path + ": field 'id': tree of type '" + id + "', the planner needs an OcTree";
    return nullptr;
  }
  // The body, checked before OctoMap sees it.
  const std::size_t body = static_cast<std::size_t>(f.tellg());
  f.seekg(0, std::ios::end);
  const auto total = static_cast<std::size_t>(f.tellg());
  std::string data(total, '\0');
  f.seekg(0);
  f.read(data.data(), static_cast<std::streamsize>(total));
  f.close();
  std::size_t counted = 0;
  if (!(binary ? check_binary_body(data, body, &counted) : check_full_body(data, body, &counted))) {
    *error = path + ": the tree data is truncated or malformed (checked before reading)";
    return nullptr;
  }
  if (have_size && counted != size) {
    *error = path + ": field 'size' says " + std::to_string(size) + " nodes, the data holds " +
             std::to_string(counted);
    return nullptr;
  }
  try {
    if (binary) {
      auto tree = std::make_unique<octomap::OcTree>(res);
      if (!tree->readBinary(path)) {
        *error = path + ": the binary tree data could not be read";
        return nullptr;
      }
      return tree;
    }
    std::unique_ptr<octomap::AbstractOcTree> t(octomap::AbstractOcTree::read(path));
    auto* oc = dynamic_cast<octomap::OcTree*>(t.get());
    if (!oc) {
      *error = path + ": the tree data could not be read as an OcTree";
      return nullptr;
    }
    t.release();
    return std::unique_ptr<octomap::OcTree>(oc);
  } catch (const std::exception& e) {
    *error = path + ": the tree data is malformed (" + e.what() + ")";
    return nullptr;
  }
}

int OctomapIngest::level(const octomap::OcTree& tree) const {
  const double ratio = grid_.resolution / tree.getResolution();
  const int k = static_cast<int>(std::lround(std::log2(ratio)));
  if (k < 0 || k > 4 || std::abs(ratio - std::ldexp(1.0, k)) > 1e-6 * ratio) return -1;
  return k;
}

std::string OctomapIngest::check(const octomap::OcTree& tree) const {
  if (level(tree) < 0) {
    std::ostringstream s;
    s << "map resolution " << grid_.resolution << " m is not the tree's " << tree.getResolution()
      << " m times 1, 2, 4, 8 or 16";
    return s.str();
  }
  return {};
}

Occupancy OctomapIngest::classify(const octomap::OcTree& tree, int x, int y, int z) const {
  const int k = level(tree);
  const unsigned depth = tree.getTreeDepth() - static_cast<unsigned>(k);
  const planner::Vec3 c = grid_.center(x, y, z);
  octomap::OcTreeKey key;
  if (!tree.coordToKeyChecked(c.x(), c.y(), c.z(), depth, key)) return Occupancy::kUnknown;
  const octomap::OcTreeNode* n = tree.search(key, depth);
  return classify_node(tree, n);
}

void OctomapIngest::add_tree(const octomap::OcTree& tree) {
  const int k = level(tree);
  if (k < 0) return;
  const double tres = tree.getResolution();
  touched_.clear();
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    ++stats_.leaves;
    // The leaf's cube in planner voxels (a pruned leaf may cover many).
    const double half = 0.5 * it.getSize();
    const planner::Vec3 lo(it.getX() - half, it.getY() - half, it.getZ() - half);
    int x0, y0, z0, x1, y1, z1;
    grid_.voxel_of(lo + planner::Vec3::Constant(0.25 * tres), &x0, &y0, &z0);
    grid_.voxel_of(lo + planner::Vec3::Constant(2 * half - 0.25 * tres), &x1, &y1, &z1);
    x0 = std::max(x0, 0);
    y0 = std::max(y0, 0);
    z0 = std::max(z0, 0);
    x1 = std::min(x1, grid_.nx - 1);
    y1 = std::min(y1, grid_.ny - 1);
    z1 = std::min(z1, grid_.nz - 1);
    if (x0 > x1 || y0 > y1 || z0 > z1) {
      ++stats_.outside;
      continue;
    }
    const bool whole = it.getSize() >= grid_.resolution - 1e-9;
    const Occupancy s = tree.isNodeOccupied(*it) ? Occupancy::kOccupied : Occupancy::kFree;
    for (int z = z0; z <= z1; ++z)
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          if (whole) {
            pending_.push_back({x, y, z, s});
            ++stats_.changes;
          } else {
            touched_.push_back(grid_.index(x, y, z));
          }
        }
  }
  std::sort(touched_.begin(), touched_.end());
  touched_.erase(std::unique(touched_.begin(), touched_.end()), touched_.end());
  for (std::uint32_t i : touched_) {
    int x, y, z;
    grid_.coords(i, &x, &y, &z);
    pending_.push_back({x, y, z, classify(tree, x, y, z)});
    ++stats_.changes;
  }
}

void OctomapIngest::add_changes(octomap::OcTree& tree) {
  if (level(tree) < 0) return;
  touched_.clear();
  for (auto it = tree.changedKeysBegin(); it != tree.changedKeysEnd(); ++it) {
    ++stats_.leaves;
    const octomap::point3d p = tree.keyToCoord(it->first);
    int x, y, z;
    grid_.voxel_of(planner::Vec3(static_cast<double>(p.x()), static_cast<double>(p.y()), static_cast<double>(p.z())), &x, &y, &z);
    if (!grid_.in_bounds(x, y, z)) {
      ++stats_.outside;
      continue;
    }
    touched_.push_back(grid_.index(x, y, z));
  }
  tree.resetChangeDetection();
  std::sort(touched_.begin(), touched_.end());
  touched_.erase(std::unique(touched_.begin(), touched_.end()), touched_.end());
  for (std::uint32_t i : touched_) {
    int x, y, z;
    grid_.coords(i, &x, &y, &z);
    pending_.push_back({x, y, z, classify(tree, x, y, z)});
    ++stats_.changes;
  }
}

std::size_t OctomapIngest::pump(MapChangeQueue& q) {
  while (!pending_.empty() && q.try_push(pending_.front())) {
    pending_.pop_front();
    ++stats_.pumped;
  }
  return pending_.size();
}

void OctomapIngest::apply_all(planner::PlannerMap& map) {
  for (const VoxelChange& c : pending_) map.set(c.x, c.y, c.z, c.state);
  stats_.pumped += pending_.size();
  pending_.clear();
}

}  // namespace tape::fi
