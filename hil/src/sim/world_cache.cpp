// World::write / World::read and make_world_cached(): a built world as bytes, for `tape study`,
// whose seven planners fly the same world and seed (the world's build is 0.05-0.25 s a mission,
// `tape world info W --no-flight`; reading it back is a few milliseconds).
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <istream>
#include <new>
#include <ostream>
#include <type_traits>

#include "sim/world.h"

namespace tape::hil {

namespace {

constexpr char kMagic[8] = {'T', 'A', 'P', 'E', 'W', 'R', 'L', 'D'};
constexpr std::uint32_t kFormat = 2;  // raise when the layout changes (a field added to World)

class Out {
 public:
  explicit Out(std::ostream& o) : o_(o) {}
  template <typename T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    o_.write(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void vec3(const Vec3& v) {
    for (int k = 0; k < 3; ++k) pod(v[k]);
  }
  void raw(const void* p, std::size_t n) { o_.write(static_cast<const char*>(p), static_cast<std::streamsize>(n)); }
  void bytes(const void* p, std::size_t n) {
    pod(static_cast<std::uint64_t>(n));
    raw(p, n);
  }
  void str(const std::string& s) { bytes(s.data(), s.size()); }

 private:
  std::ostream& o_;
};

class In {
 public:
  explicit In(std::istream& i) : i_(i) {}
  bool ok() const { return ok_ && static_cast<bool>(i_); }
  template <typename T>
  T pod() {
    static_assert(std::is_trivially_copyable_v<T>);
    T v{};
    if (ok_ && !i_.read(reinterpret_cast<char*>(&v), sizeof v)) ok_ = false;
    return v;
  }
  Vec3 vec3() {
    Vec3 v;
    for (int k = 0; k < 3; ++k) v[k] = pod<double>();
    return v;
  }
  // A length, refused above `max` (bytes this build did not write: no allocation of garbage).
  std::size_t count(std::size_t max) {
    const auto n = pod<std::uint64_t>();
    if (n > max) ok_ = false;
    return ok_ ? static_cast<std::size_t>(n) : 0;
  }
  void raw(void* p, std::size_t n) {
    if (ok_ && n > 0 && !i_.read(static_cast<char*>(p), static_cast<std::streamsize>(n))) ok_ = false;
  }
  std::string str() {
    std::string s(count(1 << 20), '\0');
    raw(s.data(), s.size());
    return s;
  }

