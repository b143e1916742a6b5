#pragma once
// slabcast-render: renders one stereo pair of a volume to image files, or benchmarks a view.
// runRenderCommand parses argv and returns the process exit code: 0 success, 1 a failure while
// rendering or writing, 2 a bad argument, view or volume (with a message naming it; no output files).

namespace slabcast::app {

int runRenderCommand(int argc, char** argv);

}  // namespace slabcast::app
