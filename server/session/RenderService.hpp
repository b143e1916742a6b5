#pragma once
// The render workers and the meeting point between them and the lws service thread.
//
// Render workers: N of them (one per device, or --render-workers N on one device or the CPU). Each is
// a render thread that owns its Renderer (a GL context is bound to the thread that made it, so the
// renderer is created on that thread) with the volumes resident in it, and an encoder thread. A
// session is assigned to one worker when it opens a volume: the least-loaded worker (fewest
// sessions) that holds the volume (resident in its renderer, or with sessions on it), unless that
// worker has more than one session over the least-loaded worker of all, which then takes it and
// makes the volume resident too. So sessions of one volume stay together, where they share renders,
// until one worker has more than its share. A worker whose renderer cannot be made, or whose renders
// fail with backend_error MAX_CONSECUTIVE_FAILURES times in a row, is taken out: its sessions move
// to the other workers and are rendered there; a client gets an error only when no worker is left.
// A render that fails with backend_error is tried once more on another worker before its session
// gets the error (so a bad device costs no client an error, and a bad request is not retried
// forever). A render that fails because the context is lost (GL_CONTEXT_LOST, EGL_CONTEXT_LOST)
// makes the worker make its renderer again at once, with its volumes re-uploaded; its sessions are
// tried once more, on another worker or on the new renderer. An encoding that fails is an error for
// the sessions that wanted that encoding only; sessions of the same render with another get pairs.
//
// Volumes: a VolumeStore holds the catalogue's volumes in host memory, loading each on its first
// open on its own loader thread (or at start-up: --volume sources, --preload) and evicting the least
// recently used volume no session has open when the resident bytes pass the budget. A worker makes a
// volume resident in its renderer when one of its sessions first needs it, and drops its copies of
// evicted volumes by making its renderer again with the volumes it keeps (the Renderer interface has
// no removeVolume). A session whose volume fails to load gets the load's error, which names the
// file; the other volumes are served as before, and the next open of it tries the load again.
//
// Sessions are slots holding only their LATEST request: a burst of view commands overwrites the
// slot, and the worker renders whatever is there when it gets to it (latest wins). Each slot has a
// one-pair outbox; a worker makes no new pair for a session whose outbox is still full, so a slow
// client gets the newest pair when it is ready for one and nothing queues up. Sessions of one worker
// whose requests render the same view of the same volume share one render (and one encoding per
// encoding asked for); a small cache of encoded pairs, shared by the workers, serves a session that
// arrives at a state another session has just been sent. Among its sessions a worker renders the
// most overdue first (fairness).
//
// Pipelined: a session's next request may be rendered while its previous pair is still being
// encoded (never while another of its renders is waiting for the encoder), so a session's rate is
// set by the slower of render and encode, not their sum, and a new command waits for at most the
// render in progress. At most three of a session's pairs exist at once: in the outbox, in encoding,
// in rendering. An encoded pair that finds the outbox still full replaces the older pair there
// (metric pairs_replaced).
//
// Interactive and final quality: while a session's commands keep coming (less than idleFinal apart)
// its pairs are interactive (its settings' interactive encoding, and its fixed interactive scale and
// plane step, or with a target the step of the quality ladder its InteractiveQuality picks from the
// render times it measured: QualityLadder.hpp); once idleFinal passes without a command, the worker
// makes the final pair: the accurate setting, full size, final encoding. Each pair's header names
// the ladder step that made it and that step's measured error: measured on this volume once a final
// pair has shown the view an interactive pair of that step showed (ErrorCalibration), the ladder's
// until then. Idle calibration: a kind of step no pair has measured yet on a volume (scale only,
// plane step only, both, other: ErrorCalibration::nextToMeasure) is scaled from the other kinds,
// which can be far off (s1p2 at 0.77 of its measured error when only scale steps were measured).
// So when a worker has rendered a final pair and then has nothing to render, it renders that view
// once more at the next such step, encodes it as the session's interactive pairs are, and measures
// it against the final. At most one such render a final, only while the worker is idle, and only
// until every kind of step on the ladder is measured three times on the volume, shown pairs
// included (metric idle_calibrations).
//
// Threads: submit/addSession/removeSession/take/takeReady are for the service thread (any one
// thread, in fact). Each worker's render thread renders; its encoder thread encodes the group just
// rendered (one group at a time between them, so encoding overlaps the next render and nothing
// queues) and fills the outboxes. `wake` is called from the workers' threads whenever a session has
// something to take (it is lws_cancel_service). One mutex guards the slots and the workers'
// hand-over; the store's own mutex is only ever taken after it (or alone).

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "render/Renderer.hpp"
#include "session/Catalog.hpp"
#include "session/ErrorCalibration.hpp"
#include "session/FaultInjection.hpp"
#include "session/QualityLadder.hpp"
#include "session/ServerMetrics.hpp"
#include "session/StreamSettings.hpp"
#include "session/VolumeStore.hpp"
#include "slabcast/proto/FrameHeader.hpp"
#include "slabcast/proto/View.hpp"

