#pragma once
// The render workers and the meeting point between them and the lws service thread: the facade the
// net layer talks to (start, stop, sessions, submit, take). The jobs live in rooms of their own:
//
// - RenderWorker: N of them (one per device, or --render-workers N on one device or the CPU). Each is
//   a render thread that owns its Renderer with the volumes resident in it, and an encoder thread;
//   failures, lost contexts and taking a worker out are described there.
// - WorkerPlacement: which worker renders which session (the least-loaded worker that holds the
//   volume, unless it has more than one session over the least-loaded of all), and failover.
// - SessionSlots: the latest-wins slots, their one-pair outboxes, render sharing, fairness,
//   pipelining and interactive/final quality.
// - EncodedPairCache: a small cache of encoded pairs, shared by the workers, serves a session that
//   arrives at a state another session has just been sent.
// - VolumeCalibrations and IdleCalibrator: each ladder step's error measured on the served volume,
//   from shown pairs and from an idle worker's extra render.
//
// Volumes: a VolumeStore holds the catalogue's volumes in host memory, loading each on its first
// open on its own loader thread (or at start-up: --volume sources, --preload) and evicting the least
// recently used volume no session has open when the resident bytes pass the budget. A worker makes a
// volume resident in its renderer when one of its sessions first needs it, and drops its copies of
// evicted volumes by making its renderer again with the volumes it keeps (the Renderer interface has
// no removeVolume). A session whose volume fails to load gets the load's error, which names the
// file; the other volumes are served as before, and the next open of it tries the load again.
//
// Ownership: the service owns the store, the slots, the placement, the calibrations, the cache and
// the workers; the workers reach them through a RenderWorker::Context the service owns. The catalogue
// and the metrics belong to the caller and outlive the service.
//
// Threads: submit/addSession/removeSession/take/takeReady are for the service thread (any one
// thread, in fact). Each worker's render thread renders; its encoder thread encodes the group just
// rendered (one group at a time between them, so encoding overlaps the next render and nothing
// queues) and fills the outboxes. `wake` is called from the workers' threads whenever a session has
// something to take (it is lws_cancel_service). One mutex guards the slots, the placement, the
// calibrations and the workers' hand-over; the store's own mutex is only ever taken after it (or
// alone), and the pair cache's alone.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "session/Catalog.hpp"
#include "session/EncodedPairCache.hpp"
#include "session/FaultInjection.hpp"
#include "session/QualityLadder.hpp"
#include "session/RenderWorker.hpp"
#include "session/ServerMetrics.hpp"
#include "session/SessionRequest.hpp"
#include "session/SessionSlots.hpp"
#include "session/VolumeCalibrations.hpp"
#include "session/VolumeStore.hpp"
#include "session/WorkerPlacement.hpp"

namespace slabcast::session {

struct RenderServiceOptions {
    int workers = 1;
    // Worker i's device label in /metrics (empty or missing: its renderer's name).
    std::vector<std::string> devices;
    std::chrono::milliseconds idleFinal{250};
    uint64_t residentBudgetBytes = 0;              // the VolumeStore's bound (0: none)
    bool preload = false;                          // load every catalogue entry at start, not on first open
    VolumeLoaderFn loader;                         // empty: volume::loadVolume
    std::function<void(const std::string&)> warn;  // start-up warnings (a preload that failed)
    QualityLadder ladder = QualityLadder::builtIn();  // the interactive quality steps (QualityLadder.hpp)
    // When set, the ladder once the first worker's renderer is made (before any render): for a
    // backend the server chose itself (--backend auto), whose own ladder is not known before.
    std::function<QualityLadder()> chooseLadder;
    std::shared_ptr<FaultInjection> faults;  // faults made on purpose (tests); null: none
    bool idleCalibration = true;             // IdleCalibrator.hpp; false: only shown pairs are measured
};

class RenderService {
  public:
    // A worker is taken out after this many renders in a row failed with backend_error.
    static constexpr int MAX_CONSECUTIVE_FAILURES = RenderWorker::MAX_CONSECUTIVE_FAILURES;

    RenderService(const Catalog& catalog, ServerMetrics& metrics, RendererMaker makeRenderer,
                  RenderServiceOptions options);
    ~RenderService();
    RenderService(const RenderService&) = delete;
    RenderService& operator=(const RenderService&) = delete;

    // Loads the --volume sources (and, with preload, the catalogue), then starts the workers one after
    // the other, each making its renderer on its own thread. Returns the first worker's renderer
    // name, or why no worker could start (or a --volume could not be loaded).
    proto::Result<std::string> start(std::function<void()> wake);
    void stop();
    // The interactive quality steps this service picks from (after start, options.chooseLadder's).
    const QualityLadder& ladder() const { return mLadder; }

    uint64_t addSession();
    void removeSession(uint64_t id);
    // Replaces the session's request. isCommand: a view command from the client (it delays the final
    // pair); false for open and settings, which want a final pair at once.
    void submit(uint64_t id, const SessionRequest& request, bool isCommand);

    using Delivery = SessionDelivery;
    // What the render thread has made for the session; empties its outbox, so the next pair can be made.
    Delivery take(uint64_t id);
    // Sessions that got something to take since the last call.
    std::vector<uint64_t> takeReady();
    // The session's link rate as its socket measured it (SessionSlots::setLinkRate).
    void setLinkRate(uint64_t id, double bytesPerSecond);
    // The session's client asked for an h264 keyframe (SessionSlots::requestKeyframe).
    void requestKeyframe(uint64_t id);

    // The hello message's "volumes" (VolumeStore::toJson).
    nlohmann::json volumesJson() const;
    // For tests and logs: the worker a session is assigned to (-1: none), and the workers still up.
    int workerOf(uint64_t id) const;
    int workersUp() const;
    VolumeStore& store() { return mStore; }

  private:
    // Loads what must be loaded at start; the error of a --volume source that could not be.
    proto::Result<void> loadAtStart();
    // Starts worker i; its renderer's name, or why it did not start (firstName: the first worker up's).
    proto::Result<std::string> startWorker(int i, const std::string& firstName);
    void notifyWorkers();    // every condition of every worker (stop, a worker taken out)
    void notifyRenderers();  // every render thread (outboxes or volumes changed)
    void onStoreChange();
    void updateStoreMetrics();

    const Catalog& mCatalog;
    ServerMetrics& mMetrics;
    RendererMaker mMakeRenderer;
    RenderServiceOptions mOptions;
    // Set before the first render (start: options.chooseLadder), constant after.
    QualityLadder mLadder;
    VolumeStore mStore;
    std::function<void()> mWake;

    mutable std::mutex mMutex;
    // Under mMutex.
    bool mRunning = false;
    WorkerPlacement mPlacement;
    VolumeCalibrations mCalibrations;
    SessionSlots mSlots;
    // Its own mutex: looked up by the render threads, filled by the encoder threads.
    EncodedPairCache mCache;
    RenderWorker::Context mContext;
    std::vector<std::unique_ptr<RenderWorker>> mWorkers;  // fixed once started
};

}  // namespace slabcast::session
