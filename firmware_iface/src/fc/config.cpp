// tape-fc's configuration file (see tape/fi/fc/config.h).
#define TOML_EXCEPTIONS 0
#include "tape/fi/fc/config.h"

#include <net/if.h>

#include <toml++/toml.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "tape/fi/link/socket.h"

namespace tape::fi::fc {

namespace {

struct Key {
  const char* table;
  const char* key;
};
constexpr Key kKeys[] = {
    {"link", "address"},      {"link", "mode"},
    {"can", "backend"},       {"can", "interface"},   {"can", "node_id"},
    {"can", "spool_node"},    {"can", "esc_nodes"},
    {"map", "volume_min"},    {"map", "volume_max"},  {"map", "resolution"},
    {"map", "robot_radius"},
    {"mission", "home"},      {"mission", "planner"}, {"mission", "k"},
    {"mission", "l_max"},     {"mission", "seed"},    {"mission", "tether_reserve"},
    {"mission", "sorties"},
    {"rt", "lock_memory"},    {"rt", "fifo"},         {"rt", "pin_cpus"},
    {"log", "histograms"},    {"log", "status_period_s"},
};

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  // TOML needs a '.' or an exponent to read a float.
  if (!std::strpbrk(b, ".eEn")) std::strcat(b, ".0");
  return b;
}

std::string short_num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

const char* type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    default: return "a date or time";
  }
}

class Reader {
 public:
  Reader(const toml::table& root, std::string file, std::string* error)
      : root_(root), file_(std::move(file)), error_(error) {}

  bool fail(const std::string& field, const std::string& what) {
    if (error_->empty()) *error_ = file_ + ": " + field + ": " + what;
    return false;
  }

  bool check_keys() {
    for (auto&& [tk, tv] : root_) {
      const std::string t(tk.str());
      bool known_table = false;
      for (const Key& k : kKeys) known_table = known_table || t == k.table;
      if (!known_table) return fail(t, "unknown table (link, can, map, mission, rt, log)");
      if (!tv.is_table()) return fail(t, std::string("must be a table, not ") + type_name(tv));
      for (auto&& [kk, kv] : *tv.as_table()) {
        (void)kv;
        const std::string key(kk.str());
        bool known = false;
        for (const Key& k : kKeys) known = known || (t == k.table && key == k.key);
        if (!known) return fail(t + "." + key, "unknown key");
      }
    }
    return true;
  }

  const toml::node* find(const char* table, const char* key) const {
    const toml::node* t = root_.get(table);
    if (!t || !t->is_table()) return nullptr;
    return t->as_table()->get(key);
  }

  static std::string field(const char* table, const char* key) { return std::string(table) + "." + key; }

  bool missing(const char* table, const char* key, bool required) {
    return required ? fail(field(table, key), "required") : true;
  }

  bool number(const char* table, const char* key, double* out, bool required) {
    const toml::node* n = find(table, key);
    if (!n) return missing(table, key, required);
    if (n->is_floating_point()) {
      *out = n->as_floating_point()->get();
    } else if (n->is_integer()) {
      *out = static_cast<double>(n->as_integer()->get());
    } else {
      return fail(field(table, key), std::string("expected a number, got ") + type_name(*n));
    }
    if (!std::isfinite(*out)) return fail(field(table, key), "must be finite");
    return true;
  }

  bool integer(const char* table, const char* key, std::int64_t* out, bool required) {
    const toml::node* n = find(table, key);
    if (!n) return missing(table, key, required);
    if (!n->is_integer()) return fail(field(table, key), std::string("expected an integer, got ") + type_name(*n));
    *out = n->as_integer()->get();
    return true;
  }

  bool boolean(const char* table, const char* key, bool* out) {
    const toml::node* n = find(table, key);
    if (!n) return true;
    if (!n->is_boolean()) return fail(field(table, key), std::string("expected true or false, got ") + type_name(*n));
    *out = n->as_boolean()->get();
    return true;
  }

  bool string(const char* table, const char* key, std::string* out, bool required) {
    const toml::node* n = find(table, key);
    if (!n) return missing(table, key, required);
    if (!n->is_string()) return fail(field(table, key), std::string("expected a string, got ") + type_name(*n));
    *out = n->as_string()->get();
    return true;
  }

