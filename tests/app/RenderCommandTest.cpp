// slabcast-render as a user runs it: the files it writes match the float64 reference bit for bit
// (reference backend) and the stereo compositions are laid out as documented; bad input exits 2 with
// a message naming the field and leaves no files behind; --bench ends with a JSON line.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>

#include "RunCommand.hpp"

#include "render/ReferenceRenderer.hpp"
#include "slabcast/proto/ViewCodec.hpp"
#include "volume/VolumeLoader.hpp"

namespace fs = std::filesystem;
using namespace slabcast;

namespace {

using slabcast::testing::CommandRun;

CommandRun run(const std::string& args) {
    return slabcast::testing::runCommand(std::string(SLABCAST_RENDER_EXE) + " " + args);
}

struct Image {
    int width = 0, height = 0, channels = 0;
    std::vector<uint16_t> pixels;
};

Image readImage(const fs::path& path) {
    Image img;
    auto in = OIIO::ImageInput::open(path.string());
    if (!in) {
        ADD_FAILURE() << "cannot open " << path << ": " << OIIO::geterror();
        return img;
    }
    const auto& spec = in->spec();
    img.width = spec.width;
    img.height = spec.height;
    img.channels = spec.nchannels;
    img.pixels.resize(static_cast<std::size_t>(img.width) * img.height * img.channels);
    EXPECT_TRUE(in->read_image(0, 0, 0, img.channels, OIIO::TypeDesc::UINT16, img.pixels.data()));
    return img;
}

class RenderCommand : public ::testing::Test {
  protected:
    void SetUp() override {
        mDir = fs::temp_directory_path() / ("slabcast-render-test-" + std::to_string(::getpid()) + "-" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::create_directories(mDir);
    }
    void TearDown() override { fs::remove_all(mDir); }
    std::string path(const char* name) const { return (mDir / name).string(); }
    bool emptyDir() const { return fs::is_empty(mDir); }
    fs::path mDir;
};

const char* PHANTOM = "phantom:48x40x12";
const char* VIEW =
    R"('{"image": {"width": 40, "height": 32, "bits": 16}, "slab": {"thickness_mm": 120}, "stereo": {"parallax_deg": 3}}')";

}  // namespace

TEST_F(RenderCommand, ReferencePairMatchesTheReferenceRendererBitForBit) {
    const CommandRun r = run(std::string("--quiet --backend reference --volume ") + PHANTOM + " --view " +
                             VIEW + " --left " + path("l.png") + " --right " + path("r.png"));
    ASSERT_EQ(r.exitCode, 0) << r.output;

    auto volume = volume::loadVolume(PHANTOM);
    ASSERT_TRUE(volume);
    proto::View view = proto::View::defaults();
    ASSERT_TRUE(proto::applyViewPatchText(
        view,
        R"({"image": {"width": 40, "height": 32, "bits": 16}, "slab": {"thickness_mm": 120}, "stereo": {"parallax_deg": 3}})"));
    render::ReferenceRenderer ref;
    auto id = ref.addVolume(*volume);
    ASSERT_TRUE(id);
    auto pair = ref.render(*id, view, {});
    ASSERT_TRUE(pair);

    const Image l = readImage(path("l.png"));
    const Image rr = readImage(path("r.png"));
    ASSERT_EQ(l.width, 40);
    ASSERT_EQ(l.height, 32);
    ASSERT_EQ(l.channels, 1);
    EXPECT_EQ(l.pixels, pair->left.pixels);
    EXPECT_EQ(rr.pixels, pair->right.pixels);
    EXPECT_NE(l.pixels, rr.pixels);  // stereo: the eyes differ
}

TEST_F(RenderCommand, CompositionsAreLaidOutAsDocumented) {
    const CommandRun r = run(std::string("--quiet --backend reference --volume ") + PHANTOM + " --view " +
                             VIEW + " --left " + path("l.png") + " --right " + path("r.png") +
                             " --anaglyph " + path("a.png") + " --side-by-side " + path("s.png"));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    const Image l = readImage(path("l.png")), rr = readImage(path("r.png"));
    const Image a = readImage(path("a.png")), s = readImage(path("s.png"));
    ASSERT_EQ(a.channels, 3);
    ASSERT_EQ(s.width, 80);
    for (int v = 0; v < l.height; ++v) {
        for (int u = 0; u < l.width; ++u) {
            const std::size_t i = static_cast<std::size_t>(v) * l.width + u;
            ASSERT_EQ(a.pixels[i * 3 + 0], l.pixels[i]);   // red: left eye
            ASSERT_EQ(a.pixels[i * 3 + 1], rr.pixels[i]);  // green and blue: right eye
            ASSERT_EQ(a.pixels[i * 3 + 2], rr.pixels[i]);
            ASSERT_EQ(s.pixels[static_cast<std::size_t>(v) * 80 + u], l.pixels[i]);
            ASSERT_EQ(s.pixels[static_cast<std::size_t>(v) * 80 + 40 + u], rr.pixels[i]);
        }
    }
}

TEST_F(RenderCommand, BadInputExitsTwoNamesTheProblemAndWritesNothing) {
    struct Case {
        std::string args;
        std::string mentions;
    };
    const std::string out = " --left " + path("l.png") + " --right " + path("r.png");
    const std::vector<Case> cases = {
        {R"(--view '{"window": {"width": -1}}')",
         "view.window.width must be a number in [1e-06, 10000000] HU, got -1"},
        {R"(--view '{"mode": "brightest"}')",
         "view.mode must be one of \"mip\" \"minip\" \"mean\", got \"brightest\""},
        {R"(--view '{"image": {"bits": 12}}')", "view.image.bits must be one of 8 16, got 12"},
        {R"(--view '{"zoom": NaN}')", "not valid JSON"},
        {R"(--view '{"slab": {"thickness_mm": "thick"}}')", "view.slab.thickness_mm"},
        {R"(--view '{"slab": {"thickness_mm": 100000, "samples_per_slice": 64}}')", "at most 16384"},
        {"--view @/nonexistent/view.json", "cannot read the file"},
        {"--backend vulkan", "--backend"},
        {"--gl glx", "--gl"},
        {"--volume /nonexistent/series", "/nonexistent/series"},
        {"--no-such-option", "no-such-option"},
    };
    for (const Case& c : cases) {
        const bool ownVolume = c.args.rfind("--volume", 0) == 0;
        const CommandRun r =
            run("--quiet " + (ownVolume ? std::string() : std::string("--volume ") + PHANTOM + " ") + c.args +
                out);
        EXPECT_EQ(r.exitCode, 2) << c.args << "\n" << r.output;
        EXPECT_NE(r.output.find(c.mentions), std::string::npos) << c.args << "\n" << r.output;
        EXPECT_TRUE(emptyDir()) << c.args;
    }
    // An output folder that does not exist is found before anything is rendered.
    const CommandRun r = run(std::string("--quiet --volume ") + PHANTOM + " --left " + path("missing/l.png"));
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.output.find("does not exist"), std::string::npos) << r.output;
    // Nothing to do.
    EXPECT_EQ(run("--quiet").exitCode, 2);
}

