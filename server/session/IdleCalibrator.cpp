#include "session/IdleCalibrator.hpp"

#include <chrono>

#include "slabcast/payload/ImageDecoder.hpp"
#include "slabcast/payload/ImageEncoder.hpp"

namespace slabcast::session {

IdleCalibrator::IdleCalibrator(VolumeCalibrations& calibrations, const QualityLadder& ladder,
                               ServerMetrics& metrics, bool enabled)
    : mCalibrations(calibrations), mLadder(ladder), mMetrics(metrics), mEnabled(enabled) {}

bool IdleCalibrator::offer(const EncodeWork& work) {
    if (!mEnabled || !work.images || work.failure) {
        return false;
    }
    for (const RenderJob& job : work.jobs) {
        const StreamSettings& s = job.request.settings;
        if (job.quality != PairQuality::Final || job.request.volumeIndex < 0 ||
            !mCalibrations.nextToMeasure(
                CalibrationKey::of(job.request.volumeIndex, s.interactiveEncoding, s.jpegQuality))) {
            continue;
        }
        // h264's loss is measured per frame: its steps are calibrated lossless.
        const proto::Encoding loss =
            s.interactiveEncoding == proto::Encoding::H264 ? proto::Encoding::Raw : s.interactiveEncoding;
        mPending = FinalPair{job.request.volumeIndex, job.volume, job.request.view, loss,
                             s.jpegQuality,           work.images};
        return true;
    }
    return false;
}

std::optional<IdleCalibrator::Task> IdleCalibrator::take() {
    if (!mPending) {
        return std::nullopt;
    }
    FinalPair pair = std::move(*mPending);
    mPending.reset();
    const CalibrationKey key = CalibrationKey::of(pair.volumeIndex, pair.encoding, pair.jpegQuality);
    const std::optional<int> step = mCalibrations.nextToMeasure(key);
    if (!step) {
        return std::nullopt;
    }
    return Task{std::move(pair), key, *step};
}

std::optional<PairError> IdleCalibrator::measure(render::Renderer& renderer, int volumeId, const Task& task,
                                                 std::atomic<uint64_t>& busyNs) const {
    const FinalPair& c = task.pair;
    const render::QualitySetting& setting = mLadder.steps().at(static_cast<std::size_t>(task.step)).setting;
    const auto t0 = std::chrono::steady_clock::now();
    // Not through the projection cache: a one-off measurement must not evict the entries that the
    // sessions' window drags re-map.
    auto pair = renderer.render(volumeId, render::applySetting(c.view, setting),
                                render::renderOptions(setting, {.useProjectionCache = false}));
    busyNs += static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count());
    if (!pair) {
        return std::nullopt;
    }
    // Through the session's interactive encoding and back, as its client would show the pair.
    const bool mono = c.view.stereo.parallaxDeg == 0;
    payload::ImageEncoder encoder;
    payload::StereoPair shown;
    for (int eye = 0; eye < (mono ? 1 : 2); ++eye) {
        const payload::GreyImage& image = eye == 0 ? pair->left : pair->right;
        const int quality = c.encoding == proto::Encoding::Jpeg ? c.jpegQuality : 0;
        auto bytes = encoder.encode(image, c.encoding, quality);
        if (!bytes) {
            return std::nullopt;
        }
        auto back =
            payload::ImageDecoder::decode(bytes->bytes, c.encoding, image.width, image.height, bytes->bits);
        if (!back) {
            return std::nullopt;
        }
        (eye == 0 ? shown.left : shown.right) = std::move(*back);
    }
    auto e = shownPairError(shown, *c.accurate, mono);
    return e ? std::optional<PairError>(*e) : std::nullopt;
}

void IdleCalibrator::record(const Task& task, const PairError& error) {
    mMetrics.idleCalibrations++;
    mCalibrations.observe(task.key, task.step, error);
}

}  // namespace slabcast::session