  // An array of exactly `count` numbers (count 0: any length up to `max`, returned in *got).
  bool numbers(const char* table, const char* key, double* out, std::size_t count, bool required) {
    const toml::node* n = find(table, key);
    if (!n) return missing(table, key, required);
    const toml::array* a = n->as_array();
    if (!a) return fail(field(table, key), std::string("expected an array of ") + std::to_string(count) + " numbers, got " + type_name(*n));
    if (a->size() != count)
      return fail(field(table, key), "expected " + std::to_string(count) + " numbers, got " + std::to_string(a->size()));
    for (std::size_t i = 0; i < count; ++i) {
      const toml::node& e = *a->get(i);
      if (e.is_floating_point()) out[i] = e.as_floating_point()->get();
      else if (e.is_integer()) out[i] = static_cast<double>(e.as_integer()->get());
      else return fail(field(table, key) + "[" + std::to_string(i) + "]", std::string("expected a number, got ") + type_name(e));
      if (!std::isfinite(out[i])) return fail(field(table, key) + "[" + std::to_string(i) + "]", "must be finite");
    }
    return true;
  }

  bool integers(const char* table, const char* key, int* out, std::size_t max, int* got) {
    const toml::node* n = find(table, key);
    if (!n) return true;
    const toml::array* a = n->as_array();
    if (!a) return fail(field(table, key), std::string("expected an array of integers, got ") + type_name(*n));
    if (a->size() > max) return fail(field(table, key), "at most " + std::to_string(max) + " entries");
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::node& e = *a->get(i);
      if (!e.is_integer())
        return fail(field(table, key) + "[" + std::to_string(i) + "]", std::string("expected an integer, got ") + type_name(e));
      const std::int64_t v = e.as_integer()->get();
      if (v < -1000000 || v > 1000000) return fail(field(table, key) + "[" + std::to_string(i) + "]", "out of range");
      out[i] = static_cast<int>(v);
    }
    *got = static_cast<int>(a->size());
    return true;
  }

 private:
  const toml::table& root_;
  std::string file_;
  std::string* error_;
};

std::string vec(const planner::Vec3& v) { return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]"; }

}  // namespace

std::string check_config(const FcConfig& c) {
  char err[200];
  link::LinkAddress a;
  if (!link::parse_address(c.link_address.c_str(), &a, err, sizeof err)) return std::string("link.address: ") + err;
  if (c.can_backend == CanBackend::kSocketCan) {
    if (c.can_interface.empty() || c.can_interface.size() >= IFNAMSIZ)
      return "can.interface: an interface name is 1.." + std::to_string(IFNAMSIZ - 1) + " characters";
  }
  auto node_ok = [](int n) { return n >= 1 && n <= 127; };
  if (!node_ok(c.node_id)) return "can.node_id: a node ID is 1..127 (got " + std::to_string(c.node_id) + ")";
  if (!node_ok(c.spool_node)) return "can.spool_node: a node ID is 1..127 (got " + std::to_string(c.spool_node) + ")";
  if (c.spool_node == c.node_id) return "can.spool_node: is can.node_id (ours)";
  if (c.esc_count < 0 || c.esc_count > 8) return "can.esc_nodes: at most 8 ESCs";
  for (int i = 0; i < c.esc_count; ++i) {
    const std::string f = "can.esc_nodes[" + std::to_string(i) + "]";
    const int n = c.esc_nodes[i];
    if (!node_ok(n)) return f + ": a node ID is 1..127 (got " + std::to_string(n) + ")";
    if (n == c.node_id) return f + ": is can.node_id (ours)";
    if (n == c.spool_node) return f + ": is can.spool_node";
    for (int j = 0; j < i; ++j)
      if (c.esc_nodes[j] == n) return f + ": node " + std::to_string(n) + " given twice";
  }
  const planner::Vec3 lo = c.volume.lo, hi = c.volume.hi;
  if (!lo.allFinite() || !hi.allFinite()) return "map.volume_min: must be finite";
  static const char* kAxis = "xyz";
  for (int i = 0; i < 3; ++i)
    if (!(hi[i] > lo[i])) return std::string("map.volume_max: ") + kAxis[i] + " must exceed map.volume_min's";
  if (!(c.resolution >= 0.02 && c.resolution <= 2.0)) return "map.resolution: must be in [0.02, 2] m (got " + short_num(c.resolution) + ")";
  if (!(c.robot_radius >= 0 && c.robot_radius <= 9 * c.resolution))
    return "map.robot_radius: must be in [0, 9 voxels] (got " + short_num(c.robot_radius) + ")";
  const planner::LimitsCheck lc = planner::check_limits(explorer_limits(c).map);
  if (!lc.ok) return std::string("map: ") + lc.message;
  if (!c.home.allFinite() || !c.volume.contains(c.home)) return "mission.home: must be inside map.volume_min..volume_max";
  for (int i = 0; i < 4; ++i)
    if (!(c.k[i] >= 0 && c.k[i] <= 1e4)) return "mission.k[" + std::to_string(i) + "]: must be in [0, 10000]";
  if (!(c.l_max > 0 && std::isfinite(c.l_max))) return "mission.l_max: must be > 0 m";
  if (!(c.tether_reserve >= 0 && c.tether_reserve <= 0.5))
    return "mission.tether_reserve: must be in [0, 0.5] (a share of l_max; got " + short_num(c.tether_reserve) + ")";
  if (c.sorties < 1 || c.sorties > 100) return "mission.sorties: must be in 1..100";
  if (c.histograms.empty()) return "log.histograms: must be a file name";
  if (!(c.status_period_s >= 0 && c.status_period_s <= 3600)) return "log.status_period_s: must be in [0, 3600] s";
  return {};
}

