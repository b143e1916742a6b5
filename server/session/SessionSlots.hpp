#pragma once
// The sessions' latest-wins slots and the jobs the render workers pick from them.
//
// Sessions are slots holding only their LATEST request: a burst of view commands overwrites the
// slot, and the worker renders whatever is there when it gets to it (latest wins). Each slot has a
// one-pair outbox; a worker makes no new pair for a session whose outbox is still full, so a slow
// client gets the newest pair when it is ready for one and nothing queues up. Sessions of one worker
// whose requests render the same view of the same volume share one render (and one encoding per
// encoding asked for). Among its sessions a worker renders the most overdue first (fairness).
//
// Pipelined: a session's next request may be rendered while its previous pair is still being
// encoded (never while another of its renders is waiting for the encoder): `rendering` is set when a
// job is picked and cleared when its encoding begins. At most three of a session's pairs exist at
// once: in the outbox, in encoding, in rendering. An encoded pair that finds the outbox still full
// replaces the older pair there (metric pairs_replaced). Not so an h264 frame, which the stream's
// next frame needs: what is delivered after a frame the client has not taken waits behind it (one
// pair at most: no job is picked while the outbox is full), so a video session is pipelined too.
//
// Interactive and final quality: while a session's commands keep coming (less than idleFinal apart)
// its pairs are interactive (its settings' interactive encoding, and its fixed interactive scale and
// plane step, or with a target the step of the quality ladder its InteractiveQuality picks from the
// render times it measured: QualityLadder.hpp); once idleFinal passes without a command, the worker
// makes the final pair: the accurate setting, full size, final encoding. Each pair's header names
// the ladder step that made it and that step's measured error: measured on this volume once a final
// pair has shown the view an interactive pair of that step showed (VolumeCalibrations,
// ErrorCalibration), the ladder's until then.
//
// Not thread-safe: the RenderService holds it under its one mutex, and every caller holds that:
// the service thread (add, remove, submit, take, takeReady), the render threads (pickJobs,
// retryElsewhere, movedOff) and the encoder threads (beginEncoding, deliver). It takes the
// VolumeStore's mutex under the service's (lookup, want, retain, release), never the other way.

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "session/LinkFit.hpp"
#include "session/QualityLadder.hpp"
#include "session/RenderJob.hpp"
#include "session/ServerMetrics.hpp"
#include "session/SessionRequest.hpp"
#include "session/VolumeCalibrations.hpp"
#include "session/VolumeStore.hpp"
#include "session/WorkerPlacement.hpp"

namespace slabcast::session {

class SessionSlots {
  public:
    using Clock = std::chrono::steady_clock;

    // A session's last interactive pair on the ladder, as sent (encoded: the client sees the
    // encoding's loss too), kept until a final pair of the same view measures that step.
    struct ShownInteractive {
        int volumeIndex = -1;
        std::string viewKey;  // the RenderJob's calibrationKey
        int step = 0;
        std::shared_ptr<const EncodedPair> pair;
    };

    SessionSlots(VolumeStore& store, WorkerPlacement& placement, VolumeCalibrations& calibrations,
                 const QualityLadder& ladder, ServerMetrics& metrics, std::chrono::milliseconds idleFinal);

    uint64_t add();
    // Forgets the session (and its placement); the volume it had open (-1: none, or no such session).
    int remove(uint64_t id);

    struct Submitted {
        bool noWorker = false;  // the session got an error to take: no worker is up
        int wake = -1;          // the worker whose render thread should look
    };
    // Replaces the session's request (isCommand as RenderService::submit). `released` is called when
    // the volume it leaves is no longer open anywhere (the store may evict it).
    Submitted submit(uint64_t id, const SessionRequest& request, bool isCommand,
                     const std::function<void()>& released);
    // Empties the session's outbox; `wake` gets its worker (-1: none), which may make its next pair.
    SessionDelivery take(uint64_t id, int& wake);
    // Sessions that got something to take since the last call.
    std::vector<uint64_t> takeReady();
    // The session's link delivers this many bytes a second (net/LinkEstimator): its interactive
    // JPEG pairs are fitted to it (LinkFit.hpp).
    void setLinkRate(uint64_t id, double bytesPerSecond);
    // The client asked for an h264 keyframe (nothing if the session has no stream).
    void requestKeyframe(uint64_t id);
    // The pair interval links are fitted to when the session has no interactive_target_ms.
    static constexpr double LINK_FRAME_MS = 33;
    // Below this measured rate a session that offers a slow_link_encoding gets its finals in it:
    // JPEG-LS is 13 to 39 % smaller than zstd_delta but takes 13 to 29 ms more to encode a pair
    // (slabcast-bench encode), so it pays where 20 % of a 160 to 250 KB final takes the link
    // longer than that: under about 10 Mbit/s (at 10, 32 to 50 ms saved).
    static constexpr double SLOW_LINK_BYTES_PER_S = 10e6 / 8;

