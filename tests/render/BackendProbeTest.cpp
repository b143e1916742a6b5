// --backend auto's choice (render/BackendProbe.hpp) with fake candidates on a fake clock, so nothing
// depends on how fast this machine is: a candidate that fails the check against the reference is
// never chosen however fast it is, the fastest that passes is, one that cannot start or fails is
// reported with its error; then the real probe through the factory.
#include <gtest/gtest.h>

#include <chrono>
#include <map>

#include "render/BackendProbe.hpp"
#include "render/Backends.hpp"
#include "render/ReferenceRenderer.hpp"
#include "render/RendererFactory.hpp"

using namespace slabcast;
using render::ProbeCandidate;
using render::ProbeConfig;
using std::chrono::nanoseconds;

namespace {

struct FakeClock {
    nanoseconds now{0};
};

// How a fake renders the check views (against the reference) and the timing views (a black pair of
// the right size: the probe only times those, on the fake clock).
enum class Accuracy {
    Exact,        // the reference's pixels
    OffByOne,     // every pixel one count off: within the tolerance
    FewOutliers,  // one pixel per eye 50 counts off: under 0.1 %, within the tolerance
    Wrong,        // 1 % of the pixels 3 counts off: rejected
};

struct FakeStats {
    int renders = 0;
    int alive = 0;
};

class FakeRenderer final : public render::Renderer {
  public:
    FakeRenderer(std::string name, double msPerPair, Accuracy accuracy, FakeClock& clock, FakeStats& stats,
                 bool failTiming = false)
        : mName(std::move(name)),
          mMsPerPair(msPerPair),
          mAccuracy(accuracy),
          mClock(clock),
          mStats(stats),
          mFailTiming(failTiming) {
        ++mStats.alive;
    }
    ~FakeRenderer() override { --mStats.alive; }

    std::string name() const override { return mName; }

    proto::Result<int> addVolume(std::shared_ptr<const volume::Volume> volume) override {
        if (volume == render::probeCheckVolume()) {
            mCheckId = *mReference.addVolume(volume);
            mVolumes[mNextId] = true;
        } else {
            mVolumes[mNextId] = false;
        }
        return mNextId++;
    }

    proto::Result<payload::StereoPair> render(int volumeId, const proto::View& view,
                                              const render::RenderOptions& options,
                                              render::RenderStats* stats) override {
        ++mStats.renders;
        mClock.now += nanoseconds(static_cast<int64_t>(mMsPerPair * 1e6));
        const auto it = mVolumes.find(volumeId);
        if (it == mVolumes.end()) {
            return proto::makeError(proto::ErrorCode::UnknownVolume, "no such volume");
        }
        if (!it->second) {
            if (mFailTiming) {
                return proto::makeError(proto::ErrorCode::BackendError, "glReadPixels: GL_OUT_OF_MEMORY");
            }
            payload::GreyImage eye{view.image.width, view.image.height, view.image.bits, {}};
            eye.pixels.assign(static_cast<std::size_t>(eye.width) * eye.height, 0);
            return payload::StereoPair{eye, eye};
        }
        auto pair = mReference.render(mCheckId, view, options, stats);
        if (!pair) {
            return pair;
        }
        spoil(pair->left);
        spoil(pair->right);
        return pair;
    }

  private:
    void spoil(payload::GreyImage& image) const {
        const int one = image.bits == 16 ? 257 : 1;
        const int max = (1 << image.bits) - 1;
        auto shift = [&](uint16_t& px, int by) {
            px = static_cast<uint16_t>(px + by <= max ? px + by : px - by);
        };
        switch (mAccuracy) {
            case Accuracy::Exact:
                break;
            case Accuracy::OffByOne:
                for (auto& px : image.pixels) {
                    shift(px, one);
                }
                break;
            case Accuracy::FewOutliers:
                shift(image.pixels[image.pixels.size() / 2], 50 * one);
                break;
            case Accuracy::Wrong:
                for (std::size_t i = 0; i < image.pixels.size(); i += 100) {
                    shift(image.pixels[i], 3 * one);
                }
                break;
        }
    }

    std::string mName;
    double mMsPerPair;
    Accuracy mAccuracy;
    FakeClock& mClock;
    FakeStats& mStats;
    bool mFailTiming;
    render::ReferenceRenderer mReference{1};
    int mCheckId = -1;
    int mNextId = 0;
    std::map<int, bool> mVolumes;  // id -> is the check volume
};

class BackendProbeTest : public ::testing::Test {
  protected:
    ProbeCandidate fake(const std::string& backend, double msPerPair, Accuracy accuracy = Accuracy::Exact,
                        bool failTiming = false) {
        return {backend, [=, this] {
                    return proto::Result<std::unique_ptr<render::Renderer>>(std::make_unique<FakeRenderer>(
                        backend + " (fake)", msPerPair, accuracy, mClock, mStats, failTiming));
                }};
    }

    ProbeConfig config() {
        ProbeConfig c;
        c.clock = [this] { return mClock.now; };
        return c;
    }

    FakeClock mClock;
    FakeStats mStats;
};

}  // namespace

