#include "mission_options.h"

#include <cstdio>
#include <sstream>
#include <string>

#include "tape/hil/can_rig.h"

namespace tape::hil {

namespace {

std::string full(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

}  // namespace

bool parse_vec3(const std::string& s, Vec3* out) {
  std::istringstream in(s);
  char c1 = 0, c2 = 0;
  double x, y, z;
  if (!(in >> x >> c1 >> y >> c2 >> z) || c1 != ',' || c2 != ',') return false;
  std::string rest;
  if (in >> rest) return false;
  *out = Vec3(x, y, z);
  return out->allFinite();
}

bool parse_k(const std::string& s, MissionConfig* m) {
  std::istringstream in(s);
  double k[4];
  char c[3];
  if (!(in >> k[0] >> c[0] >> k[1] >> c[1] >> k[2] >> c[2] >> k[3])) return false;
  if (c[0] != ',' || c[1] != ',' || c[2] != ',') return false;
  std::string rest;
  if (in >> rest) return false;
  m->k1 = k[0];
  m->k2 = k[1];
  m->k3 = k[2];
  m->k4 = k[3];
  return true;
}

void add_mission_options(CLI::App* s, MissionOptions& o) {
  MissionConfig& m = o.mission;
  s->add_option("--home", o.home, "home X,Y,Z in metres (file worlds)");
  s->add_option("--k", o.k, "decision function weights K1,K2,K3,K4 (default 1,7,1,10)");
  s->add_option("--l-max", m.l_max, "tether length L_MAX in metres (0: the world's largest geodesic from home)");
  s->add_option("--speed", m.speed, "flight speed, m/s")->capture_default_str();
  s->add_option("--resolution", m.resolution,
                "voxel edge of the world and the planner map, m (0: the world's own: 0.25, stope-large 0.5, a tree's own, "
                "0.25 for a mesh)")
      ->capture_default_str();
  s->add_option("--robot-radius", m.robot_radius, "drone radius (the erosion of free space), m")->capture_default_str();
  s->add_option("--range", m.lidar.range, "LiDAR range d_max, m")->capture_default_str();
  s->add_option("--lidar-res", m.lidar.h_res_deg, "LiDAR angular resolution, degrees")->capture_default_str();
  s->add_option("--scan-period", m.scan_period, "seconds between map updates")->capture_default_str();
  s->add_option("--max-time", m.max_time, "mission time limit, s")->capture_default_str();
  s->add_option("--sorties", m.sorties,
                "flights out from home at most: another when goals were beyond the wound tether but not from home")
      ->capture_default_str();
  s->add_option("--tether-reserve", m.tether_reserve,
                "share of L_MAX the plans keep in reserve (0: the paper's planner, up to L_MAX)")
      ->capture_default_str();
  s->add_flag("--can", m.can, "fly with the spool and ESCs as DroneCAN emulators on the simulated bus");
  s->add_option("--can-faults", m.can_faults, "CAN faults, e.g. loss=0.3,busoff_at=20,busoff_for=2 (implies --can)");
}

std::string apply_mission_options(MissionOptions& o) {
  MissionConfig& c = o.mission;
  c.lidar.v_res_deg = c.lidar.h_res_deg;  // one angular resolution on the command line
  if (!o.home.empty()) {
    Vec3 h;
    if (!parse_vec3(o.home, &h)) return "--home: '" + o.home + "' is not X,Y,Z in metres";
    c.home = h;
  }
  if (!o.k.empty() && !parse_k(o.k, &c)) return "--k: '" + o.k + "' is not K1,K2,K3,K4";
  if (!c.can_faults.empty()) {
    CanFaults faults;
    std::string err;
    if (!parse_can_faults(c.can_faults, faults, err)) return err;  // err names --can-faults
  }
  return check_config(c);
}

std::vector<std::string> mission_arguments(const MissionConfig& c) {
  std::vector<std::string> a;
  if (c.home) a.insert(a.end(), {"--home", full(c.home->x()) + "," + full(c.home->y()) + "," + full(c.home->z())});
  a.insert(a.end(), {"--k", full(c.k1) + "," + full(c.k2) + "," + full(c.k3) + "," + full(c.k4)});
  a.insert(a.end(), {"--l-max", full(c.l_max), "--speed", full(c.speed), "--resolution", full(c.resolution),
                     "--robot-radius", full(c.robot_radius), "--range", full(c.lidar.range), "--lidar-res",
                     full(c.lidar.h_res_deg), "--scan-period", full(c.scan_period), "--max-time", full(c.max_time),
                     "--sorties", std::to_string(c.sorties), "--tether-reserve", full(c.tether_reserve)});
  if (c.can) a.emplace_back("--can");
  if (!c.can_faults.empty()) a.insert(a.end(), {"--can-faults", c.can_faults});
  return a;
}

}  // namespace tape::hil