bool load_config(const std::string& path, FcConfig* out, std::string* error) {
  error->clear();
  FcConfig c;
  c.source = path;
  std::ifstream f(path);
  if (!f) {
    *error = path + ": cannot open (" + std::strerror(errno) + ")";
    return false;
  }
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string text = ss.str();
  toml::parse_result res = toml::parse(text, path);
  if (!res) {
    const toml::parse_error& e = res.error();
    std::string what(e.description());
    for (char& ch : what)
      if (ch == '\n') ch = ' ';
    *error = path + ":" + std::to_string(e.source().begin.line) + ":" + std::to_string(e.source().begin.column) +
             ": toml: " + what;
    return false;
  }
  const toml::table& root = res.table();
  Reader r(root, path, error);
  if (!r.check_keys()) return false;

  if (!r.string("link", "address", &c.link_address, false)) return false;
  std::string s;
  if (r.find("link", "mode")) {
    if (!r.string("link", "mode", &s, false)) return false;
    if (s == "free") c.link_mode = LinkMode::kFree;
    else if (s == "lockstep") c.link_mode = LinkMode::kLockstep;
    else return r.fail("link.mode", "'" + s + "' is not free or lockstep");
  }
  if (r.find("can", "backend")) {
    if (!r.string("can", "backend", &s, false)) return false;
    if (s == "socketcan") c.can_backend = CanBackend::kSocketCan;
    else if (s == "none") c.can_backend = CanBackend::kNone;
    else return r.fail("can.backend", "'" + s + "' is not socketcan or none");
  }
  if (!r.string("can", "interface", &c.can_interface, false)) return false;
  std::int64_t v = 0;
  if (r.find("can", "node_id")) {
    if (!r.integer("can", "node_id", &v, false)) return false;
    c.node_id = v < 0 || v > 1000 ? 0 : static_cast<int>(v);
  }
  if (r.find("can", "spool_node")) {
    if (!r.integer("can", "spool_node", &v, false)) return false;
    c.spool_node = v < 0 || v > 1000 ? 0 : static_cast<int>(v);
  }
  if (!r.integers("can", "esc_nodes", c.esc_nodes, 8, &c.esc_count)) return false;

  double lo[3], hi[3], home[3];
  if (!r.numbers("map", "volume_min", lo, 3, true) || !r.numbers("map", "volume_max", hi, 3, true)) return false;
  c.volume.lo = planner::Vec3(lo[0], lo[1], lo[2]);
  c.volume.hi = planner::Vec3(hi[0], hi[1], hi[2]);
  if (!r.number("map", "resolution", &c.resolution, false)) return false;
  if (!r.number("map", "robot_radius", &c.robot_radius, false)) return false;

  if (!r.numbers("mission", "home", home, 3, true)) return false;
  c.home = planner::Vec3(home[0], home[1], home[2]);
  if (r.find("mission", "planner")) {
    if (!r.string("mission", "planner", &s, false)) return false;
    if (!planner::parse_planner_kind(s.c_str(), &c.planner))
      return r.fail("mission.planner", "'" + s + "' is not tape, tsp, nearest, nearest-local, biggest, gtape or gtape-local");
  }
  if (!r.numbers("mission", "k", c.k, 4, false)) return false;
  if (!r.number("mission", "l_max", &c.l_max, true)) return false;
  if (r.find("mission", "seed")) {
    if (!r.integer("mission", "seed", &v, false)) return false;
    if (v < 0) return r.fail("mission.seed", "must be >= 0");
    c.seed = static_cast<std::uint64_t>(v);
  }
  if (!r.number("mission", "tether_reserve", &c.tether_reserve, false)) return false;
  if (r.find("mission", "sorties")) {
    if (!r.integer("mission", "sorties", &v, false)) return false;
    c.sorties = v < 0 || v > 1000 ? 0 : static_cast<int>(v);
  }
  if (!r.boolean("rt", "lock_memory", &c.lock_memory) || !r.boolean("rt", "fifo", &c.fifo) ||
      !r.boolean("rt", "pin_cpus", &c.pin_cpus))
    return false;
  if (!r.string("log", "histograms", &c.histograms, false)) return false;
  if (!r.number("log", "status_period_s", &c.status_period_s, false)) return false;

  const std::string bad = check_config(c);
  if (!bad.empty()) {
    *error = path + ": " + bad;
    return false;
  }
  *out = c;
  return true;
}

