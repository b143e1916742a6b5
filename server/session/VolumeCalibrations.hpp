#pragma once
// Each ladder step's error as measured on the served volumes (ErrorCalibration), one calibration per
// volume and interactive encoding loss, and /metrics' view of them. Measurements come from two
// places: a final pair of the view a session's last interactive pair showed (measureShown, on the
// encoder thread that encoded the final), and an idle worker's calibration render (IdleCalibrator).
//
// Not thread-safe: the RenderService holds it under its one mutex; pickJobs reads the errors, the
// encoder and render threads add measurements. measureShown is a pure function, called unlocked.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "session/Catalog.hpp"
#include "session/ErrorCalibration.hpp"
#include "session/QualityLadder.hpp"
#include "session/ServerMetrics.hpp"
#include "session/SessionRequest.hpp"
#include "slabcast/payload/StereoPair.hpp"

namespace slabcast::session {

// Which calibration a measurement or a reported error belongs to: the volume, and what the
// interactive encoding loses (0: nothing, and h264, whose loss each frame measures; else the JPEG
// quality). A JPEG'd pair's
// error holds the encoding's loss (s4r4 on a phantom drag: 1.60 counts in JPEG 85, 0.61 raw), so one
// calibration for both made a raw session report the JPEG sessions' errors.
struct CalibrationKey {
    int volumeIndex = -1;
    int loss = 0;
    auto operator<=>(const CalibrationKey&) const = default;
    static CalibrationKey of(int volumeIndex, proto::Encoding interactiveEncoding, int jpegQuality);
    // "lossless", or "jpeg" and the quality: /metrics' encoding label.
    std::string label() const;
};

class VolumeCalibrations {
  public:
    // The ladder is read at every call (it is set before the first render and constant after).
    VolumeCalibrations(const Catalog& catalog, const QualityLadder& ladder, ServerMetrics& metrics);

    // Every step's error for the key (ErrorCalibration::errors; step 0's only when lossy).
    std::vector<double> errors(const CalibrationKey& key, bool lossy);
    // The step an idle worker should measure next for the key, if any (ErrorCalibration::nextToMeasure).
    std::optional<int> nextToMeasure(const CalibrationKey& key);
    // A measured error of step on the key's volume, and its metrics.
    void observe(const CalibrationKey& key, int step, const PairError& error);
    // The key's lossy encoding lost this much on a pair sent at 1/scale of the view's size
    // (ErrorCalibration::observeCodecLoss), and whether it wants more such measurements.
    void observeCodecLoss(const CalibrationKey& key, int scale, double meanErrorCounts);
    bool wantsCodecLoss(const CalibrationKey& key, int scale);

    // A shown interactive pair decoded as its client decodes it, against the final pair of the same
    // view; none if it does not decode or cannot be compared.
    static std::optional<PairError> measureShown(const EncodedPair& shown,
                                                 const payload::StereoPair& accurate, bool mono);

  private:
    const Catalog& mCatalog;
    const QualityLadder& mLadder;
    ServerMetrics& mMetrics;
    std::map<CalibrationKey, ErrorCalibration> mCalibrations;
};

}  // namespace slabcast::session