    // The jobs of the worker's most overdue render key, or none; `wakeAt` gets the next time a
    // final pair falls due. Sessions whose volume failed to load get the error here (`woke`: some did).
    std::vector<RenderJob> pickJobs(int worker, Clock::time_point now,
                                    std::optional<Clock::time_point>& wakeAt, bool& woke);
    // The group's encoding begins: its sessions may be picked again. A final pair of the view a
    // session's last interactive pair showed measures that pair's step: those pairs are returned.
    std::vector<ShownInteractive> beginEncoding(const std::vector<RenderJob>& jobs, bool rendered);
    // The group's pairs (or errors: a failed render fails every job, a failed encoding the jobs of
    // that encode key) go to the sessions' outboxes. True if some session got something to take.
    bool deliver(const EncodeWork& work, const std::map<std::string, proto::Error>& encodeFailures);
    // After a backend failure on `worker`: each job's session is tried once more on another worker,
    // or (a lost context, the worker staying up) on this one's new renderer; `wakeWorker` is called
    // for each other worker given one. Returns the jobs left to report the failure to.
    std::vector<RenderJob> retryElsewhere(int worker, std::vector<RenderJob> jobs, bool lost, bool takeOut,
                                          const std::function<void(int)>& wakeWorker);
    // The worker's sessions have been moved (WorkerPlacement::takeOut): those with no worker left
    // are told, the others are rendered afresh. True if some session got an error to take.
    bool movedOff(const std::vector<WorkerPlacement::Move>& moves, int worker, const std::string& why);

  private:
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
        uint64_t retriedAt = 0;      // the version last moved to another worker after a backend_error
        std::optional<ShownInteractive> lastInteractive;
        double linkBytesPerSecond = 0;  // 0: not measured
        PairBytesModel pairBytes;       // its interactive JPEG pairs' measured sizes
        // Its h264 stream, from its first h264 pair until it asks for another interactive encoding.
        std::shared_ptr<SessionVideo> video;
        // What was delivered after the h264 frame in the outbox, which it may not replace: it goes
        // to the outbox when the client takes the frame (latest wins here).
        std::optional<OutgoingPair> behindFrame;
        // The reader's pace: the mean interval between its commands of a drag (less than idleFinal
        // apart), and its h264 frames' mean render time (0: none yet).
        double commandIntervalMs = 0;
        double videoRenderMs = 0;
    };
    struct Candidate {
        uint64_t id;
        PairQuality quality;
        Clock::time_point due;
        std::shared_ptr<const volume::Volume> volume;
    };

    // The worker's sessions that want a render now (see pickJobs).
    std::vector<Candidate> candidates(int worker, Clock::time_point now,
                                      std::optional<Clock::time_point>& wakeAt, bool& woke);
    RenderJob makeJob(const Candidate& c);
    // The interactive setting for the job (ladder step, error, view and options).
    // A final pair's encoding: the settings' slow_link_encoding on a slow link, else their encoding.
    proto::Encoding finalEncoding(const Slot& slot);
    void chooseInteractive(Slot& slot, RenderJob& job);
    // An h264 job's stream and bitrate (or, for a 16-bit view, the final encoding).
    void chooseVideo(Slot& slot, RenderJob& job);
    // Lowers the job's JPEG quality (then its scale) until its pair fits the session's link; true
    // if it did.
    bool fitLink(Slot& slot, RenderJob& job);
    // The delivery of one job's outcome to its slot.
    void deliverOne(Slot& slot, const RenderJob& job, const EncodeWork& work,
                    const std::optional<proto::Error>& failure);
    // The pair into the outbox, or behind the h264 frame there.
    void place(Slot& slot, OutgoingPair pair);
    // An untaken pair lost to a newer result (an h264 frame's loss makes the next frame an IDR).
    void replaced(Slot& slot, const OutgoingPair& lost);

    VolumeStore& mStore;
    WorkerPlacement& mPlacement;
    VolumeCalibrations& mCalibrations;
    const QualityLadder& mLadder;
    ServerMetrics& mMetrics;
    const std::chrono::milliseconds mIdleFinal;
    uint64_t mNextSession = 1;
    std::map<uint64_t, Slot> mSlots;
    std::vector<uint64_t> mReady;
    // Per volume index: the accurate cast's ms as the newest session to measure one estimated it
    // (InteractiveQuality::seed for sessions that have measured nothing).
    std::map<int, double> mAccurateMsByVolume;
};

}  // namespace slabcast::session