std::string format_config(const FcConfig& c) {
  std::ostringstream o;
  o << "# tape-fc configuration (firmware_iface/deploy/fc.toml documents every key)\n\n";
  o << "[link]\naddress = \"" << c.link_address << "\"\nmode = \""
    << (c.link_mode == LinkMode::kLockstep ? "lockstep" : "free") << "\"\n\n";
  o << "[can]\nbackend = \"" << (c.can_backend == CanBackend::kNone ? "none" : "socketcan") << "\"\ninterface = \""
    << c.can_interface << "\"\nnode_id = " << c.node_id << "\nspool_node = " << c.spool_node << "\nesc_nodes = [";
  for (int i = 0; i < c.esc_count; ++i) o << (i ? ", " : "") << c.esc_nodes[i];
  o << "]\n\n";
  o << "[map]\nvolume_min = " << vec(c.volume.lo) << "\nvolume_max = " << vec(c.volume.hi)
    << "\nresolution = " << num(c.resolution) << "\nrobot_radius = " << num(c.robot_radius) << "\n\n";
  o << "[mission]\nhome = " << vec(c.home) << "\nplanner = \"" << planner::to_string(c.planner) << "\"\nk = ["
    << num(c.k[0]) << ", " << num(c.k[1]) << ", " << num(c.k[2]) << ", " << num(c.k[3]) << "]\nl_max = " << num(c.l_max)
    << "\nseed = " << c.seed << "\ntether_reserve = " << num(c.tether_reserve) << "\nsorties = " << c.sorties << "\n\n";
  o << "[rt]\nlock_memory = " << (c.lock_memory ? "true" : "false") << "\nfifo = " << (c.fifo ? "true" : "false")
    << "\npin_cpus = " << (c.pin_cpus ? "true" : "false") << "\n\n";
  o << "[log]\nhistograms = \"" << c.histograms << "\"\nstatus_period_s = " << num(c.status_period_s) << "\n";
  return o.str();
}

planner::ExplorerLimits explorer_limits(const FcConfig& c) {
  planner::ExplorerLimits l;
  l.map.volume = c.volume;
  l.map.resolution = c.resolution;
  l.map.robot_radius = c.robot_radius;
  return l;
}

planner::ExplorerConfig explorer_config(const FcConfig& c) {
  planner::ExplorerConfig e;
  e.kind = c.planner;
  e.k1 = c.k[0];
  e.k2 = c.k[1];
  e.k3 = c.k[2];
  e.k4 = c.k[3];
  e.l_max = c.l_max;
  e.seed = c.seed;
  e.tether_reserve = c.tether_reserve;
  e.max_sorties = c.sorties;
  return e;
}

