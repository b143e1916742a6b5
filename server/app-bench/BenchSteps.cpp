#include "BenchSteps.hpp"

#include <algorithm>
#include <cstdio>

#include "volume/VolumeLoader.hpp"

namespace slabcast::bench {

void quickSizes(CommonOptions& o, const std::string& phantom, int size) {
    o.volume = o.volume == "phantom" ? phantom : o.volume;
    o.size = std::min(o.size, size);
    o.secondsPerCell = std::min(o.secondsPerCell, 0.05);
}

std::shared_ptr<const volume::Volume> loadBenchVolume(const std::string& command, const std::string& source) {
    auto loaded = volume::loadVolume(source);
    if (!loaded) {
        std::fprintf(stderr, "slabcast-bench %s: %s\n", command.c_str(), loaded.error().message.c_str());
        return nullptr;
    }
    return *loaded;
}

int reportWritten(const std::string& command, const std::filesystem::path& dir, const std::string& png,
                  const proto::Result<void>& plotted) {
    if (!plotted) {
        std::fprintf(stderr, "slabcast-bench %s: %s\n", command.c_str(), plotted.error().message.c_str());
        return 1;
    }
    std::printf("# wrote %s/%s.json, %s.csv, %s\n", dir.string().c_str(), command.c_str(), command.c_str(),
                png.c_str());
    return 0;
}

}  // namespace slabcast::bench
