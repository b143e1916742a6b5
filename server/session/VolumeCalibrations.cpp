#include "session/VolumeCalibrations.hpp"

#include <algorithm>

#include "slabcast/payload/ImageDecoder.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::session {

CalibrationKey CalibrationKey::of(int volumeIndex, proto::Encoding interactiveEncoding, int jpegQuality) {
    // An h264 frame's loss is measured as it is encoded and added to its step's error in the header
    // (RenderWorker::encodeVideoJob): its steps are the lossless calibration's.
    if (interactiveEncoding == proto::Encoding::H264) {
        return {volumeIndex, 0};
    }
    return {volumeIndex,
            proto::encodingIsLossless(interactiveEncoding) ? 0 : std::clamp(jpegQuality, 1, 100)};
}

std::string CalibrationKey::label() const {
    return loss == 0 ? "lossless" : "jpeg" + std::to_string(loss);
}

VolumeCalibrations::VolumeCalibrations(const Catalog& catalog, const QualityLadder& ladder,
                                       ServerMetrics& metrics)
    : mCatalog(catalog), mLadder(ladder), mMetrics(metrics) {}

std::vector<double> VolumeCalibrations::errors(const CalibrationKey& key, bool lossy) {
    return mCalibrations[key].errors(mLadder, lossy);
}

void VolumeCalibrations::observeCodecLoss(const CalibrationKey& key, int scale, double meanErrorCounts) {
    mCalibrations[key].observeCodecLoss(scale, meanErrorCounts);
}

bool VolumeCalibrations::wantsCodecLoss(const CalibrationKey& key, int scale) {
    return key.loss != 0 && mCalibrations[key].codecLossSamples(scale) < ErrorCalibration::CODEC_LOSS_SAMPLES;
}

std::optional<int> VolumeCalibrations::nextToMeasure(const CalibrationKey& key) {
    return mCalibrations[key].nextToMeasure(mLadder);
}

void VolumeCalibrations::observe(const CalibrationKey& key, int step, const PairError& error) {
    ErrorCalibration& calibration = mCalibrations[key];
    calibration.observe(step, error);
    std::vector<int> measurements;
    for (std::size_t i = 0; i < mLadder.steps().size(); ++i) {
        measurements.push_back(calibration.samples(static_cast<int>(i)));
    }
    mMetrics.setVolumeErrors(mCatalog.entries().at(static_cast<std::size_t>(key.volumeIndex)).id, key.label(),
                             calibration.errors(mLadder, key.loss != 0), std::move(measurements));
}

std::optional<PairError> VolumeCalibrations::measureShown(const EncodedPair& shown,
                                                          const payload::StereoPair& accurate, bool mono) {
    // Decoded as the client decodes it, once a drag (here, not for every interactive pair).
    const proto::FrameHeader& h = shown.header;
    auto decode = [&](const std::vector<uint8_t>& bytes) {
        return payload::ImageDecoder::decode(bytes, h.encoding, static_cast<int>(h.width),
                                             static_cast<int>(h.height), h.bits);
    };
    auto left = decode(shown.left);
    auto right = decode(shown.right);
    if (!left || !right) {
        return std::nullopt;
    }
    const payload::StereoPair shownImages{std::move(*left), std::move(*right)};
    auto e = shownPairError(shownImages, accurate, mono);
    return e ? std::optional<PairError>(*e) : std::nullopt;
}

}  // namespace slabcast::session
