// tape: the desk tool. One subcommand per file in this folder; each registers itself here.
#include <CLI/CLI.hpp>

#include <cstdio>

#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app{"tape: tether-aware exploration planner, desk tool"};
  app.require_subcommand(1);
  // CLI11's own errors (a value it cannot convert, a failed check, an unknown option) in the
  // commands' form: "tape: error: SUBCOMMAND: …", exit 2. Help and --version keep CLI11's exit 0.
  app.failure_message([](const CLI::App* a, const CLI::Error& e) {
    std::string where;
    for (const CLI::App* s = a; s != nullptr;) {
      const auto parsed = s->get_subcommands();
      s = parsed.empty() ? nullptr : parsed.front();
      if (s != nullptr) where += (where.empty() ? "" : " ") + s->get_name();
    }
    return std::string("tape: error: ") + (where.empty() ? "" : where + ": ") + e.what() + "\n";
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
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  return rc;
}
