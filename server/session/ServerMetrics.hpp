#pragma once
// The server's counters and histograms, rendered as Prometheus text for /metrics. Every counter is an
// atomic, so the lws thread and the render thread update them without a lock; a scrape reads each
// atomically (the set as a whole is not one snapshot, which Prometheus does not need). The renderer's
// names (slabcast_renderer_info) are set once at start-up, under a lock.

#include <array>
#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "session/QualityLadder.hpp"
#include "slabcast/proto/MetricSpec.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::session {

class Histogram {
  public:
    static constexpr std::array<double, 12> BOUNDS_S = {0.001, 0.002, 0.005, 0.01, 0.02, 0.05,
                                                        0.1,   0.2,   0.5,   1,    2,    5};
    void observe(double seconds);
    // Appends the head, _bucket, _sum and _count lines of a Prometheus histogram.
    void write(std::string& out, const proto::MetricSpec& metric) const;
    double meanSeconds() const;

  private:
    std::array<std::atomic<uint64_t>, BOUNDS_S.size() + 1> mBuckets{};  // the last is +Inf
    std::atomic<uint64_t> mCount{0};
    std::atomic<uint64_t> mSumNs{0};
};

// One render worker's share (RenderWorker.hpp), labelled worker="N" and device="..." in /metrics.
struct WorkerMetrics {
    std::atomic<uint64_t> renders{0};
    std::atomic<uint64_t> busyNs{0};         // time spent in Renderer::render and uploads
    std::atomic<int64_t> queue{0};           // its sessions waiting for a render, at its last pick
    std::atomic<int64_t> sessions{0};        // sessions assigned to it
    std::atomic<uint64_t> residentBytes{0};  // HU bytes of the volumes its renderer holds
    std::atomic<uint64_t> failures{0};       // renders or renderer starts that failed
    std::atomic<int> up{0};                  // 1 while it renders; 0 once taken out
};

struct ServerMetrics {
    std::atomic<int64_t> sessions{0};
    std::atomic<uint64_t> sessionsTotal{0};
    std::atomic<uint64_t> commands{0};
    std::atomic<uint64_t> pairsFinal{0};
    std::atomic<uint64_t> pairsInteractive{0};
    std::atomic<uint64_t> pairsCoalesced{0};       // view commands superseded before they were rendered
    std::atomic<uint64_t> pairsReplaced{0};        // rendered pairs replaced by a newer one before sending
    std::atomic<uint64_t> pairsLinkLimited{0};     // interactive pairs made cheaper to fit a session's link
    std::atomic<uint64_t> finalsForSlowLinks{0};   // finals in a session's slow_link_encoding
    std::atomic<uint64_t> videoKeyframes{0};       // h264 IDRs made
    std::atomic<uint64_t> videoFramesReplaced{0};  // h264 frames lost before sending (0 by design)
    std::atomic<uint64_t> renders{0};
    std::atomic<uint64_t> renderShares{0};  // pairs that reused another session's render or encoding
    std::atomic<uint64_t> projectionCacheHits{0};
    std::atomic<uint64_t> idleCalibrations{0};  // idle renders that measured an unmeasured kind of step
    // The error calibration's time on the thread that did it (VolumeCalibrations): shown pairs decoded
    // and compared on an encoder thread, idle calibrations rendered, encoded, decoded and compared on
    // a render thread. Against renderSeconds' sum, what calibrating costs the pairs.
    std::atomic<uint64_t> calibrationShownNs{0};
    std::atomic<uint64_t> calibrationIdleNs{0};
    std::atomic<uint64_t> bytesSent{0};
    std::array<std::atomic<uint64_t>, static_cast<std::size_t>(proto::ErrorCode::Internal) + 1> errors{};
    std::atomic<uint64_t> renderErrors{0};
    std::atomic<uint64_t> refusedConnections{0};
    std::atomic<uint64_t> refusedFull{0};  // of those: at the session limit (answered 503)
    // The volume store (VolumeStore.hpp).
    std::atomic<uint64_t> volumeLoads{0};
    std::atomic<uint64_t> volumeLoadFailures{0};
    std::atomic<uint64_t> volumeEvictions{0};
    std::atomic<uint64_t> volumesResidentBytes{0};
    Histogram renderSeconds;
    Histogram encodeSeconds;
    // Interactive pairs by the quality ladder step that made them (QualityLadder.hpp; the last slot
    // counts fixed settings that are not on the ladder).
    static constexpr std::size_t MAX_LADDER_STEPS = QualityLadder::MAX_STEPS;
    std::array<std::atomic<uint64_t>, MAX_LADDER_STEPS + 1> interactiveBySetting{};

    // An error message sent to a client, by its code.
    void countError(proto::ErrorCode code) {
        errors[static_cast<std::size_t>(code)].fetch_add(1, std::memory_order_relaxed);
    }

    // The backend that renders (e.g. "cpu", what --backend auto chose) and the renderer's name (e.g.
    // "cpu (AVX3, 2 threads)"), for slabcast_renderer_info.
    void setRenderer(std::string backend, std::string name);
    // The ladder's step names and measured mean errors, for slabcast_interactive_pairs_total{setting}
    // and slabcast_quality_setting_ladder_error_counts{setting}; set once at start-up.
    void setQualityLadder(std::vector<std::pair<std::string, double>> namesAndErrors);
    // Each ladder step's error as the server now reports it on `volume` (a catalogue id) to sessions
    // whose interactive encoding loses `encoding` ("lossless", or "jpeg85" for JPEG at quality 85):
    // measured there, or the ladder's scaled by the measured ones (ErrorCalibration::errors), and
    // how many measurements each rests on; for slabcast_quality_setting_error_counts{setting,
    // volume,encoding}. Called whenever such a measurement comes; steps past the ladder's are dropped.
    void setVolumeErrors(const std::string& volume, const std::string& encoding,
                         std::vector<double> stepErrors, std::vector<int> measurements);

    // Makes n workers' metrics (before any worker starts; not again).
    void setWorkerCount(std::size_t n);
    std::size_t workerCount() const;
    WorkerMetrics& worker(std::size_t i) { return *mWorkers.at(i); }
    // The worker's device label (an EGL device's name, or its renderer's), once its renderer is made.
    void setWorkerDevice(std::size_t i, std::string device);

    // The metrics above, then the process's own (CPU seconds, resident memory, start time), which
    // let an operator turn pairs/s into CPU per pair.
    std::string prometheusText() const;

  private:
    void writeWorkerMetrics(std::string& out) const;
    void writeQualityMetrics(std::string& out) const;

    mutable std::mutex mRendererMutex;
    std::string mRendererBackend;
    std::string mRendererName;
    std::vector<std::unique_ptr<WorkerMetrics>> mWorkers;  // fixed once set
    std::vector<std::string> mWorkerDevices;               // under mRendererMutex
    std::vector<std::pair<std::string, double>> mLadder;
    struct VolumeErrors {
        std::vector<double> errors;
        std::vector<int> measurements;
    };
    std::map<std::pair<std::string, std::string>, VolumeErrors>
        mVolumeErrors;  // (volume, encoding), under mRendererMutex
};

}  // namespace slabcast::session
