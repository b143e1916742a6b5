// slabcast-bench as a user runs it, in its --quick mode (the same code path on small sizes): each
// sub-command exits 0 and writes the JSON, CSV and PNG it claims, with the content it claims -- the
// quality table's settings each with error and speed, the accurate setting within a count of the
// reference, a measured front; the paper's rows beside the paper's numbers and the pre-render
// figure; the scale sweeps with fitted exponents. Plus the bench's parts: ImageError against known
// differences, the Pareto front.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "RunCommand.hpp"

#include "ParetoFront.hpp"
#include "render/ImageError.hpp"

namespace fs = std::filesystem;
using namespace slabcast;
using nlohmann::json;

namespace {

using slabcast::testing::CommandRun;

CommandRun run(const std::string& args) {
    return slabcast::testing::runCommand(std::string(SLABCAST_BENCH_EXE) + " " + args);
}

fs::path freshDir(const std::string& name) {
    const fs::path d =
        fs::temp_directory_path() / ("slabcast-bench-test-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(d);
    return d;
}

bool isPng(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::array<char, 8> magic{};
    in.read(magic.data(), magic.size());
    return in && std::string(magic.data() + 1, 3) == "PNG" && fs::file_size(p) > 1000;
}

json readJson(const fs::path& p) {
    std::ifstream in(p);
    return json::parse(in);
}

// `slabcast-bench <command> <args> --out DIR` into a fresh folder, which must exit 0 and print
// `says`: the folder and the <command>.json written there (null after a test failure).
struct BenchRun {
    fs::path out;
    json doc;
};
BenchRun runInto(const std::string& command, const std::string& args, const std::string& says) {
    BenchRun b{freshDir(command), nullptr};
    const auto r = run(command + " " + args + " --out " + b.out.string());
    if (r.exitCode != 0 || r.output.find(says) == std::string::npos) {
        ADD_FAILURE() << command << " exited " << r.exitCode << " without \"" << says << "\":\n" << r.output;
        return b;
    }
    b.doc = readJson(b.out / (command + ".json"));
    return b;
}

std::size_t lines(const fs::path& p) {
    std::ifstream in(p);
    std::size_t n = 0;
    for (std::string line; std::getline(in, line);) {
        n += line.empty() ? 0 : 1;
    }
    return n;
}

payload::GreyImage flat(int w, int h, uint16_t v, int bits = 8) {
    payload::GreyImage img;
    img.width = w;
    img.height = h;
    img.bits = bits;
    img.pixels.assign(static_cast<std::size_t>(w) * h, v);
    return img;
}

TEST(ImageError, IdenticalImagesHaveNoError) {
    auto e = quality::compareToReference(flat(32, 32, 100), flat(32, 32, 100));
    ASSERT_TRUE(e.hasValue()) << e.error().message;
    EXPECT_EQ(e->maxCounts, 0);
    EXPECT_EQ(e->meanAbsCounts, 0);
    EXPECT_EQ(quality::reportedPsnr(e->psnrDb), 99);
    EXPECT_NEAR(e->ssim, 1.0, 1e-9);
    EXPECT_EQ(e->shareOver1, 0);
}

TEST(ImageError, KnownDifferencesAreMeasuredInCounts) {
    // Half the pixels 2 counts off, half exact: mean 1, max 2, RMSE sqrt(2), half the pixels over 1.
    payload::GreyImage a = flat(32, 32, 100), b = flat(32, 32, 100);
    for (std::size_t i = 0; i < a.pixels.size(); i += 2) {
        a.pixels[i] = 102;
    }
    auto e = quality::compareToReference(a, b);
    ASSERT_TRUE(e.hasValue());
    EXPECT_NEAR(e->maxCounts, 2, 1e-6);
    EXPECT_NEAR(e->meanAbsCounts, 1, 1e-6);
    EXPECT_NEAR(e->rmseCounts, std::sqrt(2.0), 1e-6);
    EXPECT_NEAR(e->psnrDb, 20 * std::log10(255 / std::sqrt(2.0)), 1e-6);
    EXPECT_NEAR(e->shareOver1, 0.5, 1e-9);
    EXPECT_LT(e->ssim, 1.0);
    // 16-bit images are compared in 8-bit counts: 257 16-bit counts are one.
    auto e16 = quality::compareToReference(flat(8, 8, 257 * 50, 16), flat(8, 8, 257 * 49, 16));
    ASSERT_TRUE(e16.hasValue());
    EXPECT_NEAR(e16->meanAbsCounts, 1, 1e-6);
    EXPECT_EQ(e16->shareOver1, 0);
}

TEST(ImageError, ASmallerImageIsUpscaledFirst) {
    auto e = quality::compareToReference(flat(16, 16, 80), flat(64, 64, 80));
    ASSERT_TRUE(e.hasValue());
    EXPECT_EQ(e->pixels, 64u * 64u);
    EXPECT_NEAR(e->maxCounts, 0, 1e-6);
}

TEST(ParetoFront, KeepsOnlyPointsNoOtherBeatsOnBothAxes) {
    const std::vector<bench::TradePoint> points = {{1, 0}, {3, 1}, {2, 2}, {3, 1}, {5, 4}, {4, 5}};
    const std::vector<bool> want = {true, true, false, true, true, false};
    EXPECT_EQ(bench::paretoFront(points), want);
}

// Three costs (less is better on each: -speed, error, bytes): a point off the speed-error front stays
// on when it is the smallest; one beaten on all three, or equal on two and worse on one, goes.
TEST(ParetoFront, OfCostsKeepsPointsNoOtherBeatsOnEveryAxis) {
    const std::vector<std::vector<double>> costs = {
        {-1, 0, 100},  // exact and big
        {-3, 1, 100},  // fast
        {-2, 2, 100},  // beaten by the fast one on speed and error, equal in bytes
        {-2, 2, 10},   // the same speed and error, but small
        {-3, 1, 100},  // a tie with the fast one
        {-1, 1, 100},  // beaten by the first on error, equal on the rest
        {-1, 3, 200},  // beaten everywhere
    };
    const std::vector<bool> want = {true, true, false, true, true, false, false};
    EXPECT_EQ(bench::paretoFrontOfCosts(costs), want);
    // Two axes give the 2-D front.
    const std::vector<std::vector<double>> flat = {{-1, 0}, {-3, 1}, {-2, 2}, {-3, 1}, {-5, 4}, {-4, 5}};
    EXPECT_EQ(bench::paretoFrontOfCosts(flat), (std::vector<bool>{true, true, false, true, true, false}));
}

TEST(BenchCommand, QualityQuickWritesItsTableJsonCsvAndPlot) {
    const auto [out, q] =
        runInto("quality", "--quick --backend cpu --backend gl --backend gl/u8_windowed", "| cpu ");
    ASSERT_FALSE(q.is_null());
    std::map<std::string, int> perVariant;
    std::map<std::string, int> videoRows;
    int front = 0;
    for (const json& s : q.at("settings")) {
        perVariant[s.at("variant")]++;
        // Bytes a pair: raw, both eyes at the size sent; JPEG and h264 as measured.
        const double bytes = s.at("bytes_per_pair").get<double>();
        EXPECT_GT(bytes, 0) << s.dump();
        EXPECT_NEAR(s.at("kbps_at_30").get<double>(), bytes * 8 * 30 / 1000, 1e-6);
        const std::string encoding = s.at("encoding");
        if (encoding == "raw") {
            // A refined setting renders the full size; a scaled one 1/scale a side (--quick: 48).
            const int scale = s.at("scale").get<int>();
            const int side = s.at("refine_counts").get<int>() > 0 && scale > 1 ? 48 : 48 / scale;
            EXPECT_EQ(bytes, 2.0 * side * side * s.at("bits").get<int>() / 8) << s.at("setting");
        } else {
            EXPECT_LT(bytes, 2.0 * 48 * 48) << s.at("setting");
            EXPECT_GT(s.at("encode_ms_per_pair").get<double>(), 0) << s.at("setting");
            EXPECT_GT(s.at("decode_ms_per_pair").get<double>(), 0) << s.at("setting");
        }
        if (encoding == "h264") {
            videoRows[s.at("variant")]++;
            EXPECT_GT(s.at("video_kbps").get<int>(), 0);
            EXPECT_EQ(s.at("drag").at("frames").get<int>(), 6);  // --quick's drag
            EXPECT_GE(s.at("max_bytes_per_pair").get<double>(), bytes);
        }
        const json& e = s.at("error");
        for (const char* k :
             {"max_counts", "mean_abs_counts", "rmse_counts", "psnr_db", "ssim", "share_over_1_count"}) {
            ASSERT_TRUE(e.at(k).is_number()) << k;
            EXPECT_TRUE(std::isfinite(e.at(k).get<double>())) << k;
        }
        EXPECT_GT(s.at("pairs_per_s_n45").get<double>(), 0) << s.dump();
        EXPECT_GT(s.at("speedup").get<double>(), 0);
        EXPECT_EQ(s.at("cells").size(), 12u);  // 3 windows x N 9, 45 x straight, rotated
        EXPECT_EQ(s.at("speeds").size(), 4u);
        if (s.at("accurate").get<bool>()) {
            EXPECT_LE(e.at("max_counts").get<double>(), 1.0) << s.at("variant");
            EXPECT_NEAR(s.at("speedup").get<double>(), 1.0, 1e-9);
        }
        front += s.at("on_front").get<bool>() ? 1 : 0;
    }
    EXPECT_GE(perVariant["cpu"], 12);
    EXPECT_GE(perVariant["gl"], 12);
    EXPECT_GE(perVariant["gl/u8_windowed"], 1);
    EXPECT_GE(front, 2);
    EXPECT_EQ(lines(out / "quality.csv"), 1 + 12 * q.at("settings").size());
    EXPECT_TRUE(isPng(out / "quality.png"));
    EXPECT_TRUE(isPng(out / "quality-bitrate.png"));
    // Each backend's accurate renderer streams its h264 rows; a knob variant has none.
    EXPECT_GE(videoRows["cpu"], 3);
    EXPECT_GE(videoRows["gl"], 3);
    EXPECT_EQ(videoRows["gl/u8_windowed"], 0);
    fs::remove_all(out);
}

// --settings measures the named settings (any the table could print, not only its default list)
// beside the accurate one, and refuses a name that is no setting.
TEST(BenchCommand, QualitySettingsMeasuresOnlyTheNamedOnesBesideTheAccurate) {
    const fs::path out = freshDir("settings");
    const auto r =
        run("quality --quick --backend cpu --backend gl --settings s4r24,s2p1k-jpeg90,s1p2,s1p1-h264-1000 "
            "--out " +
            out.string());
    ASSERT_EQ(r.exitCode, 0) << r.output;
    std::multiset<std::string> rows;
    const json quality = readJson(out / "quality.json");
    for (const auto& row : quality.at("settings")) {
        rows.insert(row.at("variant").get<std::string>() + " " + row.at("setting").get<std::string>());
    }
    // gl renders refined and knot settings accurately, so it measures only what it has.
    const std::multiset<std::string> expected = {"cpu s1p1", "cpu s4r24",          "cpu s2p1k-jpeg90",
                                                 "cpu s1p2", "cpu s1p1-h264-1000", "gl s1p1",
                                                 "gl s1p2",  "gl s1p1-h264-1000"};
    EXPECT_EQ(rows, expected) << r.output;
    for (const char* bad :
         {"s3p1", "s4r24x", "s1p1-jpeg0", "s1p1-jpeg101", "s1p1-jpeg085", "s1p1-jpeg", "s1p1-jpeg-5",
          "s1p1-8bit", "fast", "s1p1-h264", "s1p1-h264-", "s1p1-h264-0", "s1p1-h264-49", "s1p1-h264-01000",
          "s1p1-h264-1000x", "s1p1-h264-100001", "s1p1-h2641000", "s1p1-h264-+1000"}) {
        const auto b = run(std::string("quality --quick --backend cpu --settings ") + bad + " --out " +
                           freshDir("settings-bad").string());
        EXPECT_EQ(b.exitCode, 2) << bad << ": " << b.output;
        EXPECT_NE(b.output.find("is no setting"), std::string::npos) << b.output;
    }
}

TEST(BenchCommand, PaperQuickWritesBothTablesAndThePrerenderFigure) {
    const auto [out, p] = runInto("paper", "--quick --backend cpu", "paper GPU");
    ASSERT_FALSE(p.is_null());
    ASSERT_EQ(p.at("backends").size(), 1u);
    const json& b = p.at("backends")[0];
    EXPECT_EQ(b.at("tables").at("rows").size(), 8u);
    for (const json& row : b.at("tables").at("rows")) {
        EXPECT_GT(row.at("mip").get<double>(), 0);
        EXPECT_GT(row.at("mip_rotated").get<double>(), 0);
        EXPECT_GT(row.at("paper_gpu").get<double>(), 0);
    }
    EXPECT_EQ(b.at("prerender").at("sizes").size(), 6u);
    EXPECT_GT(b.at("prerender").at("seconds").get<double>(), 0);
    EXPECT_EQ(lines(out / "paper.csv"), 1u + 8u);
    EXPECT_TRUE(isPng(out / "table1.png"));
    fs::remove_all(out);
}

TEST(BenchCommand, ScaleQuickFitsAnExponentPerSweep) {
    const auto [out, s] = runInto("scale", "--quick --backend cpu", "fitted exponent");
    ASSERT_FALSE(s.is_null());
    const json& b = s.at("backends").at(0);
    for (const char* sweep : {"planes", "image", "volume"}) {
        EXPECT_GE(b.at(sweep).at("points").size(), 2u) << sweep;
        EXPECT_TRUE(std::isfinite(b.at(sweep).at("exponent").get<double>())) << sweep;
    }
    EXPECT_TRUE(isPng(out / "scale.png"));
    fs::remove_all(out);
}

TEST(BenchCommand, EncodeMeasuresEveryEncodingAtBothDepthsAndViews) {
    const auto r = run("encode --volume phantom:32x32x8 --backend cpu --repeat 1 --levels 1,3");
    ASSERT_EQ(r.exitCode, 0) << r.output;
    const std::string last = r.output.substr(r.output.rfind('['));
    const json rows = json::parse(last);
    std::set<std::string> seen;
    for (const auto& row : rows) {
        const std::string encoding = row.at("encoding").get<std::string>();
        seen.insert(row.at("view").get<std::string>() + "/" + encoding + "/" +
                    std::to_string(row.at("level").get<int>()) + "/" +
                    std::to_string(row.at("bits").get<int>()));
        EXPECT_GT(row.at("bytes_per_eye").get<double>(), 0) << row.dump();
        EXPECT_GT(row.at("ratio").get<double>(), 0) << row.dump();
        EXPECT_GE(row.at("encode_ms_per_pair").get<double>(), 0) << row.dump();
        // The bench fails the run on a lossless row that does not round-trip; the field says so too.
        if (encoding != "jpeg") {
            EXPECT_TRUE(row.at("lossless").get<bool>()) << row.dump();
        }
    }
    for (const char* e : {"straight/raw/0/8", "straight/zstd_delta/1/8", "straight/zstd_delta/-2/8",
                          "rotated/zstd_delta/3/16", "straight/zstd/3/8", "rotated/png/0/16",
                          "straight/jpeg_ls/0/8", "rotated/jpeg_ls/0/16", "rotated/jpeg/85/8"}) {
        EXPECT_TRUE(seen.count(e)) << e << " missing from " << last;
    }
    EXPECT_EQ(rows.size(), 2u * 2u * (1 + 2 * 2 + 1 + 1 + 1 + 3))
        << "2 views x 2 depths x (raw, zstd and zstd_delta at 2 levels, the server's zstd_delta, PNG, "
           "JPEG-LS, "
           "JPEG at 3 qualities)";
}

TEST(BenchCommand, RenderIsSlabcastRendersBench) {
    const auto r = run("render --volume phantom:32x32x8 --backend cpu --bench-seconds 0.2 --quiet");
    ASSERT_EQ(r.exitCode, 0) << r.output;
    std::string out = r.output;
    while (!out.empty() && out.back() == '\n') {
        out.pop_back();
    }
    const json last = json::parse(out.substr(out.rfind('\n') + 1));  // --bench's last line
    EXPECT_GT(last.at("pairs_per_s").get<double>(), 0) << r.output;
    EXPECT_GT(last.at("ms_per_pair").get<double>(), 0);
    EXPECT_NE(run("render --volume phantom:32x32x8 --zoom-typo 3").exitCode, 0)
        << "its options are slabcast-render's";
}

TEST(BenchCommand, BadInputExits2WithAMessage) {
    auto r = run("quality --quick --volume /nonexistent/volume.nrrd --out " + freshDir("bad").string());
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.output.find("/nonexistent/volume.nrrd"), std::string::npos) << r.output;
    r = run("quality --quick --backend gl/sharpest --out " + freshDir("bad2").string());
    EXPECT_NE(r.exitCode, 0);
    EXPECT_NE(r.output.find("sharpest"), std::string::npos) << r.output;
}

}  // namespace