void set_mission(FcConfig* c, const planner::MapLimits& map, const planner::ExplorerConfig& e,
                 const planner::Vec3& home) {
  c->volume = map.volume;
  c->resolution = map.resolution;
  c->robot_radius = map.robot_radius;
  c->home = home;
  c->planner = e.kind;
  c->k[0] = e.k1;
  c->k[1] = e.k2;
  c->k[2] = e.k3;
  c->k[3] = e.k4;
  c->l_max = e.l_max;
  c->seed = e.seed;
  c->tether_reserve = e.tether_reserve;
  c->sorties = e.max_sorties;
}

link::MissionDigest mission_digest(const FcConfig& c) {
  link::MissionDigest d;
  for (int i = 0; i < 3; ++i) {
    d.volume_lo[i] = c.volume.lo[i];
    d.volume_hi[i] = c.volume.hi[i];
    d.home[i] = c.home[i];
  }
  d.resolution = c.resolution;
  d.robot_radius = c.robot_radius;
  d.l_max = c.l_max;
  for (int i = 0; i < 4; ++i) d.k[i] = c.k[i];
  d.seed = c.seed;
  d.planner_kind = static_cast<std::uint8_t>(c.planner);
  d.tether_reserve = c.tether_reserve;
  d.max_sorties = static_cast<std::uint32_t>(c.sorties);
  return d;
}

bool compare_digest(const link::MissionDigest& a, const link::MissionDigest& b, char* why, std::size_t n) {
  // Bit-for-bit: the lock-step run must plan from exactly the same numbers.
  auto same = [](double x, double y) { return std::memcmp(&x, &y, sizeof x) == 0; };
  struct Field {
    const char* name;
    double fc, vehicle;
  };
  const Field f[] = {
      {"map.volume_min[0]", a.volume_lo[0], b.volume_lo[0]}, {"map.volume_min[1]", a.volume_lo[1], b.volume_lo[1]},
      {"map.volume_min[2]", a.volume_lo[2], b.volume_lo[2]}, {"map.volume_max[0]", a.volume_hi[0], b.volume_hi[0]},
      {"map.volume_max[1]", a.volume_hi[1], b.volume_hi[1]}, {"map.volume_max[2]", a.volume_hi[2], b.volume_hi[2]},
      {"map.resolution", a.resolution, b.resolution},        {"map.robot_radius", a.robot_radius, b.robot_radius},
      {"mission.home[0]", a.home[0], b.home[0]},             {"mission.home[1]", a.home[1], b.home[1]},
      {"mission.home[2]", a.home[2], b.home[2]},             {"mission.l_max", a.l_max, b.l_max},
      {"mission.k[0]", a.k[0], b.k[0]},                      {"mission.k[1]", a.k[1], b.k[1]},
      {"mission.k[2]", a.k[2], b.k[2]},                      {"mission.k[3]", a.k[3], b.k[3]},
      {"mission.tether_reserve", a.tether_reserve, b.tether_reserve},
  };
  for (const Field& x : f)
    if (!same(x.fc, x.vehicle)) {
      std::snprintf(why, n, "%s: fc %.17g, vehicle %.17g", x.name, x.fc, x.vehicle);
      return false;
    }
  if (a.seed != b.seed) {
    std::snprintf(why, n, "mission.seed: fc %llu, vehicle %llu", static_cast<unsigned long long>(a.seed),
                  static_cast<unsigned long long>(b.seed));
    return false;
  }
  if (a.max_sorties != b.max_sorties) {
    std::snprintf(why, n, "mission.sorties: fc %u, vehicle %u", static_cast<unsigned>(a.max_sorties),
                  static_cast<unsigned>(b.max_sorties));
    return false;
  }
  if (a.planner_kind != b.planner_kind) {
    std::snprintf(why, n, "mission.planner: fc %s, vehicle %s",
                  planner::to_string(static_cast<planner::PlannerKind>(a.planner_kind)),
                  a.planner_kind == b.planner_kind ? "" : planner::to_string(static_cast<planner::PlannerKind>(b.planner_kind)));
    return false;
  }
  if (n) why[0] = '\0';
  return true;
}

}  // namespace tape::fi::fc