namespace slabcast::session {

// One encoded pair, immutable once made, shared by every session sent it. The header's frame id and
// seq are per session and filled in when it is sent.
struct EncodedPair {
    proto::FrameHeader header;
    std::vector<uint8_t> left;
    std::vector<uint8_t> right;
};

struct OutgoingPair {
    std::shared_ptr<const EncodedPair> pair;
    uint32_t seq = 0;
    // The header's error_centicounts for this delivery: the error of its step as known now (a pair
    // from the cache was encoded before its step was measured on the volume).
    uint16_t errorCentiCounts = 0;
};

struct SessionRequest {
    int volumeIndex = -1;  // into the Catalog; -1: nothing open, nothing to render
    proto::View view;
    uint32_t seq = 0;  // of the last view command applied
    StreamSettings settings;
};

// Makes worker `worker`'s renderer; called on that worker's render thread (at start, and again when
// the worker drops evicted volumes).
using RendererMaker = std::function<proto::Result<std::unique_ptr<render::Renderer>>(int worker)>;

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
    bool idleCalibration = true;             // see above; false: only shown pairs are measured
};

class RenderService {
  public:
    // A worker is taken out after this many renders in a row failed with backend_error.
    static constexpr int MAX_CONSECUTIVE_FAILURES = 3;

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

    struct Delivery {
        std::optional<OutgoingPair> pair;
        std::optional<proto::Error> error;  // a render or encode failure for this session's request
    };
    // What the render thread has made for the session; empties its outbox, so the next pair can be made.
    Delivery take(uint64_t id);
    // Sessions that got something to take since the last call.
    std::vector<uint64_t> takeReady();

    // The hello message's "volumes" (VolumeStore::toJson).
    nlohmann::json volumesJson() const;
    // For tests and logs: the worker a session is assigned to (-1: none), and the workers still up.
    int workerOf(uint64_t id) const;
    int workersUp() const;
    VolumeStore& store() { return mStore; }

  private:
    using Clock = std::chrono::steady_clock;
    enum class Quality { Interactive, Final };

    struct Slot {
        SessionRequest request;
        uint64_t version = 0;        // bumps at every submit
        uint64_t pickedVersion = 0;  // the version the last job was made from
        bool finalOwed = false;      // the last job picked was interactive
        Clock::time_point lastCommand{};
        Clock::time_point firstUnrendered{};  // when version first moved past pickedVersion
        uint64_t commandsSinceRender = 0;
        // A job of its is being rendered or waits for the encoder (not yet being encoded): no other
        // job is picked for it meanwhile.
        bool rendering = false;
        std::optional<OutgoingPair> outbox;
        std::optional<proto::Error> error;
        InteractiveQuality quality;  // the adaptive pick's measured costs
        int worker = -1;             // assigned when it opens a volume
        uint64_t retriedAt = 0;      // the version last moved to another worker after a backend_error
        // Its last interactive pair on the ladder, as sent (encoded: the client sees the encoding's
        // loss too), kept until a final pair of the same view measures that step on this volume.
        struct ShownInteractive {
            std::string viewKey;  // the Job's calibrationKey
            int step = 0;
            std::shared_ptr<const EncodedPair> pair;
        };
        std::optional<ShownInteractive> lastInteractive;
    };

    struct Job {
        uint64_t sessionId = 0;
        uint64_t version = 0;
        Quality quality = Quality::Final;
        SessionRequest request;
        std::shared_ptr<const volume::Volume> volume;  // held by the store when picked
        proto::View effectiveView;                     // the view as rendered (interactive scale applied)
        render::RenderOptions renderOptions;           // a fixed refined setting's (else the defaults)
        std::string renderKey;
        std::string encodeKey;
        proto::Encoding encoding = proto::Encoding::Raw;
        int jpegQuality = 0;
        int ladderStep = 0;      // the quality ladder step rendered; -1: a fixed setting not on the ladder
        double errorCounts = 0;  // the step's error reported in the header (ErrorCalibration or the ladder's)
        std::string calibrationKey;  // the volume and the full-quality view: which final measures which pair
    };

    // What the render thread hands the encoder thread: one group's render (or its failure) and the
    // encodings the cache already had.
    struct EncodeWork {
        std::vector<Job> jobs;
        std::map<std::string, std::shared_ptr<const EncodedPair>> encoded;
        std::optional<payload::StereoPair> images;
        render::RenderStats stats;
        uint32_t renderUs = 0;
        std::optional<proto::Error> failure;
    };

    // A final pair an idle worker may measure an unmeasured kind of step against (see above).
    struct IdleCalibration {
        int volumeIndex = -1;
        std::shared_ptr<const volume::Volume> volume;
        proto::View view;
        proto::Encoding encoding = proto::Encoding::Raw;  // the session's interactive encoding
        int jpegQuality = 0;
        std::shared_ptr<const payload::StereoPair> accurate;
    };