 private:
  std::istream& i_;
  bool ok_ = true;
};

// FNV-1a over every WorldOptions field: the part of the file name that tells options apart.
std::uint64_t options_key(const std::string& name, const WorldOptions& o) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  auto eat = [&h](const void* p, std::size_t n) {
    for (std::size_t k = 0; k < n; ++k) {
      h ^= static_cast<const unsigned char*>(p)[k];
      h *= 0x100000001b3ull;
    }
  };
  auto num = [&eat](double v) { eat(&v, sizeof v); };
  auto vec = [&num](const Vec3& v) {
    for (int k = 0; k < 3; ++k) num(v[k]);
  };
  eat(name.data(), name.size());
  eat(&kFormat, sizeof kFormat);
  num(o.resolution);
  eat(&o.seed, sizeof o.seed);
  const unsigned char has_home = o.home.has_value(), has_entrance = o.entrance.has_value();
  eat(&has_home, 1);
  if (o.home) vec(*o.home);
  eat(&has_entrance, 1);
  if (o.entrance) {
    const unsigned char on = o.entrance->enabled;
    eat(&on, 1);
    vec(o.entrance->center);
    vec(o.entrance->forward);
  }
  num(o.robot_radius);
  num(o.sensor_range);
  num(o.margin);
  const std::uint64_t mv = o.max_voxels;
  eat(&mv, sizeof mv);
  return h;
}

}  // namespace

bool World::write(std::ostream& out) const {
  Out w(out);
  out.write(kMagic, sizeof kMagic);
  w.pod(kFormat);
  w.str(name_);
  w.pod(seed_);
  w.vec3(grid_.origin);
  w.pod(grid_.resolution);
  w.pod(grid_.nx);
  w.pod(grid_.ny);
  w.pod(grid_.nz);
  w.bytes(cells_.data(), cells_.size());
  w.vec3(home_);
  w.vec3(home_xi_);
  w.vec3(volume_.lo);
  w.vec3(volume_.hi);
  w.pod(static_cast<std::uint8_t>(entrance_.enabled));
  w.vec3(entrance_.center);
  w.vec3(entrance_.forward);
  w.pod(robot_radius_);
  w.pod(sensor_range_);
  w.pod(ball_r_);
  w.pod(l_max_.l_max);
  w.pod(l_max_.grid_max);
  w.pod(l_max_.cell);
  w.pod(static_cast<std::uint64_t>(l_max_.cells));
  w.pod(l_max_.candidates);
  w.vec3(l_max_.farthest);
  w.pod(static_cast<std::uint64_t>(l_max_.path.size()));
  for (const Vec3& p : l_max_.path) w.vec3(p);
  w.pod(static_cast<std::uint64_t>(free_voxels_));
  w.pod(static_cast<std::uint64_t>(xi_voxels_));
  w.pod(static_cast<std::uint64_t>(residual_voxels_));
  w.pod(static_cast<std::uint64_t>(observable_.size()));
  w.raw(observable_.data(), observable_.size() * sizeof(std::uint32_t));
  w.pod(timings_);
  w.pod(static_cast<std::uint64_t>(notes_.size()));
  for (const std::string& n : notes_) w.str(n);
  w.pod(static_cast<std::uint64_t>(landmarks_.size()));
  for (const auto& [what, p] : landmarks_) {
    w.str(what);
    w.vec3(p);
  }
  w.pod(hash());                     // a file with a flipped bit is not taken
  out.write(kMagic, sizeof kMagic);  // the end: a file cut short is not taken
  return static_cast<bool>(out);
}

std::unique_ptr<World> World::read(std::istream& in, std::string* error) {
  try {
    return read_checked(in, error);
  } catch (const std::bad_alloc&) {  // sizes this build would not have written
    *error = "the world is damaged (a size too large)";
    return nullptr;
  }
}

std::unique_ptr<World> World::read_checked(std::istream& in, std::string* error) {
  char magic[sizeof kMagic];
  In r(in);
  r.raw(magic, sizeof magic);
  if (!r.ok() || std::memcmp(magic, kMagic, sizeof kMagic) != 0 || r.pod<std::uint32_t>() != kFormat) {
    *error = "not a world written by this build of tape";
    return nullptr;
  }
  auto damaged = [error] {
    *error = "the world is damaged or cut short";
    return nullptr;
  };
  std::unique_ptr<World> w(new World());
  w->name_ = r.str();
  w->seed_ = r.pod<std::uint64_t>();
  w->grid_.origin = r.vec3();
  w->grid_.resolution = r.pod<double>();
  w->grid_.nx = r.pod<int>();
  w->grid_.ny = r.pod<int>();
  w->grid_.nz = r.pod<int>();
  // Each edge and the whole as a world's build allows (WorldOptions::max_voxels), so that the
  // product cannot wrap and every index fits the grid's 32 bits.
  const int kMaxEdge = 1 << 16;
  const planner::GridGeometry& g = w->grid_;
  if (!r.ok() || g.nx <= 0 || g.ny <= 0 || g.nz <= 0 || g.nx > kMaxEdge || g.ny > kMaxEdge || g.nz > kMaxEdge)
    return damaged();
  const std::size_t n = g.voxel_count();
  if (n > WorldOptions{}.max_voxels || r.count(n) != n) return damaged();
  w->cells_.assign(n, 0);
  r.raw(w->cells_.data(), n);
  w->home_ = r.vec3();
  w->home_xi_ = r.vec3();
  w->volume_.lo = r.vec3();
  w->volume_.hi = r.vec3();
  w->entrance_.enabled = r.pod<std::uint8_t>() != 0;
  w->entrance_.center = r.vec3();
  w->entrance_.forward = r.vec3();
  w->robot_radius_ = r.pod<double>();
  w->sensor_range_ = r.pod<double>();
  w->ball_r_ = r.pod<int>();
  w->l_max_.l_max = r.pod<double>();
  w->l_max_.grid_max = r.pod<double>();
  w->l_max_.cell = r.pod<double>();
  w->l_max_.cells = static_cast<std::size_t>(r.pod<std::uint64_t>());
  w->l_max_.candidates = r.pod<int>();
  w->l_max_.farthest = r.vec3();
  w->l_max_.path.resize(r.count(std::size_t{1} << 20));  // a shortcut path: far fewer points
  for (Vec3& p : w->l_max_.path) p = r.vec3();
  w->free_voxels_ = static_cast<std::size_t>(r.pod<std::uint64_t>());
  w->xi_voxels_ = static_cast<std::size_t>(r.pod<std::uint64_t>());
  w->residual_voxels_ = static_cast<std::size_t>(r.pod<std::uint64_t>());
  w->observable_.resize(r.count(n));
  r.raw(w->observable_.data(), w->observable_.size() * sizeof(std::uint32_t));
  w->timings_ = r.pod<WorldTimings>();
  w->notes_.resize(r.count(1 << 16));
  for (std::string& s : w->notes_) s = r.str();
  w->landmarks_.resize(r.count(1 << 16));
  for (auto& [what, p] : w->landmarks_) {
    what = r.str();
    p = r.vec3();
  }
  const auto hash = r.pod<std::uint64_t>();
  r.raw(magic, sizeof magic);
  if (!r.ok() || std::memcmp(magic, kMagic, sizeof kMagic) != 0) return damaged();
  // Indices into the grid, ascending (as compute_observable leaves them), and the solid bits as
  // they were written.
  for (std::size_t k = 0; k < w->observable_.size(); ++k)
    if (w->observable_[k] >= n || (k > 0 && w->observable_[k] <= w->observable_[k - 1])) return damaged();
  if (hash != w->hash()) return damaged();
  w->make_views();
  return w;
}

std::unique_ptr<World> make_world_cached(const std::string& name_or_path, const WorldOptions& o,
                                         const std::string& dir, std::string* error) {
  // Built-in worlds only: a file world's source could change under the same name.
  if (dir.empty() || builtin_world_resolution(name_or_path) == 0) return make_world(name_or_path, o, error);
  char key[17];
  std::snprintf(key, sizeof key, "%016llx", static_cast<unsigned long long>(options_key(name_or_path, o)));
  const std::string path = dir + "/" + name_or_path + "-" + std::to_string(o.seed) + "-" + key + ".world";
  {
    std::ifstream f(path, std::ios::binary);
    std::string why;
    if (f) {
      std::unique_ptr<World> w = World::read(f, &why);
      if (w) return w;
    }
  }
  std::unique_ptr<World> w = make_world(name_or_path, o, error);
  if (!w) return nullptr;
  // Left for the next mission; any failure here only loses the saving.
  const std::string tmp = path + ".tmp-" + std::to_string(getpid());
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (f && w->write(f)) f.close();
    if (!f) {
      std::filesystem::remove(tmp, ec);
      return w;
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) std::filesystem::remove(tmp, ec);
  return w;
}

}  // namespace tape::hil
