#pragma once
// One render worker: a render thread that owns its Renderer with the volumes resident in it, and an
// encoder thread that encodes what the render thread made and fills the sessions' outboxes.
//
// The render thread makes the renderer (a GL context is bound to the thread that made it, so the
// renderer is created, used and destroyed on that thread only), picks its sessions' jobs
// (SessionSlots::pickJobs), renders one group at a time and hands it to the encoder thread: one
// group at a time between them, so encoding overlaps the next render and nothing queues (the render
// thread waits for the encoder rather than queue a second group). When it has nothing to render it
// may measure an idle calibration (IdleCalibrator).
//
// Residency: the worker makes a volume resident in its renderer when one of its sessions first
// needs it, and drops its copies of volumes the store has evicted by making its renderer again with
// the volumes it keeps (the Renderer interface has no removeVolume).
//
// Failures: a render that fails with backend_error is tried once more on another worker before its
// session gets the error (so a bad device costs no client an error, and a bad request is not retried
// forever); MAX_CONSECUTIVE_FAILURES such renders in a row, or a renderer that cannot be made again,
// take the worker out (WorkerPlacement::takeOut) and its sessions move. A render that fails because
// the context is lost (GL_CONTEXT_LOST, EGL_CONTEXT_LOST) makes the worker make its renderer again at
// once, with its volumes re-uploaded; its sessions are tried once more, on another worker or on the
// new renderer. An encoding that fails is an error for the sessions that wanted that encoding only;
// sessions of the same render with another get pairs. A worker taken out still encodes and delivers
// the group it had rendered.
//
// Locks: everything the worker shares (Context: the slots, the placement, the calibrations, the
// running flag, and this worker's hand-over slot and pending idle calibration) is guarded by the
// RenderService's one mutex, which both threads hold except while they render, upload or encode.
// The store's mutex is only ever taken after it (or alone); the pair cache's alone. `wake` is called
// whenever a session has something to take (it is lws_cancel_service).

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "render/Renderer.hpp"
#include "session/EncodedPairCache.hpp"
#include "session/FaultInjection.hpp"
#include "session/IdleCalibrator.hpp"
#include "session/QualityLadder.hpp"
#include "session/RenderJob.hpp"
#include "session/ServerMetrics.hpp"
#include "session/SessionSlots.hpp"
#include "session/VolumeCalibrations.hpp"
#include "session/VolumeStore.hpp"
#include "session/WorkerPlacement.hpp"
#include "slabcast/payload/ImageEncoder.hpp"

namespace slabcast::session {

// Makes worker `worker`'s renderer; called on that worker's render thread (at start, and again when
// the worker drops evicted volumes or its context was lost).
using RendererMaker = std::function<proto::Result<std::unique_ptr<render::Renderer>>(int worker)>;

class RenderWorker {
  public:
    // A worker is taken out after this many renders in a row failed with backend_error.
    static constexpr int MAX_CONSECUTIVE_FAILURES = 3;

    // What the workers share, owned by the RenderService. Under `mutex`: running, slots, placement,
    // calibrations. The store, the cache and the metrics lock themselves; the ladder is constant
    // once the first renderer is made; warn and wake are set before any worker starts.
    struct Context {
        std::mutex& mutex;
        const bool& running;
        SessionSlots& slots;
        WorkerPlacement& placement;
        VolumeCalibrations& calibrations;
        const QualityLadder& ladder;
        VolumeStore& store;
        EncodedPairCache& cache;
        ServerMetrics& metrics;
        const RendererMaker& makeRenderer;
        FaultInjection* faults = nullptr;  // faults made on purpose (tests); null: none
        bool idleCalibration = true;
        const std::function<void(const std::string&)>& warn;  // may be empty
        const std::function<void()>& wake;                    // may be empty; called without the mutex
        // Under the mutex: every worker's render thread (outboxes or volumes changed); every
        // condition of every worker (a worker taken out); worker i's render thread.
        std::function<void()> notifyRenderers;
        std::function<void()> notifyWorkers;
        std::function<void(int)> wakeRenderer;
    };

    // `context` outlives the worker; the metrics of worker `index` exist (ServerMetrics::setWorkerCount).
    RenderWorker(int index, Context& context);
    ~RenderWorker();
    RenderWorker(const RenderWorker&) = delete;
    RenderWorker& operator=(const RenderWorker&) = delete;