    // Which calibration a measurement or a reported error belongs to: the volume, and what the
    // interactive encoding loses (0: nothing, else the JPEG quality). A JPEG'd pair's error holds
    // the encoding's loss (s4r4 on a phantom drag: 1.60 counts in JPEG 85, 0.61 raw), so one
    // calibration for both made a raw session report the JPEG sessions' errors.
    struct CalibrationKey {
        int volumeIndex = -1;
        int loss = 0;
        auto operator<=>(const CalibrationKey&) const = default;
        // "lossless", or "jpeg" and the quality: /metrics' encoding label.
        std::string label() const;
    };
    static CalibrationKey calibrationKey(int volumeIndex, proto::Encoding interactiveEncoding,
                                         int jpegQuality);

    struct Worker {
        int index = 0;
        WorkerMetrics* metrics = nullptr;
        std::thread renderThread;
        std::thread encodeThread;
        // Under mMutex.
        bool up = false;
        int sessions = 0;
        std::set<int> held;                              // catalogue indices resident in its renderer
        std::optional<EncodeWork> encodeSlot;            // at most one group between render and encode
        std::optional<IdleCalibration> idleCalibration;  // the newest final's, until the worker is idle
        std::condition_variable wakeRender;
        std::condition_variable wakeEncoder;
        std::condition_variable encoderFree;
        // Render thread only.
        std::unique_ptr<render::Renderer> renderer;
        std::map<int, int> rendererIds;  // catalogue index -> renderer volume id
        std::map<int, std::shared_ptr<const volume::Volume>> volumes;
        uint64_t evictionsSeen = 0;
        int consecutiveFailures = 0;
    };

    void renderLoop(Worker& w);
    // Render thread: step's pair of the calibration's view, as the session would be shown it,
    // against the final pair; none if the render or its encoding failed.
    std::optional<PairError> measureIdle(Worker& w, const IdleCalibration& c, int step);
    // Under mMutex: a measured error of step on the volume, in an interactive encoding that loses
    // what key.loss says, and its metrics.
    void observeError(const CalibrationKey& key, int step, const PairError& error);
    // Encodes, fills the sessions' outboxes and calls wake.
    void encodeLoop(Worker& w);
    // Under mMutex: the jobs of w's most overdue render key, or none; `wakeAt` gets the next time a
    // final pair falls due. Sessions whose volume failed to load get the error here (`woke`: some did).
    std::vector<Job> pickJobs(Worker& w, Clock::time_point now, std::optional<Clock::time_point>& wakeAt,
                              bool& woke);
    // Render thread: the renderer's id for the job's volume, uploading it first if need be.
    proto::Result<int> residentId(Worker& w, int volumeIndex, const std::shared_ptr<const volume::Volume>& v);
    // Render thread: makes the renderer again without the volumes the store has evicted. False if the
    // renderer could not be made (the worker is then taken out).
    bool dropEvicted(Worker& w);
    // Render thread: makes the renderer again with `keep` resident (evictions, a lost context).
    // False if it could not be made (the worker is then taken out).
    bool remakeRenderer(Worker& w, std::map<int, std::shared_ptr<const volume::Volume>> keep);
    void updateResidentBytes(Worker& w);
    // Under mMutex: the worker for a session opening volumeIndex (-1: none is up); `exclude` is not chosen.
    int chooseWorker(int volumeIndex, int exclude) const;
    // Under mMutex: moves the slot to `worker` (-1: none), keeping the workers' session counts.
    void assign(Slot& slot, int worker);
    // Under mMutex: takes w out and moves its sessions; true if some session got an error to take.
    bool takeOutLocked(Worker& w, const std::string& why);
    void notifyWorkers();    // every condition of every worker (stop, a worker taken out)
    void notifyRenderers();  // every render thread (outboxes or volumes changed)
    void onStoreChange();
    void updateStoreMetrics();
    std::shared_ptr<const EncodedPair> findCached(const std::string& key);
    // The header's error_centicounts for a job: 0 for the accurate step, the step's error, or
    // FRAME_ERROR_UNMEASURED for a fixed setting off the ladder.
    static uint16_t reportedCentiCounts(const Job& job);
    void putCached(const std::string& key, std::shared_ptr<const EncodedPair> pair);

    const Catalog& mCatalog;
    ServerMetrics& mMetrics;
    RendererMaker mMakeRenderer;
    RenderServiceOptions mOptions;
    std::chrono::milliseconds mIdleFinal;
    // Set before the first render (start: options.chooseLadder), constant after.
    QualityLadder mLadder;
    std::map<CalibrationKey, ErrorCalibration> mCalibration;  // under mMutex
    // Per volume index, under mMutex: the accurate cast's ms as the newest session to measure one
    // estimated it (InteractiveQuality::seed for sessions that have measured nothing).
    std::map<int, double> mAccurateMsByVolume;
    VolumeStore mStore;
    std::function<void()> mWake;

    mutable std::mutex mMutex;
    bool mRunning = false;
    uint64_t mNextSession = 1;
    std::map<uint64_t, Slot> mSlots;
    std::vector<uint64_t> mReady;
    std::vector<std::unique_ptr<Worker>> mWorkers;  // fixed once started

    // Looked up by the render thread, filled by the encoder thread.
    std::mutex mCacheMutex;
    std::list<std::pair<std::string, std::shared_ptr<const EncodedPair>>> mCache;  // most recent first
    std::size_t mCacheBytes = 0;
};

}  // namespace slabcast::session
