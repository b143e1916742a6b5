#pragma once
// slabcast-view's command line: parses the options and runs the snapshot mode or the window.
// Exit codes: 0 done (the window closed, or all snapshots saved), 1 a failure at run time (the
// connection, a refusal, a timeout, no display), 2 a bad command line.

namespace slabcast::viewer {

int runViewerCommand(int argc, char** argv);

}  // namespace slabcast::viewer
