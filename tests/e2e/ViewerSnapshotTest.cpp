// slabcast-view --snapshot against a real slabcast-server on 127.0.0.1: the PNGs it saves are the
// pair slabcast-render makes for the same view, bit for bit for every lossless encoding and within a
// stated tolerance for JPEG; a refused token and an unknown volume end it with exit 1 and a sentence.

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ServerProcess.hpp"
#include "slabcast/payload/ImageDecoder.hpp"

namespace slabcast::testing {
namespace {

namespace fs = std::filesystem;

constexpr const char* PHANTOM = "phantom:64x64x16";
constexpr const char* TOKEN = "e2e-token";
// A view with disparity, rotation and an odd size so that eyes, rows and columns cannot be confused.
constexpr const char* VIEW =
    R"({"image":{"width":60,"height":44},"window":{"level":-200,"width":900},)"
    R"("slab":{"thickness_mm":20},"rotation":{"y_deg":12},"stereo":{"parallax_deg":3}})";

std::vector<uint8_t> readFile(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

payload::GreyImage readPng(const fs::path& path, int width, int height, int bits) {
    const auto bytes = readFile(path);
    auto image = payload::ImageDecoder::decode(bytes, proto::Encoding::Png, width, height, bits);
    EXPECT_TRUE(image.hasValue()) << path << ": " << (image ? "" : image.error().message);
    return image ? image.value() : payload::GreyImage{};
}

// Runs a program with stderr folded into stdout.
ProgramResult run(std::vector<std::string> args, std::chrono::seconds timeout = std::chrono::seconds(60)) {
    args.insert(args.begin(), {"/bin/sh", "-c", "exec \"$@\" 2>&1", "sh"});
    return runProgram(args, timeout);
}

class ViewerSnapshotTest : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        sServer = new ServerProcess({"--volume", PHANTOM, "--backend", "reference", "--token", TOKEN});
    }
    static void TearDownTestSuite() {
        delete sServer;
        sServer = nullptr;
    }
    void SetUp() override {
        ASSERT_NE(sServer->port(), 0) << "slabcast-server did not become ready";
        mDir = fs::temp_directory_path() / ("slabcast-view-test-" + std::to_string(::getpid()) + "-" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(mDir);
        fs::create_directories(mDir);
    }
    void TearDown() override { fs::remove_all(mDir); }

    std::string url() const { return "ws://127.0.0.1:" + std::to_string(sServer->port()); }

    ProgramResult snapshot(const std::vector<std::string>& extra) {
        std::vector<std::string> args{SLABCAST_VIEW_PATH,       url(),       "--snapshot",
                                      (mDir / "snap").string(), "--timeout", "45"};
        args.insert(args.end(), extra.begin(), extra.end());
        return run(args);
    }

    // slabcast-render's pair for VIEW (the float64 reference, what the server's reference backend sends).
    std::pair<payload::GreyImage, payload::GreyImage> expected(int bits = 8) {
        std::string view = VIEW;
        if (bits == 16) {
            view = R"({"image":{"width":60,"height":44,"bits":16},"window":{"level":-200,"width":900},)"
                   R"("slab":{"thickness_mm":20},"rotation":{"y_deg":12},"stereo":{"parallax_deg":3}})";
        }
        const auto r = run({SLABCAST_RENDER_PATH, "--backend", "reference", "--volume", PHANTOM, "--view",
                            view, "--left", (mDir / "ref-left.png").string(), "--right",
                            (mDir / "ref-right.png").string(), "--quiet"});
        EXPECT_EQ(r.status, 0) << r.out;
        return {readPng(mDir / "ref-left.png", 60, 44, bits), readPng(mDir / "ref-right.png", 60, 44, bits)};
    }

    static ServerProcess* sServer;
    fs::path mDir;
};

ServerProcess* ViewerSnapshotTest::sServer = nullptr;

TEST_F(ViewerSnapshotTest, LosslessEncodingsAreBitIdenticalToSlabcastRender) {
    const auto [left, right] = expected();
    ASSERT_FALSE(left.pixels.empty());
    ASSERT_NE(left.pixels, right.pixels)
        << "the view must have disparity for this test to tell the eyes apart";
    for (const std::string encoding : {"raw", "zstd", "zstd_delta", "png"}) {
        SCOPED_TRACE(encoding);
        fs::remove_all(mDir / "snap");
        const auto r = snapshot({"--token", TOKEN, "--view", VIEW, "--encoding", encoding});
        ASSERT_EQ(r.status, 0) << r.out;
        EXPECT_NE(r.out.find("encoding=" + encoding), std::string::npos) << r.out;
        EXPECT_EQ(readPng(mDir / "snap" / "pair-0001-left.png", 60, 44, 8).pixels, left.pixels);
        EXPECT_EQ(readPng(mDir / "snap" / "pair-0001-right.png", 60, 44, 8).pixels, right.pixels);
    }
}

TEST_F(ViewerSnapshotTest, SixteenBitPairsKeepTheirDepth) {
    const auto [left, right] = expected(16);
    const std::string view16 =
        R"({"image":{"width":60,"height":44,"bits":16},"window":{"level":-200,"width":900},)"
        R"("slab":{"thickness_mm":20},"rotation":{"y_deg":12},"stereo":{"parallax_deg":3}})";
    const auto r = snapshot({"--token", TOKEN, "--view", view16, "--encoding", "zstd_delta"});
    ASSERT_EQ(r.status, 0) << r.out;
    EXPECT_EQ(readPng(mDir / "snap" / "pair-0001-left.png", 60, 44, 16).pixels, left.pixels);
    EXPECT_EQ(readPng(mDir / "snap" / "pair-0001-right.png", 60, 44, 16).pixels, right.pixels);
}

TEST_F(ViewerSnapshotTest, JpegIsCloseToSlabcastRender) {
    const auto [left, right] = expected();
    const auto r = snapshot({"--token", TOKEN, "--view", VIEW, "--encoding", "jpeg", "--jpeg-quality", "95"});
    ASSERT_EQ(r.status, 0) << r.out;
    const auto gotLeft = readPng(mDir / "snap" / "pair-0001-left.png", 60, 44, 8);
    ASSERT_EQ(gotLeft.pixels.size(), left.pixels.size());
    // Quality 95 on a smooth 8-bit image: mean error well under 2 grey levels.
    double sum = 0;
    for (std::size_t i = 0; i < left.pixels.size(); ++i) {
        sum += std::abs(static_cast<int>(gotLeft.pixels[i]) - static_cast<int>(left.pixels[i]));
    }
    EXPECT_LT(sum / static_cast<double>(left.pixels.size()), 2.0);
}

TEST_F(ViewerSnapshotTest, CountSavesOnePairPerViewThenRepeatsTheLast) {
    const auto r = snapshot({"--token", TOKEN, "--view", VIEW, "--view", R"({"window":{"level":300}})",
                             "--count", "3", "--encoding", "raw"});
    ASSERT_EQ(r.status, 0) << r.out;
    const auto first = readPng(mDir / "snap" / "pair-0001-left.png", 60, 44, 8);
    const auto second = readPng(mDir / "snap" / "pair-0002-left.png", 60, 44, 8);
    const auto third = readPng(mDir / "snap" / "pair-0003-left.png", 60, 44, 8);
    EXPECT_NE(first.pixels, second.pixels) << "the second view changes the window";
    EXPECT_EQ(second.pixels, third.pixels);
}

TEST_F(ViewerSnapshotTest, RefusedTokenSaysSo) {
    const auto r = snapshot({"--token", "wrong"});
    EXPECT_EQ(r.status, 1) << r.out;
    EXPECT_NE(r.out.find("refused the connection"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("token"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(mDir / "snap" / "pair-0001-left.png"));
}

// --volume goes into the URL (/stream?volume=ID, for routers), so a server without that volume
// refuses the handshake with 404 before any hello: the viewer says which volume and what to do.
TEST_F(ViewerSnapshotTest, UnknownVolumeIsRefusedAndSaysSo) {
    const auto r = snapshot({"--token", TOKEN, "--volume", "no-such-volume"});
    EXPECT_EQ(r.status, 1) << r.out;
    EXPECT_NE(r.out.find("does not hold volume no-such-volume"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("HTTP 404"), std::string::npos) << r.out;
}

TEST_F(ViewerSnapshotTest, BadCommandLinesExitTwo) {
    EXPECT_EQ(run({SLABCAST_VIEW_PATH, "http://127.0.0.1:1", "--snapshot", mDir.string()}).status, 2);
    EXPECT_EQ(
        run({SLABCAST_VIEW_PATH, url(), "--snapshot", mDir.string(), "--view", R"({"zoom":-1})"}).status, 2);
    const auto help = run({SLABCAST_VIEW_PATH, "--help"});
    EXPECT_EQ(help.status, 0);
    EXPECT_NE(help.out.find("shift + wheel"), std::string::npos) << help.out;
}

}  // namespace
}  // namespace slabcast::testing
