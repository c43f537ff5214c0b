// The desk tool's subcommands. Each register_* adds one subcommand to the app; its callback runs
// the command and stores the process exit code in `rc`.
#pragma once

#include <CLI/CLI.hpp>

namespace tape::hil {

// --seed's check: decimal digits only, at most 2^64 − 1. CLI11 itself wraps "-3" to 2^64 − 3 and
// saturates what overflows, so a typo would fly some other mission without a word.
const CLI::Validator& seed_check();

void register_selfcheck(CLI::App& app, int& rc);
void register_tsp(CLI::App& app, int& rc);
void register_can(CLI::App& app, int& rc);   // can_tool.cpp: `tape can decode|encode`
void register_emu(CLI::App& app, int& rc);   // emu.cpp: `tape emu`
void register_world(CLI::App& app, int& rc);
void register_sim(CLI::App& app, int& rc);     // sim_command.cpp: `tape sim`
void register_study(CLI::App& app, int& rc);   // study_command.cpp: `tape study`, `tape study merge`

}  // namespace tape::hil
