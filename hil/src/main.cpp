// tape: the desk tool. One subcommand per file in this folder; each registers itself here.
#include <CLI/CLI.hpp>

#include <cstdio>

#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app{"tape: tether-aware exploration planner, desk tool"};
  app.require_subcommand(1);
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("tape: error: ") + e.what() + "\n";
  });
  int rc = 0;
  tape::hil::register_selfcheck(app, rc);
  tape::hil::register_tsp(app, rc);
  tape::hil::register_can(app, rc);
  tape::hil::register_emu(app, rc);
  tape::hil::register_world(app, rc);
  tape::hil::register_sim(app, rc);
  tape::hil::register_study(app, rc);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return rc;
}