    // Starts the render thread, which makes the renderer, calls onUp under the mutex and brings the
    // worker up; then starts the encoder thread. Returns the renderer's name, or why it could not
    // be made (the render thread has then ended). Called by one thread, once.
    proto::Result<std::string> start(const std::function<void()>& onUp);
    // Once running is false and notifyAll has been called: waits for both threads.
    void join();
    void notifyAll();     // its render thread and encoder thread, whatever they wait for
    void wakeRenderer();  // its render thread
    int index() const { return mIndex; }

  private:
    using Clock = std::chrono::steady_clock;

    void renderLoop();
    // Without the mutex: one render for the group, unless every encoding it needs is in the cache.
    EncodeWork renderGroup(std::vector<RenderJob> jobs);
    // Under the mutex (released while it makes the renderer again): a failed render's consequences.
    // False if no job is left to hand to the encoder.
    bool afterRender(EncodeWork& work, std::unique_lock<std::mutex>& lock);
    // Under the mutex (released while it renders): the pending idle calibration, if it has a step to measure.
    void calibrateIdle(std::unique_lock<std::mutex>& lock);
    // Under the mutex: takes the worker out and moves its sessions; true if some session got an error.
    bool takeOutLocked(const std::string& why);

    void encodeLoop();
    // Without the mutex: the shown interactive pairs measured against the group's final.
    std::vector<std::pair<CalibrationKey, std::pair<int, PairError>>> measureShown(
        const std::vector<SessionSlots::ShownInteractive>& shown, const EncodeWork& work) const;
    // Without the mutex: every encoding the group needs that it does not have; the failures by encode key.
    std::map<std::string, proto::Error> encodeGroup(EncodeWork& work, payload::ImageEncoder& encoder);
    proto::Result<std::shared_ptr<EncodedPair>> encodeJob(const RenderJob& job, const EncodeWork& work,
                                                          payload::ImageEncoder& encoder);
    // An h264 job's pair as the next frame of its session's stream (never cached: no other session
    // may be sent it).
    proto::Result<std::shared_ptr<EncodedPair>> encodeVideoJob(const RenderJob& job, const EncodeWork& work);
    // Without the mutex: a JPEG job's loss, when its calibration wants it (RenderJob::measureCodecLoss):
    // the pair decoded against the images it was encoded from, kept for encodeLoop to hand to the
    // calibrations under the mutex; the header reports at least that loss.
    void measureCodecLoss(const RenderJob& job, const EncodeWork& work, EncodedPair& pair);
    // The header of a pair encoded from the work's images.
    void fillHeader(const RenderJob& job, const EncodeWork& work, int bits,
                    std::chrono::steady_clock::duration encodeDt, EncodedPair& pair);

    // Render thread: the renderer's id for the volume, uploading it first if need be.
    proto::Result<int> residentId(int volumeIndex, const std::shared_ptr<const volume::Volume>& v);
    // Render thread: makes the renderer again without the volumes the store has evicted. False if the
    // renderer could not be made (the worker is then taken out).
    bool dropEvicted();
    // Render thread: makes the renderer again with `keep` resident (evictions, a lost context).
    // False if it could not be made (the worker is then taken out).
    bool remakeRenderer(std::map<int, std::shared_ptr<const volume::Volume>> keep);
    void updateResidentBytes();

    const int mIndex;
    Context& mCtx;
    WorkerMetrics& mMetrics;
    std::thread mRenderThread;
    std::thread mEncodeThread;
    // Under the mutex.
    std::optional<EncodeWork> mEncodeSlot;  // at most one group between render and encode
    // Encoder thread: codec losses measured since the mutex was last held (measureCodecLoss).
    struct CodecLoss {
        CalibrationKey key;
        int scale = 1;
        double meanCounts = 0;
    };
    std::vector<CodecLoss> mCodecLosses;
    IdleCalibrator mIdle;  // the newest final's, until the worker is idle
    std::condition_variable mWakeRender;
    std::condition_variable mWakeEncoder;
    std::condition_variable mEncoderFree;
    // Render thread only.
    std::unique_ptr<render::Renderer> mRenderer;
    std::map<int, int> mRendererIds;  // catalogue index -> renderer volume id
    std::map<int, std::shared_ptr<const volume::Volume>> mVolumes;
    uint64_t mEvictionsSeen = 0;
    int mConsecutiveFailures = 0;
};

}  // namespace slabcast::session
