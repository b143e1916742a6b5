// IdleCalibrator: which final pair it keeps, which step it asks for, and its measurement of a step
// on a renderer (the fake one of FakeRendering.hpp, whose pixels are the view's window level).

#include <gtest/gtest.h>

#include <atomic>

#include "FakeRendering.hpp"
#include "session/IdleCalibrator.hpp"

namespace slabcast::testing {
namespace {

using session::CalibrationKey;
using session::EncodeWork;
using session::IdleCalibrator;
using session::PairQuality;
using session::RenderJob;

struct Calibrator {
    session::Catalog catalog;
    session::ServerMetrics metrics;
    session::QualityLadder ladder = session::QualityLadder::builtIn();
    session::VolumeCalibrations calibrations{catalog, ladder, metrics};
    IdleCalibrator idle{calibrations, ladder, metrics, true};
    std::shared_ptr<const volume::Volume> volume{testvol::uniformVolume({8, 8, 4}, {1, 1, 1}, 100)};
    Calibrator() { catalog.add("a", "/data/a", true); }

    // A rendered group of one job of `quality` for volume 0 at window level `level`.
    EncodeWork work(PairQuality quality, double level) const {
        EncodeWork w;
        RenderJob job;
        job.quality = quality;
        job.request = ServiceHarness::request(0, level, 1);
        job.request.settings.interactiveEncoding = proto::Encoding::Raw;
        job.volume = volume;
        job.effectiveView = job.request.view;
        w.jobs.push_back(job);
        const auto image = uniformImage(job.request.view.image.width, job.request.view.image.height,
                                        static_cast<uint16_t>(level));
        w.images = std::make_shared<const payload::StereoPair>(payload::StereoPair{image, image});
        return w;
    }
};

TEST(IdleCalibratorTest, OnlyARenderedFinalPairIsKept) {
    Calibrator t;
    EXPECT_FALSE(t.idle.offer(t.work(PairQuality::Interactive, 100)));
    EncodeWork failed = t.work(PairQuality::Final, 100);
    failed.failure = proto::makeError(proto::ErrorCode::BackendError, "fake");
    EXPECT_FALSE(t.idle.offer(failed));
    EncodeWork unrendered = t.work(PairQuality::Final, 100);
    unrendered.images.reset();
    EXPECT_FALSE(t.idle.offer(unrendered));
    EXPECT_FALSE(t.idle.pending());
    EXPECT_TRUE(t.idle.offer(t.work(PairQuality::Final, 100)));
    EXPECT_TRUE(t.idle.pending());

    IdleCalibrator off{t.calibrations, t.ladder, t.metrics, false};
    EXPECT_FALSE(off.offer(t.work(PairQuality::Final, 100)));
    EXPECT_FALSE(off.pending());
}

TEST(IdleCalibratorTest, TakingTheNewestFinalAsksForTheCalibrationsNextStep) {
    Calibrator t;
    ASSERT_TRUE(t.idle.offer(t.work(PairQuality::Final, 100)));
    ASSERT_TRUE(t.idle.offer(t.work(PairQuality::Final, 120)));  // replaces the older
    const auto task = t.idle.take();
    ASSERT_TRUE(task);
    EXPECT_FALSE(t.idle.pending());
    EXPECT_EQ(task->pair.view.window.level, 120);
    EXPECT_EQ(task->key, CalibrationKey::of(0, proto::Encoding::Raw, 0));
    EXPECT_EQ(task->step, t.calibrations.nextToMeasure(task->key));
    EXPECT_FALSE(t.idle.take());  // nothing pending any more
}

TEST(IdleCalibratorTest, TheStepIsRenderedAndMeasuredAgainstTheFinal) {
    Calibrator t;
    FakeLog log;
    FakeRenderer renderer(0, log);
    const int id = renderer.addVolume(t.volume).value();
    // The accurate pair is at level 100; the fake renders the view's level: 130 is 30 counts off.
    EncodeWork final = t.work(PairQuality::Final, 100);
    ASSERT_TRUE(t.idle.offer(final));
    auto task = t.idle.take();
    ASSERT_TRUE(task);
    task->pair.view.window.level = 130;
    std::atomic<uint64_t> busyNs{0};
    const auto e = t.idle.measure(renderer, id, *task, busyNs);
    ASSERT_TRUE(e);
    EXPECT_NEAR(e->meanAbsCounts, 30, 1e-9);
    EXPECT_EQ(log.renders.size(), 1u);
    // Recorded, it is the calibration's measurement of that step.
    t.idle.record(*task, *e);
    EXPECT_EQ(t.metrics.idleCalibrations.load(), 1u);
    EXPECT_DOUBLE_EQ(t.calibrations.errors(task->key, false)[static_cast<std::size_t>(task->step)], 30);
}

TEST(IdleCalibratorTest, AFailedRenderMeasuresNothing) {
    Calibrator t;
    FakeLog log;
    log.fail = [](int, const proto::View&) -> std::optional<proto::Error> {
        return proto::makeError(proto::ErrorCode::BackendError, "fake: failed");
    };
    FakeRenderer renderer(0, log);
    const int id = renderer.addVolume(t.volume).value();
    ASSERT_TRUE(t.idle.offer(t.work(PairQuality::Final, 100)));
    const auto task = t.idle.take();
    ASSERT_TRUE(task);
    std::atomic<uint64_t> busyNs{0};
    EXPECT_FALSE(t.idle.measure(renderer, id, *task, busyNs));
}

}  // namespace
}  // namespace slabcast::testing
