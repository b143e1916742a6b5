// slabcast-load --soak against a real slabcast-server process: a short soak (60 s in CI, set by
// SLABCAST_SOAK_S) with every misbehaving client at once must end clean -- no lost, torn or
// mismatched pair, the server alive, RSS flat after the warm-up -- and write its CSV and plot.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

#include "ServerProcess.hpp"

using slabcast::testing::runProgram;
using slabcast::testing::ServerProcess;

TEST(Soak, AMinuteOfEverythingAtOnceIsClean) {
    const char* env = std::getenv("SLABCAST_SOAK_S");
    const int seconds = env != nullptr && std::atoi(env) > 0 ? std::atoi(env) : 60;
    // 45 s of fit after the warm-up: one allocator step of 0.3 MB reads as 25 MB/h (measured: 17 and
    // 41 MB/h on clean 60 and 30 s runs), so the bound here is 240 MB/h, not the long soak's 60. A
    // leak of each pair sent (75 pairs/s of 32 KB here: 8 GB/h) fails it; leaks of a few KB a session
    // are for the long soak's 60 MB/h bound to find (client/load/README.md).
#ifdef SLABCAST_SANITIZED
    // Under a sanitizer RSS also counts the sanitizer's own shadow memory and history, which grow for
    // minutes whatever the code does (measured under TSan: +354 MB/h on a clean 60 s run). The bound
    // there still fails a leak of each pair (33 pairs/s of 32 KB under TSan: 3.8 GB/h); smaller leaks
    // are LeakSanitizer's (the ASan stage) and the long soak's to find.
    const std::string maxSlopeMbPerHour = "2000";
    // And ASan's allocator takes its RSS up in steps of about 50 MB for the first half minute (a
    // quarantine of freed blocks and fake stacks): measured on a clean 60 s run, one step at 10 s or
    // at 24 to 26 s depending only on the order of allocations (idle calibration's few extra renders
    // moved it), then flat or falling, ending at 465 to 485 MB either way. A fit from 15 s read that
    // late step as +2,700 MB/h; the fit starts at 30 s here.
    const std::string warmupS = "30";
#else
    const std::string maxSlopeMbPerHour = "240";
    const std::string warmupS = "-1";  // the runner's default: a quarter of the run, at least 10 s
#endif
    ServerProcess::Options options;
#if defined(__SANITIZE_ADDRESS__)
    // ASan keeps freed blocks in a quarantine of 256 MB by default, so the server's RSS climbs until
    // that is full whatever the code does: on a clean run the ladder's extra idle calibrations (24
    // renders a volume instead of 9) moved the climb past the warm-up (+36 MB after it, the bound
    // 16.7). A 16 MB quarantine still catches a use after free of a recent block, and RSS then
    // reads the program's own memory; LeakSanitizer finds the leaks.
    const char* asan = std::getenv("ASAN_OPTIONS");
    options.environment.emplace_back(
        "ASAN_OPTIONS",
        std::string(asan != nullptr && *asan != 0 ? std::string(asan) + ":" : "") + "quarantine_size_mb=16");
#endif
    ServerProcess server({"--volume", "phantom:128x128x64", "--backend", "cpu"}, options);
    ASSERT_NE(server.port(), 0);
    const auto dir = std::filesystem::temp_directory_path() / ("slabcast-soak-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const std::string csv = (dir / "soak.csv").string();
    const std::string png = (dir / "soak.png").string();
    const auto result = runProgram(
        {SLABCAST_LOAD_PATH, "--port", std::to_string(server.port()), "--soak", std::to_string(seconds),
         "--width", "128", "--height", "128", "--script", "reading-room", "--soak-csv", csv, "--soak-plot",
         png, "--soak-max-slope", maxSlopeMbPerHour, "--soak-warmup", warmupS},
        std::chrono::seconds(seconds + 120));
    std::printf("%s", result.out.c_str());
    EXPECT_EQ(result.status, 0) << result.out;
    EXPECT_NE(result.out.find("lost 0, wrong (torn, mismatched, bad seq or size) 0"), std::string::npos);
    EXPECT_NE(result.out.find("torn 0"), std::string::npos);
    std::ifstream rows(csv);
    std::string line;
    int samples = -1;  // the header
    while (std::getline(rows, line)) {
        ++samples;
    }
    EXPECT_GE(samples, seconds / 2) << csv;
    if (std::system("command -v gnuplot > /dev/null 2>&1") == 0) {
        EXPECT_GT(std::filesystem::exists(png) ? std::filesystem::file_size(png) : 0u, 1000u) << png;
    }
    EXPECT_EQ(server.stop(), 0);
    std::filesystem::remove_all(dir);
}
