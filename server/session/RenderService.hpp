#pragma once
// The render thread and the meeting point between it and the lws service thread.
//
// The render thread owns the Renderer (a GL context is bound to the thread that made it, so the
// renderer is created on that thread) and the encoder. Sessions are slots holding only their LATEST
// request: a burst of view commands overwrites the slot, and the render thread renders whatever is
// there when it gets to it (latest wins). Each slot has a one-pair outbox; the render thread makes no
// new pair for a session whose outbox is still full, so a slow client gets the newest pair when it is
// ready for one and nothing queues up. Sessions whose requests render the same view of the same
// volume share one render (and one encoding per encoding asked for); a small cache of encoded pairs
// serves a session that arrives at a state another session has just been sent.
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
// render times it measured: QualityLadder.hpp); once idleFinal passes without a command, the render
// thread makes the final pair: the accurate setting, full size, final encoding. Each pair's header
// names the ladder step that made it and that step's measured error.
//
// Threads: submit/addSession/removeSession/take/takeReady are for the service thread (any one
// thread, in fact). The render thread renders; an encoder thread encodes the group just rendered
// (one group at a time between them, so encoding overlaps the next render and nothing queues) and
// fills the outboxes. `wake` is called from the encoder thread whenever a session has something to
// take (it is lws_cancel_service).

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "render/Renderer.hpp"
#include "session/Catalog.hpp"
#include "session/QualityLadder.hpp"
#include "session/ServerMetrics.hpp"
#include "session/StreamSettings.hpp"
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
};

struct SessionRequest {
    int volumeIndex = -1;  // into the Catalog; -1: nothing open, nothing to render
    proto::View view;
    uint32_t seq = 0;  // of the last view command applied
    StreamSettings settings;
};

using RendererMaker = std::function<proto::Result<std::unique_ptr<render::Renderer>>()>;

class RenderService {
  public:
    RenderService(const Catalog& catalog, ServerMetrics& metrics, RendererMaker makeRenderer,
                  std::chrono::milliseconds idleFinal, QualityLadder ladder = QualityLadder::builtIn());
    ~RenderService();
    RenderService(const RenderService&) = delete;
    RenderService& operator=(const RenderService&) = delete;

    // Starts the render thread, which makes the renderer and uploads every catalogue volume once.
    // Returns the renderer's name, or why it could not be made.
    proto::Result<std::string> start(std::function<void()> wake);
    void stop();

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
    };

    struct Job {
        uint64_t sessionId = 0;
        uint64_t version = 0;
        Quality quality = Quality::Final;
        SessionRequest request;
        proto::View effectiveView;  // the view as rendered (interactive scale applied)
        std::string renderKey;
        std::string encodeKey;
        proto::Encoding encoding = proto::Encoding::Raw;
        int jpegQuality = 0;
        int ladderStep = 0;  // the quality ladder step rendered; -1: a fixed setting not on the ladder
    };

    // What the render thread hands the encoder thread: one group's render (or its failure) and the
    // encodings the cache already had.
    struct EncodeWork {
        std::vector<Job> jobs;
        std::map<std::string, std::shared_ptr<const EncodedPair>> encoded;
        std::optional<render::StereoPair> images;
        render::RenderStats stats;
        uint32_t renderUs = 0;
        std::optional<proto::Error> failure;
    };

    void renderLoop(render::Renderer& renderer);
    // Encodes, fills the sessions' outboxes and calls wake.
    void encodeLoop(const std::function<void()>& wake);
    // Under mMutex: the jobs of the most overdue render key, or none; `wakeAt` gets the next time a
    // final pair falls due.
    std::vector<Job> pickJobs(Clock::time_point now, std::optional<Clock::time_point>& wakeAt);
    std::shared_ptr<const EncodedPair> findCached(const std::string& key);
    void putCached(const std::string& key, std::shared_ptr<const EncodedPair> pair);

    const Catalog& mCatalog;
    ServerMetrics& mMetrics;
    RendererMaker mMakeRenderer;
    std::chrono::milliseconds mIdleFinal;
    const QualityLadder mLadder;

    std::mutex mMutex;
    std::condition_variable mWakeRender;
    bool mRunning = false;
    uint64_t mNextSession = 1;
    std::map<uint64_t, Slot> mSlots;
    std::vector<uint64_t> mReady;
    std::optional<EncodeWork> mEncodeSlot;  // at most one group between render and encode
    std::condition_variable mWakeEncoder;
    std::condition_variable mEncoderFree;
    std::thread mThread;        // render
    std::thread mEncodeThread;  // encode and deliver

    // Render thread only.
    std::vector<int> mRendererVolumeIds;  // catalogue index -> renderer volume id

    // Looked up by the render thread, filled by the encoder thread.
    std::mutex mCacheMutex;
    std::list<std::pair<std::string, std::shared_ptr<const EncodedPair>>> mCache;  // most recent first
    std::size_t mCacheBytes = 0;
};

}  // namespace slabcast::session
