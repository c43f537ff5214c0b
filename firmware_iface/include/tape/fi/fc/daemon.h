// tape-fc's program: command line, configuration, real-time setup, CAN and link sockets, the
// executive's threads, signals (SIGINT/SIGTERM: clean stop; SIGUSR1: histogram file), clean
// shutdown. `tape-fc --help` lists the options.
#pragma once

namespace tape::fi::fc {

// The whole program; returns the process exit code (0 after a clean stop, 1 when the devices or
// the link cannot be opened, 2 for a bad command line or configuration).
int daemon_main(int argc, char** argv);

}  // namespace tape::fi::fc
