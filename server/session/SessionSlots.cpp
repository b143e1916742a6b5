#include "session/SessionSlots.hpp"

#include <algorithm>

#include <nlohmann/json.hpp>

#include "session/LinkFit.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/ViewCodec.hpp"

namespace slabcast::session {

using proto::Encoding;

SessionSlots::SessionSlots(VolumeStore& store, WorkerPlacement& placement, VolumeCalibrations& calibrations,
                           const QualityLadder& ladder, ServerMetrics& metrics,
                           std::chrono::milliseconds idleFinal)
    : mStore(store),
      mPlacement(placement),
      mCalibrations(calibrations),
      mLadder(ladder),
      mMetrics(metrics),
      mIdleFinal(idleFinal) {}

uint64_t SessionSlots::add() {
    const uint64_t id = mNextSession++;
    mSlots.emplace(id, Slot{});
    return id;
}

int SessionSlots::remove(uint64_t id) {
    const auto it = mSlots.find(id);
    if (it == mSlots.end()) {
        return -1;
    }
    mPlacement.remove(id);
    const int volumeIndex = it->second.request.volumeIndex;
    mSlots.erase(it);
    return volumeIndex;
}

SessionSlots::Submitted SessionSlots::submit(uint64_t id, const SessionRequest& request, bool isCommand,
                                             const std::function<void()>& released) {
    Submitted out;
    const auto it = mSlots.find(id);
    if (it == mSlots.end()) {
        return out;
    }
    Slot& slot = it->second;
    const auto now = Clock::now();
    if (slot.version == slot.pickedVersion) {
        slot.firstUnrendered = now;
    }
    const int before = slot.request.volumeIndex;
    if (request.settings.interactiveEncoding != Encoding::H264) {
        slot.video.reset();  // left the stream: a return starts a new one, with an IDR
    }
    slot.request = request;
    mPlacement.setVolume(id, request.volumeIndex);
    ++slot.version;
    if (isCommand) {
        if (const double ms = std::chrono::duration<double, std::milli>(now - slot.lastCommand).count();
            ms < static_cast<double>(mIdleFinal.count())) {
            slot.commandIntervalMs =
                slot.commandIntervalMs > 0 ? 0.8 * slot.commandIntervalMs + 0.2 * ms : ms;
        }
        slot.lastCommand = now;
        ++slot.commandsSinceRender;
    }
    if (request.volumeIndex < 0) {
        return out;
    }
    if (request.volumeIndex != before) {
        mStore.retain(request.volumeIndex);
        if (before >= 0 && mStore.release(before)) {
            released();
        }
    }
    // An open (or settings) tries a failed load again; a view command does not.
    mStore.want(request.volumeIndex, !isCommand);
    if (request.volumeIndex != before || !mPlacement.up(mPlacement.workerOf(id))) {
        mPlacement.assign(id, -1);  // so that it does not count as a session of the volume where it was
        mPlacement.assign(id, mPlacement.choose(request.volumeIndex, -1));
    }
    out.wake = mPlacement.workerOf(id);
    if (out.wake < 0) {
        slot.error =
            proto::makeError(proto::ErrorCode::BackendError, "no render worker is left to render this");
        slot.pickedVersion = slot.version;
        mReady.push_back(id);
        out.noWorker = true;
    }
    return out;
}

SessionDelivery SessionSlots::take(uint64_t id, int& wake) {
    SessionDelivery d;
    wake = -1;
    const auto it = mSlots.find(id);
    if (it == mSlots.end()) {
        return d;
    }
    Slot& slot = it->second;
    d.pair = std::move(slot.outbox);
    d.error = std::move(slot.error);
    slot.outbox = std::move(slot.behindFrame);
    slot.behindFrame.reset();
    slot.error.reset();
    d.more = slot.outbox.has_value();
    // The outbox is empty again: the worker may make this session's next pair.
    wake = d.more ? -1 : mPlacement.workerOf(id);
    return d;
}

std::vector<uint64_t> SessionSlots::takeReady() {
    std::vector<uint64_t> out;
    out.swap(mReady);
    return out;
}

std::vector<SessionSlots::Candidate> SessionSlots::candidates(int worker, Clock::time_point now,
                                                              std::optional<Clock::time_point>& wakeAt,
                                                              bool& woke) {
    std::vector<Candidate> out;
    for (auto& [id, slot] : mSlots) {
        // Not while one of its renders is in progress or waiting for the encoder, nor while the
        // client has not taken its last pair (a slow reader costs no renders).
        if (slot.request.volumeIndex < 0 || slot.rendering || slot.outbox || slot.error ||
            mPlacement.workerOf(id) != worker) {
            continue;
        }
        const bool wantsRender = slot.version != slot.pickedVersion || slot.finalOwed;
        if (!wantsRender) {
            continue;
        }
        // Its volume: resident in the store (the worker uploads it if its renderer lacks it), being
        // loaded (wait: the store wakes the workers when it is done), or failed (the session is told).
        const VolumeState state = mStore.lookup(slot.request.volumeIndex);
        if (!state.volume) {
            if (state.failure) {
                slot.error = state.failure;
                slot.pickedVersion = slot.version;
                slot.finalOwed = false;
                slot.commandsSinceRender = 0;
                mReady.push_back(id);
                woke = true;
            } else if (!state.loading) {
                mStore.want(slot.request.volumeIndex, false);  // evicted since it was opened
            }
            continue;
        }
        const auto finalAt = slot.lastCommand + mIdleFinal;
        const bool idle = now >= finalAt;
        if (slot.version != slot.pickedVersion) {
            const bool interactive = slot.request.settings.interactive && !idle;
            out.push_back({id, interactive ? PairQuality::Interactive : PairQuality::Final,
                           slot.firstUnrendered, state.volume});
        } else if (slot.finalOwed) {
            if (idle) {
                out.push_back({id, PairQuality::Final, finalAt, state.volume});
            } else if (!wakeAt || finalAt < *wakeAt) {
                wakeAt = finalAt;
            }
        }
    }
    return out;
}

void SessionSlots::chooseInteractive(Slot& slot, RenderJob& job) {
    const StreamSettings& s = slot.request.settings;
    const InteractiveQuality::Target target{s.interactiveTargetMs, s.maxErrorCounts};
    render::QualitySetting setting{s.interactiveScale, s.interactivePlaneStep, s.interactiveRefineCounts,
                                   s.interactiveSliceKnots, s.interactiveWindowCull};
    // A lossy interactive encoding makes even the accurate step's interactive pairs inexact.
    // (h264 adds each frame's measured loss to its step's error when it is encoded.)
    const bool lossy =
        !proto::encodingIsLossless(s.interactiveEncoding) && s.interactiveEncoding != Encoding::H264;
    const std::vector<double> errors = mCalibrations.errors(
        CalibrationKey::of(slot.request.volumeIndex, s.interactiveEncoding, s.jpegQuality), lossy);
    if (target.any()) {
        // A session that has measured nothing starts from what the volume's other sessions
        // measured: one whose renders all re-window cached projections measures nothing.
        if (const auto known = mAccurateMsByVolume.find(slot.request.volumeIndex);
            known != mAccurateMsByVolume.end()) {
            slot.quality.seed(known->second);
        }
        job.ladderStep = slot.quality.pick(mLadder, target, errors);
        setting = mLadder.steps()[static_cast<std::size_t>(job.ladderStep)].setting;
    } else {
        job.ladderStep = mLadder.find(setting).value_or(-1);
    }
    job.jpegQuality = s.interactiveEncoding == Encoding::Jpeg ? s.jpegQuality : 0;
    std::vector<double> fitErrors;
    if (fitLink(slot, job)) {
        setting = mLadder.steps()[static_cast<std::size_t>(job.ladderStep)].setting;
        fitErrors = mCalibrations.errors(
            CalibrationKey::of(slot.request.volumeIndex, s.interactiveEncoding, job.jpegQuality), lossy);
    }
    const std::vector<double>& shownErrors = fitErrors.empty() ? errors : fitErrors;
    if (job.ladderStep >= 0) {
        job.errorCounts = shownErrors[static_cast<std::size_t>(job.ladderStep)];
    }
    job.sentScale = setting.sentScale();
    job.measureCodecLoss =
        s.interactiveEncoding == Encoding::Jpeg &&
        mCalibrations.wantsCodecLoss(
            CalibrationKey::of(slot.request.volumeIndex, Encoding::Jpeg, job.jpegQuality), job.sentScale);
    job.effectiveView = render::applySetting(slot.request.view, setting);
    job.renderOptions = render::renderOptions(setting);
    job.encoding = s.interactiveEncoding;
    if (job.encoding == Encoding::H264) {
        chooseVideo(slot, job);
    }
}

void SessionSlots::chooseVideo(Slot& slot, RenderJob& job) {
    const StreamSettings& s = slot.request.settings;
    if (slot.request.view.image.bits != 8) {
        // h264 carries 8 bits: a 16-bit view's interactive pairs go in its final encoding.
        job.encoding = s.finalEncoding;
        job.jpegQuality = job.encoding == Encoding::Jpeg ? s.jpegQuality : 0;
        return;
    }
    if (!slot.video) {
        slot.video = std::make_shared<SessionVideo>();
    }
    job.video = slot.video;
    job.videoKbps = SessionVideo::bitrateKbps(slot.linkBytesPerSecond);
    // Frames planned for the pace the reader asks for, or the renderer's if slower: not the pace they
    // are delivered at, which a saturated link slows (bigger frames would slow it further).
    job.videoPaceMs = slot.commandIntervalMs > 0 ? std::max(slot.commandIntervalMs, slot.videoRenderMs) : 0;
}

void SessionSlots::requestKeyframe(uint64_t id) {
    if (const auto it = mSlots.find(id); it != mSlots.end() && it->second.video) {
        it->second.video->requestKeyframe();
    }
}

bool SessionSlots::fitLink(Slot& slot, RenderJob& job) {
    const StreamSettings& s = slot.request.settings;
    if (job.jpegQuality <= 0 || job.ladderStep < 0 || slot.linkBytesPerSecond <= 0) {
        return false;
    }
    const proto::View::Image& image = slot.request.view.image;
    const int64_t pixels =
        int64_t{image.width} * image.height * (job.request.view.stereo.parallaxDeg == 0 ? 1 : 2);
    const LinkFit fit =
        fitToLink(mLadder, job.ladderStep, s.jpegQuality, slot.pairBytes, slot.linkBytesPerSecond,
                  s.interactiveTargetMs.value_or(LINK_FRAME_MS), pixels);
    if (!fit.limited) {
        return false;
    }
    job.ladderStep = fit.step;
    job.jpegQuality = fit.jpegQuality;
    mMetrics.pairsLinkLimited++;
    return true;
}

void SessionSlots::setLinkRate(uint64_t id, double bytesPerSecond) {
    if (const auto it = mSlots.find(id); it != mSlots.end()) {
        it->second.linkBytesPerSecond = bytesPerSecond;
    }
}

proto::Encoding SessionSlots::finalEncoding(const Slot& slot) {
    const StreamSettings& s = slot.request.settings;
    const bool slow = slot.linkBytesPerSecond > 0 && slot.linkBytesPerSecond < SLOW_LINK_BYTES_PER_S;
    if (slow && s.slowLinkEncoding) {
        mMetrics.finalsForSlowLinks++;
        return *s.slowLinkEncoding;
    }
    return s.finalEncoding;
}

RenderJob SessionSlots::makeJob(const Candidate& c) {
    Slot& slot = mSlots.at(c.id);
    RenderJob job;
    job.sessionId = c.id;
    job.version = slot.version;
    job.quality = c.quality;
    job.request = slot.request;
    job.volume = c.volume;
    job.effectiveView = slot.request.view;
    const StreamSettings& s = slot.request.settings;
    if (c.quality == PairQuality::Interactive) {
        chooseInteractive(slot, job);
    } else {
        job.encoding = finalEncoding(slot);
        job.jpegQuality = job.encoding == Encoding::Jpeg ? s.jpegQuality : 0;
    }
    job.calibrationKey =
        std::to_string(slot.request.volumeIndex) + "|" + proto::viewToJson(slot.request.view).dump();
    // A refined, slice-knot or culled pair has the view's size and samples: the key tells it from
    // the accurate render of the view.
    job.renderKey = std::to_string(slot.request.volumeIndex) + "|" +
                    proto::viewToJson(job.effectiveView).dump() +
                    (job.renderOptions.refines() ? "|r" + std::to_string(job.renderOptions.refineScale) +
                                                       "x" + std::to_string(job.renderOptions.refineCounts)
                                                 : "") +
                    (job.renderOptions.slicePlanes ? "|k" : "") +
                    // A culled pair equals the accurate one, but leaves no projection to re-window: apart.
                    (job.renderOptions.windowCulled ? "|w" : "");
    job.encodeKey = job.renderKey + "|" + std::to_string(static_cast<int>(job.encoding)) + "|" +
                    std::to_string(job.jpegQuality) + "|" + (c.quality == PairQuality::Final ? "f" : "i");
    if (job.video) {
        // A frame of this session's stream only: never shared, never found in the cache.
        job.encodeKey += "|s" + std::to_string(c.id) + "v" + std::to_string(job.version);
    }
    return job;
}

std::vector<RenderJob> SessionSlots::pickJobs(int worker, Clock::time_point now,
                                              std::optional<Clock::time_point>& wakeAt, bool& woke) {
    const std::vector<Candidate> wanting = candidates(worker, now, wakeAt, woke);
    if (WorkerMetrics* m = mPlacement.metricsOf(worker)) {
        m->queue = static_cast<int64_t>(wanting.size());
    }
    if (wanting.empty()) {
        return {};
    }
    // The most overdue session goes first; every other session wanting the same render joins it.
    const auto first = std::min_element(wanting.begin(), wanting.end(),
                                        [](const Candidate& a, const Candidate& b) { return a.due < b.due; });
    std::vector<RenderJob> jobs;
    jobs.push_back(makeJob(*first));
    for (const auto& c : wanting) {
        if (c.id == first->id) {
            continue;
        }
        RenderJob j = makeJob(c);
        if (j.renderKey == jobs.front().renderKey) {
            jobs.push_back(std::move(j));
        }
    }
    for (const auto& j : jobs) {
        Slot& slot = mSlots.at(j.sessionId);
        slot.rendering = true;
        slot.pickedVersion = j.version;
        slot.finalOwed = j.quality == PairQuality::Interactive;
        if (slot.commandsSinceRender > 1) {
            mMetrics.pairsCoalesced += slot.commandsSinceRender - 1;
        }
        slot.commandsSinceRender = 0;
    }
    return jobs;
}

std::vector<SessionSlots::ShownInteractive> SessionSlots::beginEncoding(const std::vector<RenderJob>& jobs,
                                                                        bool rendered) {
    // Being encoded now: the render thread may render these sessions' next requests meanwhile.
    std::vector<ShownInteractive> toCalibrate;
    for (const RenderJob& job : jobs) {
        if (const auto it = mSlots.find(job.sessionId); it != mSlots.end()) {
            Slot& slot = it->second;
            slot.rendering = false;
            if (job.quality == PairQuality::Final && rendered && slot.lastInteractive &&
                slot.lastInteractive->viewKey == job.calibrationKey) {
                toCalibrate.push_back(std::move(*slot.lastInteractive));
                toCalibrate.back().volumeIndex = job.request.volumeIndex;
                slot.lastInteractive.reset();
            }
        }
    }
    return toCalibrate;
}

void SessionSlots::replaced(Slot& slot, const OutgoingPair& lost) {
    mMetrics.pairsReplaced++;
    if (lost.pair->header.encoding == Encoding::H264 && slot.video) {
        // A lost h264 frame breaks its stream: the next frame must be an IDR. (Not reached by
        // design: a frame in the outbox is never replaced, place() puts what follows behind it.)
        mMetrics.videoFramesReplaced++;
        slot.video->droppedFrame();
    }
}

void SessionSlots::place(Slot& slot, OutgoingPair pair) {
    const bool frameWaits = slot.outbox && slot.outbox->pair->header.encoding == Encoding::H264 && slot.video;
    std::optional<OutgoingPair>& into = frameWaits ? slot.behindFrame : slot.outbox;
    if (into) {
        replaced(slot, *into);
    }
    into = std::move(pair);
}

void SessionSlots::deliverOne(Slot& slot, const RenderJob& job, const EncodeWork& work,
                              const std::optional<proto::Error>& failure) {
    slot.error.reset();
    if (failure) {
        // Not retried until the client changes the request (pickedVersion is its version
        // already), so a bad view cannot spin; nor is a final owed for it, unless a newer
        // job has been picked since. The error replaces whatever the client has not taken.
        for (auto* untaken : {&slot.behindFrame, &slot.outbox}) {
            if (*untaken) {
                replaced(slot, **untaken);
                untaken->reset();
            }
        }
        slot.error = failure;
        if (slot.pickedVersion == job.version) {
            slot.finalOwed = false;
        }
        return;
    }
    // What this render cost tells the session's adaptive pick (a window-only re-map of a
    // cached projection says nothing about a cast's cost).
    // A final pair is a cast at step 0.
    const int castStep = job.quality == PairQuality::Final ? 0 : job.ladderStep;
    if (job.video) {
        const double ms = work.renderUs / 1000.0;
        slot.videoRenderMs = slot.videoRenderMs > 0 ? 0.8 * slot.videoRenderMs + 0.2 * ms : ms;
    }
    if (castStep >= 0 && work.images && !work.stats.fromProjectionCache) {
        slot.quality.observe(mLadder, castStep, work.renderUs / 1000.0);
        mAccurateMsByVolume[job.request.volumeIndex] = slot.quality.accurateMsEstimate();
    }
    // Step 0 is measured too when its encoding lost something.
    // (Not an h264 frame: it cannot be decoded alone, and its loss is measured as it is encoded.)
    if (job.quality == PairQuality::Interactive && !job.video &&
        (job.ladderStep > 0 || (job.ladderStep == 0 && !proto::encodingIsLossless(job.encoding)))) {
        slot.lastInteractive = ShownInteractive{job.request.volumeIndex, job.calibrationKey, job.ladderStep,
                                                work.encoded.at(job.encodeKey)};
    }
    // What the link fit predicts from: this JPEG pair's measured bytes.
    if (job.quality == PairQuality::Interactive && job.encoding == Encoding::Jpeg) {
        const EncodedPair& pair = *work.encoded.at(job.encodeKey);
        const int64_t pixels = int64_t{pair.header.width} * pair.header.height * (job.mono() ? 1 : 2);
        slot.pairBytes.observe(job.jpegQuality, pixels, pair.left.size() + pair.right.size());
    }
    // (A cached pair's header has the error reported when it was encoded; the one now is sent.)
    const auto& pair = work.encoded.at(job.encodeKey);
    // An h264 frame's header has its own measured loss in (RenderWorker::encodeVideoJob), and so
    // does a JPEG pair whose codec loss was measured as it was encoded (RenderWorker::measureCodecLoss).
    uint16_t reported = job.video ? pair->header.errorCentiCounts : job.reportedCentiCounts();
    if (job.measureCodecLoss && reported != proto::FRAME_ERROR_UNMEASURED) {
        reported = std::max(reported, pair->header.errorCentiCounts);
    }
    place(slot, OutgoingPair{pair, job.request.seq, reported});
}

bool SessionSlots::deliver(const EncodeWork& work,
                           const std::map<std::string, proto::Error>& encodeFailures) {
    bool delivered = false;
    for (std::size_t i = 0; i < work.jobs.size(); ++i) {
        const RenderJob& job = work.jobs[i];
        const auto it = mSlots.find(job.sessionId);
        if (it == mSlots.end()) {
            continue;  // closed meanwhile
        }
        std::optional<proto::Error> failure = work.failure;
        if (const auto f = encodeFailures.find(job.encodeKey); !failure && f != encodeFailures.end()) {
            failure = f->second;
        }
        deliverOne(it->second, job, work, failure);
        if (!failure && i > 0) {
            mMetrics.renderShares++;
        }
        mReady.push_back(job.sessionId);
        delivered = true;
    }
    return delivered;
}

std::vector<RenderJob> SessionSlots::retryElsewhere(int worker, std::vector<RenderJob> jobs, bool lost,
                                                    bool takeOut,
                                                    const std::function<void(int)>& wakeWorker) {
    std::vector<RenderJob> kept;
    for (RenderJob& job : jobs) {
        const auto it = mSlots.find(job.sessionId);
        if (it == mSlots.end()) {
            continue;
        }
        Slot& slot = it->second;
        int other = slot.retriedAt == job.version ? -1 : mPlacement.choose(job.request.volumeIndex, worker);
        if (other < 0 && lost && !takeOut && slot.retriedAt != job.version) {
            other = worker;
        }
        if (other < 0) {
            kept.push_back(std::move(job));
            continue;
        }
        slot.retriedAt = job.version;
        slot.rendering = false;
        mPlacement.assign(job.sessionId, other);
        slot.pickedVersion = slot.version - 1;
        if (other != worker) {
            wakeWorker(other);
        }
    }
    return kept;
}

bool SessionSlots::movedOff(const std::vector<WorkerPlacement::Move>& moves, int worker,
                            const std::string& why) {
    bool errors = false;
    for (const WorkerPlacement::Move& move : moves) {
        const auto it = mSlots.find(move.session);
        if (it == mSlots.end()) {
            continue;
        }
        Slot& slot = it->second;
        if (move.to < 0 && slot.rendering) {
            continue;  // the render in flight brings its own outcome; the next request is told
        }
        if (move.to < 0) {
            slot.outbox.reset();
            slot.behindFrame.reset();
            slot.error = proto::makeError(
                proto::ErrorCode::BackendError,
                "no render worker is left (worker " + std::to_string(worker) + ": " + why + ")");
            slot.pickedVersion = slot.version;
            slot.finalOwed = false;
            mReady.push_back(move.session);
            errors = true;
        } else if (!slot.rendering) {
            // Rendered afresh on its new worker.
            slot.pickedVersion = slot.version - 1;
            slot.firstUnrendered = Clock::now();
        }
    }
    return errors;
}

}  // namespace slabcast::session