TEST_F(BackendProbeTest, ChoosesTheFastestThatPasses) {
    auto choice =
        render::probeBackends({fake("a", 10), fake("b", 3, Accuracy::OffByOne), fake("c", 6)}, config());
    ASSERT_TRUE(choice) << choice.error().message;
    EXPECT_EQ(choice->backend, "b");
    ASSERT_TRUE(choice->renderer);
    EXPECT_EQ(choice->renderer->name(), "b (fake)");
    ASSERT_EQ(choice->outcomes.size(), 3u);
    for (const auto& o : choice->outcomes) {
        EXPECT_TRUE(o.started && o.correct) << o.backend << ": " << o.problem;
    }
    EXPECT_DOUBLE_EQ(choice->outcomes[0].straightMs, 10);
    EXPECT_DOUBLE_EQ(choice->outcomes[0].rotatedMs, 10);
    EXPECT_DOUBLE_EQ(choice->outcomes[1].score(), 3);
    EXPECT_DOUBLE_EQ(choice->outcomes[2].score(), 6);
    // The log line names the choice and every candidate's timing.
    const std::string& s = choice->summary;
    EXPECT_EQ(s.rfind("auto: chose b (b (fake))", 0), 0u) << s;
    for (const char* part : {"a (a (fake)) 10.00 ms a pair", "b (b (fake)) 3.00 ms a pair",
                             "c (c (fake)) 6.00 ms a pair", "256x256 stereo mip, 15 planes"}) {
        EXPECT_NE(s.find(part), std::string::npos) << part << " in: " << s;
    }
    // Only the winner is left.
    EXPECT_EQ(mStats.alive, 1);
    choice->renderer.reset();
    EXPECT_EQ(mStats.alive, 0);
}

TEST_F(BackendProbeTest, TiesGoToTheFirst) {
    auto choice = render::probeBackends({fake("gl", 4), fake("cpu", 4)}, config());
    ASSERT_TRUE(choice);
    EXPECT_EQ(choice->backend, "gl");
}

TEST_F(BackendProbeTest, AWrongBackendIsNeverChosenHoweverFast) {
    auto choice = render::probeBackends({fake("fast", 0.5, Accuracy::Wrong), fake("slow", 40)}, config());
    ASSERT_TRUE(choice) << choice.error().message;
    EXPECT_EQ(choice->backend, "slow");
    const auto& wrong = choice->outcomes[0];
    EXPECT_TRUE(wrong.started);
    EXPECT_FALSE(wrong.correct);
    EXPECT_NE(wrong.problem.find("more than one count off"), std::string::npos) << wrong.problem;
    EXPECT_NE(choice->summary.find("fast (fast (fake)) rejected: differs from the reference at mip straight"),
              std::string::npos)
        << choice->summary;
    EXPECT_EQ(mStats.alive, 1);
}

TEST_F(BackendProbeTest, TheToleranceIsTheConformanceSuites) {
    // A few outliers (one pixel in 3072 an eye) and one count everywhere pass.
    auto choice = render::probeBackends({fake("outliers", 1, Accuracy::FewOutliers)}, config());
    ASSERT_TRUE(choice) << choice.error().message;
    EXPECT_EQ(choice->backend, "outliers");
    const payload::StereoPair ref = [] {
        render::ReferenceRenderer r(1);
        return *r.render(*r.addVolume(render::probeCheckVolume()), render::probeCheckViews()[0].view, {});
    }();
    payload::StereoPair shifted = ref;
    shifted.left.pixels[0] += 2;
    EXPECT_EQ(render::compareWithReference(shifted, ref), "");  // 1 pixel in 3072: under 0.1 %
    for (std::size_t i = 0; i < 4; ++i) {
        shifted.left.pixels[i * 7] = static_cast<uint16_t>(ref.left.pixels[i * 7] + 2);
    }
    EXPECT_NE(render::compareWithReference(shifted, ref).find("left eye: 0.13 %"), std::string::npos)
        << render::compareWithReference(shifted, ref);
    shifted = ref;
    shifted.right.width = 1;
    EXPECT_NE(render::compareWithReference(shifted, ref).find("right eye: 1x48"), std::string::npos)
        << render::compareWithReference(shifted, ref);
}

TEST_F(BackendProbeTest, ABackendThatCannotStartIsReportedWithItsError) {
    ProbeCandidate broken{
        "gl", [] {
            return proto::Result<std::unique_ptr<render::Renderer>>(proto::makeError(
                proto::ErrorCode::BackendError, "gl: EGL failed (eglInitialize: EGL_NOT_INITIALIZED)"));
        }};
    auto choice = render::probeBackends({broken, fake("cpu", 2)}, config());
    ASSERT_TRUE(choice) << choice.error().message;
    EXPECT_EQ(choice->backend, "cpu");
    EXPECT_FALSE(choice->outcomes[0].started);
    EXPECT_NE(choice->summary.find("gl cannot start: gl: EGL failed (eglInitialize: EGL_NOT_INITIALIZED)"),
              std::string::npos)
        << choice->summary;
    EXPECT_NE(choice->summary.find("cpu (cpu (fake)) 2.00 ms a pair"), std::string::npos) << choice->summary;
}

