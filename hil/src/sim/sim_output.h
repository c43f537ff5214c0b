// What `tape sim` (and `tape study`) make of a mission: the summary table, the JSON summary, and
// the files of --out (pictures, trajectory and tether CSV, the map as .bt). Files are written to
// a temporary name in the same folder and renamed, so a failure leaves nothing half-written.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdio>
#include <string>

#include "sim/mission.h"

namespace tape::hil {

nlohmann::json to_json(const MissionResult& r);
void print_summary(std::FILE* out, const MissionResult& r);

// Creates DIR if needed and checks that it can be written; an empty string or one line saying why.
std::string prepare_out_dir(const std::string& dir);
// Writes `text` to `path` through a temporary file and a rename; an empty string or the error.
std::string write_file_atomic(const std::string& path, const std::string& text);
// mission.png/.svg (top and side views at the end), explore.png/.svg (the snapshot, like Fig. 1),
// trajectory.csv, tether.csv, map.bt, summary.json.
std::string write_outputs(const std::string& dir, const Mission& m, const SnapshotRecorder& snap,
                          const nlohmann::json& summary);

}  // namespace tape::hil