TEST_F(RenderCommand, BenchEndsWithAJsonLine) {
    const CommandRun r = run(std::string("--quiet --backend reference --volume ") + PHANTOM +
                             R"( --view '{"image": {"width": 16, "height": 16}}' --bench --bench-pairs 3)");
    ASSERT_EQ(r.exitCode, 0) << r.output;
    const auto lastNewline = r.output.find_last_of('\n', r.output.size() - 2);
    const auto last =
        nlohmann::json::parse(r.output.substr(lastNewline == std::string::npos ? 0 : lastNewline + 1));
    EXPECT_EQ(last.at("pairs"), 3);
    EXPECT_GT(last.at("pairs_per_s").get<double>(), 0);
    EXPECT_GT(last.at("ms_per_pair").get<double>(), 0);
    EXPECT_EQ(last.at("window_only"), false);
}

TEST_F(RenderCommand, BenchViewsRendersEachViewOfTheFile) {
    {
        std::ofstream views(path("views.jsonl"));
        views << R"({"rotation": {"y_deg": 10}})"
              << "\n\n"
              << R"({"mode": "mean", "zoom": 2})"
              << "\n";
    }
    const CommandRun r = run(std::string("--quiet --backend reference --volume ") + PHANTOM +
                             R"( --view '{"image": {"width": 16, "height": 16}}' --bench-views )" +
                             path("views.jsonl") + " --bench-pairs 5");
    ASSERT_EQ(r.exitCode, 0) << r.output;
    const auto lastNewline = r.output.find_last_of('\n', r.output.size() - 2);
    const auto last =
        nlohmann::json::parse(r.output.substr(lastNewline == std::string::npos ? 0 : lastNewline + 1));
    EXPECT_EQ(last.at("views"), 2);  // the blank line is skipped
    EXPECT_EQ(last.at("pairs"), 5);  // round the two views again
    EXPECT_EQ(last.at("distinct_views_rendered"), 2);
    EXPECT_GT(last.at("pairs_per_s").get<double>(), 0);
    EXPECT_GE(last.at("cpu_ms_per_pair").get<double>(), 0);
    // A bad line is refused by number, before anything is rendered.
    {
        std::ofstream views(path("bad.jsonl"));
        views << R"({"zoom": 2})"
              << "\n"
              << R"({"zoom": -1})"
              << "\n";
    }
    const CommandRun bad = run(std::string("--quiet --backend reference --volume ") + PHANTOM +
                               " --bench-views " + path("bad.jsonl"));
    EXPECT_EQ(bad.exitCode, 2) << bad.output;
    EXPECT_NE(bad.output.find("line 2"), std::string::npos) << bad.output;
    EXPECT_NE(bad.output.find("view.zoom"), std::string::npos) << bad.output;
}