TEST_F(BackendProbeTest, FailuresWhileTimingOrThrowingReject) {
    ProbeCandidate throws{"throws", []() -> proto::Result<std::unique_ptr<render::Renderer>> {
                              throw std::runtime_error("tbb: no threads");
                          }};
    auto choice =
        render::probeBackends({fake("flaky", 1, Accuracy::Exact, true), throws, fake("ok", 9)}, config());
    ASSERT_TRUE(choice) << choice.error().message;
    EXPECT_EQ(choice->backend, "ok");
    EXPECT_NE(choice->summary.find("flaky (flaky (fake)) rejected: probe failed: straight: glReadPixels"),
              std::string::npos)
        << choice->summary;
    EXPECT_NE(choice->summary.find("throws cannot start: exception: tbb: no threads"), std::string::npos)
        << choice->summary;
    EXPECT_EQ(mStats.alive, 1);
}

TEST_F(BackendProbeTest, NoneUsableIsAnErrorNamingEach) {
    auto choice =
        render::probeBackends({fake("wrong", 1, Accuracy::Wrong),
                               {"gone",
                                [] {
                                    return proto::Result<std::unique_ptr<render::Renderer>>(
                                        proto::makeError(proto::ErrorCode::BackendError, "no device"));
                                }}},
                              config());
    ASSERT_FALSE(choice);
    EXPECT_EQ(choice.error().code, proto::ErrorCode::BackendError);
    EXPECT_NE(choice.error().message.find("wrong (wrong (fake)) rejected"), std::string::npos)
        << choice.error().message;
    EXPECT_NE(choice.error().message.find("gone cannot start: no device"), std::string::npos)
        << choice.error().message;
    EXPECT_FALSE(render::probeBackends({}, config()));
    EXPECT_EQ(mStats.alive, 0);
}

TEST_F(BackendProbeTest, TimingIsBoundedByPairsAndTime) {
    ProbeConfig c = config();
    const int checkRenders = static_cast<int>(render::probeCheckViews().size());
    auto choice = render::probeBackends({fake("quick", 1)}, c);
    ASSERT_TRUE(choice);
    // Per timed view: the warm-up and timedPairs pairs.
    EXPECT_EQ(mStats.renders, checkRenders + 2 * (c.warmupPairs + c.timedPairs));
    mStats.renders = 0;
    choice = render::probeBackends({fake("slow", 300)}, c);  // over maxMsPerView at once: one pair a view
    ASSERT_TRUE(choice);
    EXPECT_EQ(mStats.renders, checkRenders + 2 * (c.warmupPairs + 1));
    EXPECT_DOUBLE_EQ(choice->outcomes[0].score(), 300);
}

// The probe's inputs are what the header says.
TEST(BackendProbeInputs, AreSmallAndRealistic) {
    const auto check = render::probeCheckVolume();
    EXPECT_EQ(check->dims, glm::ivec3(24, 20, 12));
    EXPECT_EQ(render::probeCheckVolume(), check);  // made once
    const auto views = render::probeCheckViews();
    bool rotated = false, mip = false, mean = false;
    for (const auto& v : views) {
        rotated |= v.view.rotation.xDeg != 0 || v.view.rotation.yDeg != 0;
        mip |= v.view.mode == proto::ProjectionMode::Mip;
        mean |= v.view.mode == proto::ProjectionMode::Mean;
    }
    EXPECT_TRUE(rotated && mip && mean);
    const auto timing = render::probeTimingVolume();
    EXPECT_EQ(timing->dims, glm::ivec3(256, 256, 16));
    for (const auto& v : render::probeTimingViews()) {
        EXPECT_EQ(proto::slabPlanes(v.view, timing->shape()).count, 15) << v.what;
        EXPECT_EQ(v.view.image.width, 256);
        EXPECT_GT(v.view.stereo.parallaxDeg, 0);
    }
}

// The real thing: the factory probes every backend Backends.hpp marks as probed and keeps one that
// passed (which one depends on the machine: the CPU renderer where there is no GPU).
TEST(BackendProbeFactory, AutoMakesAProbedBackendAndLogsEveryCandidate) {
    std::string log;
    auto made = render::makeBackend(std::string(render::AUTO_BACKEND), "auto",
                                    [&](const std::string& line) { log += line + "\n"; });
    ASSERT_TRUE(made) << made.error().message << "\n" << log;
    std::printf("%s", log.c_str());
    bool probed = false;
    for (const render::BackendSpec& spec : render::BACKENDS) {
        if (spec.probed) {
            probed |= made->backend == spec.name;
            EXPECT_NE(log.find("; " + std::string(spec.name) + " "), std::string::npos)
                << spec.name << ": " << log;
        }
    }
    EXPECT_TRUE(probed) << made->backend;
    EXPECT_NE(log.find("auto: chose " + made->backend + " (" + made->renderer->name() + ")"),
              std::string::npos)
        << log;
    // It renders.
    auto id = made->renderer->addVolume(render::probeCheckVolume());
    ASSERT_TRUE(id);
    EXPECT_TRUE(made->renderer->render(*id, render::probeCheckViews()[0].view, {}));
}
