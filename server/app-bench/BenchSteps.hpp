#pragma once
// The steps every slabcast-bench sub-command takes the same way: shrinking itself for --quick,
// loading its volume, and reporting what it wrote once its plot is drawn.

#include <filesystem>
#include <memory>
#include <string>

#include "BenchCommands.hpp"
#include "slabcast/proto/Result.hpp"
#include "volume/Volume.hpp"

namespace slabcast::bench {

// --quick: the default phantom at `phantom`, images at most `size` and cells at most 50 ms, so that
// a sub-command runs all its code in a few seconds (CI).
void quickSizes(CommonOptions& options, const std::string& phantom, int size);

// The volume a sub-command benches (a volume::loadVolume source), or null with "slabcast-bench
// <command>: <why>" on stderr: a source that does not load is bad input (exit code 2).
std::shared_ptr<const volume::Volume> loadBenchVolume(const std::string& command, const std::string& source);

// The exit code of a sub-command that wrote <command>.json, <command>.csv and the plot `png` into
// dir: 1 with the plot's error on stderr when drawing it failed, else 0 and a "# wrote" line.
int reportWritten(const std::string& command, const std::filesystem::path& dir, const std::string& png,
                  const proto::Result<void>& plotted);

}  // namespace slabcast::bench
