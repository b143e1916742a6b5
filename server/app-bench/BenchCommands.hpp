#pragma once
// slabcast-bench's sub-commands (bench_main.cpp parses the command line into these options). Each
// prints its table to stdout, writes JSON, CSV and a gnuplot PNG into `out`, and returns a process
// exit status (0 ok, 1 a render or write failed, 2 bad input). `quick` runs the same code on small
// sizes for CI (a few seconds).

#include <filesystem>
#include <string>
#include <vector>

namespace slabcast::bench {

struct CommonOptions {
    std::string volume = "phantom";     // a loadVolume source (volume/VolumeLoader.hpp)
    std::vector<std::string> backends;  // backend variants (BenchRenderers.hpp); empty: the default list
    std::string glApi = "auto";
    std::filesystem::path out = "bench-out";  // the sub-command writes into out/
    int size = 512;                           // image width and height per eye
    double secondsPerCell = 0.6;              // timing limit per measured cell
    bool quick = false;
    std::string mode = "mip";  // quality: the projection measured (mip, minip, mean)
    // quality: only these settings (by name, e.g. s4r8, s1p1k), beside each variant's accurate one;
    // empty: all of them.
    std::vector<std::string> settings;
    // quality: a partial view patched onto every cell's view (proto::applyViewPatchText); a window in it
    // replaces the lung, mediastinum and bone windows with that one (an MRI's, say).
    std::string view = "{}";
    // scale: only these sweeps (planes, image, volume, reading-room); empty: all of them.
    std::vector<std::string> sweeps;
};

int runQuality(CommonOptions options);
int runPaper(CommonOptions options);
int runScale(CommonOptions options);

// verify-pairs: pairs slabcast-load --save-pairs saved, measured against the float64 reference.
struct VerifyPairsOptions {
    std::string volume = "phantom";  // the volume the server streamed
    std::filesystem::path pairs;     // the --save-pairs folder
    std::filesystem::path out;       // JSON of the table; empty: none
};
int runVerifyPairs(const VerifyPairsOptions& options);

// skip: the cpu backend's brick skip, off and on alternating (SkipBench.cpp).
struct SkipOptions {
    std::vector<std::string> volumes = {"phantom"};  // loadVolume sources, one table row group each
    std::filesystem::path out = "bench-out/skip";
    int size = 512;               // image width and height per eye
    double secondsPerCell = 1.0;  // timing limit per cell (both variants)
    int maxRounds = 41;           // (plain, skip) rounds per cell at most
};
int runSkip(const SkipOptions& options);

// encode: each pair encoding's size and encode/decode time on a rendered pair (EncodeBench.md).
struct EncodeOptions {
    std::string volume = "phantom";
    std::string backend = "auto";  // render/Backends.hpp
    std::string view = "{}";       // a partial view
    // Applied after `view` for the rotated cases: an oblique view's rows cross the volume's planes,
    // so its pixels correlate less along a row than a straight view's.
    std::string rotated = R"({"rotation": {"x_deg": 25, "y_deg": 35}})";
    std::vector<int> zstdLevels{1, 3, 6, 9, 12, 15, 19};  // zstd and zstd_delta rows
    int repeat = 20;                                      // encodings timed per case (median)
};
int runEncode(const EncodeOptions& options);

// video: the h264 stream's settings on a rotation drag, and VP9 rows beside them (VideoBench.cpp,
// EncodeBench.md).
struct VideoBenchOptions {
    std::string volume = "phantom";
    std::string backend = "auto";
    // The drag's view: N = 45 on the phantom's slices, 512 x 512 an eye (LinkTest's drag).
    std::string view = R"({"slab": {"thickness_mm": 37.5}})";
    int frames = 60;
    double stepDeg = 2;  // rotation about y between frames (LinkTest's 2 degrees a command)
    std::vector<std::string> presets{"superfast", "ultrafast", "veryfast"};
    std::vector<int> bitratesKbps{500, 1000, 1500, 2000};
    int referenceEvery = 10;  // frames between float64 reference renders (0: none)
    // Codecs measured: h264 (x264, every preset, and the two-stream layout) and vp9 (libvpx realtime,
    // side by side, at each vp9CpuUsed), each at every bitrate.
    std::vector<std::string> codecs{"h264"};
    std::vector<int> vp9CpuUsed{8};
    int vp9AqMode = 3;  // VP9E_SET_AQ_MODE: 0 off, 1 variance, 2 complexity, 3 cyclic refresh
};
int runVideo(const VideoBenchOptions& options);

}  // namespace slabcast::bench
