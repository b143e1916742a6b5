#pragma once
// slabcast-bench quality's measured rows and how they are written: the printed table, quality.json,
// quality.csv and the two gnuplot plots (quality.png: error against speed; quality-bitrate.png:
// error against bits per second at 30 pairs/s). QualityBench.cpp measures, this writes. Plain data
// and functions; the bench's thread.

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "PairSetting.hpp"
#include "render/ImageError.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::bench {

// The rate the bytes a pair are read at: the pairs a second of a drag the server aims for.
inline constexpr double PAIRS_PER_S_FOR_RATE = 30;

inline double kbpsAt30(double bytesPerPair) {
    return bytesPerPair * 8 * PAIRS_PER_S_FOR_RATE / 1000;
}

struct CellResult {
    std::string window;
    int planes = 0;
    bool rotated = false;
    quality::ImageError error;
    double bytesPerPair = 0;  // both eyes as sent; h264: the mean over the cell's drag, its IDR included
    double encodeMs = 0;      // both eyes a pair (0 for raw)
    double decodeMs = 0;
};

struct SpeedResult {
    int planes = 0;
    bool rotated = false;
    double msPerPair = 0;  // median render + encode of both eyes
    double cpuMsPerPair = 0;
    double pairsPerS() const { return msPerPair > 0 ? 1000.0 / msPerPair : 0; }
};

struct SettingResult {
    std::string variant;
    PairSetting setting;
    std::vector<CellResult> cells;
    std::vector<SpeedResult> speeds;
    quality::ImageError error;  // combined over the cells
    double speedup = 0;         // geometric mean over the speed cells of accurate ms / this ms
    double pairsPerS45 = 0;     // N = 45, straight
    double pairsPerS9 = 0;
    double cpuMs45 = 0;
    double bytesPerPair = 0;  // mean over the cells
    double maxBytes = 0;      // the largest pair of any cell (h264: an IDR)
    double encodeMs = 0;      // mean over the cells, a pair
    double decodeMs = 0;
    bool onFront = false;
};

// How the h264 rows were measured, for the JSON.
struct DragSpec {
    int frames = 0;
    double stepDeg = 0;
    int referenceEvery = 1;  // the error is taken on frames referenceEvery - 1, 2 referenceEvery - 1, ..
};

void printQualityTable(const std::vector<SettingResult>& results);
nlohmann::json qualityJsonRows(const std::vector<SettingResult>& results, const DragSpec& drag);
void writeQualityCsv(const std::filesystem::path& path, const std::vector<SettingResult>& results);

// quality.png: mean error against the speedup over the accurate setting, one series per backend, its
// front (speed, error and bytes) marked.
proto::Result<void> plotQuality(const std::filesystem::path& dir, const std::vector<SettingResult>& results,
                                const std::string& mode, int size);
// quality-bitrate.png: mean error against kbit/s at 30 pairs/s (x log), a series per encoding.
proto::Result<void> plotQualityBitrate(const std::filesystem::path& dir,
                                       const std::vector<SettingResult>& results, const std::string& mode,
                                       int size);

}  // namespace slabcast::bench
