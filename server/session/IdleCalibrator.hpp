#pragma once
// Idle calibration, one per render worker. A kind of step no pair has measured yet on a volume (scale
// only, plane step only, both, other: ErrorCalibration::nextToMeasure) is scaled from the other
// kinds, which can be far off (s1p2 at 0.77 of its measured error when only scale steps were
// measured). So when a worker has rendered a final pair and then has nothing to render, it renders
// that view once more at the next such step, encodes it as the session's interactive pairs are, and
// measures it against the final. At most one such render a final, only while the worker is idle,
// and only until every kind of step on the ladder is measured three times on the volume, shown pairs
// included (metric idle_calibrations).
//
// Threads: offer is called by the worker's encoder thread, pending, take and record by its render
// thread, all under the RenderService's one mutex (which also guards the VolumeCalibrations they
// read and fill). measure is called by the render thread without it: it renders on the worker's
// renderer, which only that thread touches. The pending final pair is this object's; its images are
// the rendered group's, shared read-only (nobody writes them once rendered), so keeping them copies
// nothing.

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>

#include "render/Renderer.hpp"
#include "session/ErrorCalibration.hpp"
#include "session/QualityLadder.hpp"
#include "session/RenderJob.hpp"
#include "session/ServerMetrics.hpp"
#include "session/VolumeCalibrations.hpp"
#include "slabcast/payload/StereoPair.hpp"

namespace slabcast::session {

class IdleCalibrator {
  public:
    // A final pair an idle worker may measure an unmeasured kind of step against.
    struct FinalPair {
        int volumeIndex = -1;
        std::shared_ptr<const volume::Volume> volume;
        proto::View view;
        proto::Encoding encoding = proto::Encoding::Raw;  // the session's interactive encoding
        int jpegQuality = 0;
        std::shared_ptr<const payload::StereoPair> accurate;
    };
    struct Task {
        FinalPair pair;
        CalibrationKey key;
        int step = 0;
    };

    // enabled false: nothing is ever offered (only shown pairs are measured).
    IdleCalibrator(VolumeCalibrations& calibrations, const QualityLadder& ladder, ServerMetrics& metrics,
                   bool enabled);

    // Under the mutex: keeps the group's first final pair whose calibration has a step left to
    // measure, replacing an older one. True if it kept one (the render thread should look).
    bool offer(const EncodeWork& work);
    bool pending() const { return mPending.has_value(); }
    // Under the mutex: the pending pair and the step to measure on it, which is no longer pending;
    // none if its calibration has nothing left to measure.
    std::optional<Task> take();
    // Without the mutex, on the render thread: the task's step rendered on `renderer` (volumeId its
    // volume there), as the session would be shown it, against the final pair; none if the render or
    // its encoding failed. The render's time is added to busyNs.
    std::optional<PairError> measure(render::Renderer& renderer, int volumeId, const Task& task,
                                     std::atomic<uint64_t>& busyNs) const;
    // Under the mutex: the measurement goes into the calibration.
    void record(const Task& task, const PairError& error);

  private:
    VolumeCalibrations& mCalibrations;
    const QualityLadder& mLadder;
    ServerMetrics& mMetrics;
    const bool mEnabled;
    std::optional<FinalPair> mPending;  // the newest final's, until the worker is idle
};

}  // namespace slabcast::session
