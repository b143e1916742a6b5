#pragma once
// Draws a bench's plot with Debian's gnuplot (gnuplot-nox, installed by deploy/install-deps.sh): the
// bench writes its data files and a script, gnuplot renders the PNG (pngcairo, else the gd png
// terminal). Nothing is drawn by hand here.

#include <filesystem>
#include <string>

#include "slabcast/proto/Result.hpp"

namespace slabcast::bench {

// Writes `script` (gnuplot commands after a `set terminal ...; set output PNG` this function
// prepends) to png with .gp, runs gnuplot on it and checks the PNG was written. An error says why
// (gnuplot missing, its message, no output).
proto::Result<void> plotWithGnuplot(const std::filesystem::path& png, const std::string& script);

}  // namespace slabcast::bench
