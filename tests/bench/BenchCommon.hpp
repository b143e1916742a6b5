#pragma once
// What the GL benchmark and the accuracy bench share: command-line scraps, the views of the
// reference paper's tables, and a stopwatch.

#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "app-render/Benchmark.hpp"
#include "slabcast/proto/View.hpp"
#include "volume/Volume.hpp"

namespace slabcast::bench {

inline const char* argValue(int argc, char** argv, const std::string& name, const char* fallback) {
    for (int i = 1; i + 1 < argc; ++i) {
        if (argv[i] == name) {
            return argv[i + 1];
        }
    }
    return fallback;
}

inline bool hasFlag(int argc, char** argv, const std::string& name) {
    for (int i = 1; i < argc; ++i) {
        if (argv[i] == name) {
            return true;
        }
    }
    return false;
}

// The views of the paper's tables come from app::paperSlabView (server/app-render/Benchmark.hpp), the same
// function slabcast-render --bench-tables uses, on the default 512x512 8-bit stereo view.
inline proto::View slabView(const volume::Volume& vol, int planes, bool rotated, proto::ProjectionMode mode) {
    return app::paperSlabView(proto::View::defaults(), vol.spacingMm.z, planes, rotated, mode);
}

inline double nowSeconds() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// CPU seconds of this process, every thread (llvmpipe's included): on a shared machine, pairs per
// CPU-second times the core count estimates the rate on an idle one.
inline double cpuSeconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

}  // namespace slabcast::bench
