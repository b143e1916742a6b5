#pragma once
// slabcast-server's command line and lifecycle: parse options, load the catalogue, start the render
// thread, listen, print the readiness line, serve until SIGINT or SIGTERM, stop gracefully.
// Exit codes: 0 after a signal, 1 when start-up fails (a volume, the renderer, the port), 2 for a bad
// command line.

namespace slabcast::server {

int runServerCommand(int argc, char** argv);

}  // namespace slabcast::server
