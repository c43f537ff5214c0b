// tape-fc: the flight daemon (tape/fi/fc/daemon.h).
#include "tape/fi/fc/daemon.h"

int main(int argc, char** argv) { return tape::fi::fc::daemon_main(argc, argv); }
