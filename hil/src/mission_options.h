// The mission settings that `tape sim` and `tape study` share: one set of CLI options (so both
// commands spell and check them alike), their parsing into a MissionConfig, and the way back to
// `tape sim` arguments (a study's workers are `tape sim` processes and must fly exactly the
// configuration the study checked).
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "sim/mission.h"

namespace tape::hil {

struct MissionOptions {
  MissionConfig mission;
  std::string home;  // as typed: X,Y,Z
  std::string k;     // as typed: K1,K2,K3,K4
};

// --home, --k, --l-max, --speed, --resolution, --robot-radius, --range, --lidar-res, --scan-period,
// --max-time, --can, --can-faults (not --world, --planner, --seed: the study has lists of those).
void add_mission_options(CLI::App* cmd, MissionOptions& o);

// Parses the typed options into o.mission and checks the whole configuration (check_config, the
// --can-faults string); an empty string, or one line naming the field ("--home: '1,2' is not
// X,Y,Z in metres"). What needs the world (a resolution its limits cannot hold, a home outside
// free space) is found when the mission is built.
std::string apply_mission_options(MissionOptions& o);

// The arguments (after `tape sim`) that reproduce c's settings: every option add_mission_options
// adds, numbers at full precision (%.17g), not --world, --planner or --seed.
std::vector<std::string> mission_arguments(const MissionConfig& c);

bool parse_vec3(const std::string& s, Vec3* out);
// "K1,K2,K3,K4" → c->k1..k4 (range checked by check_config).
bool parse_k(const std::string& s, MissionConfig* c);

}  // namespace tape::hil
