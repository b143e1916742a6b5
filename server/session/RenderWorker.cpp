#include "session/RenderWorker.hpp"

#include <algorithm>
#include <future>

#include "session/ThreadName.hpp"

namespace slabcast::session {

namespace {

uint32_t microseconds(std::chrono::steady_clock::duration d) {
    return static_cast<uint32_t>(std::min<int64_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(d).count(), int64_t{UINT32_MAX}));
}

double seconds(std::chrono::steady_clock::duration d) {
    return std::chrono::duration<double>(d).count();
}

uint64_t nanoseconds(std::chrono::steady_clock::duration d) {
    return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(d).count());
}

bool isBackendFailure(const proto::Error& e) {
    return e.code == proto::ErrorCode::BackendError || e.code == proto::ErrorCode::Internal;
}

}  // namespace

RenderWorker::RenderWorker(int index, Context& context)
    : mIndex(index),
      mCtx(context),
      mMetrics(context.metrics.worker(static_cast<std::size_t>(index))),
      mIdle(context.calibrations, context.ladder, context.metrics, context.idleCalibration) {}

RenderWorker::~RenderWorker() {
    join();
}

proto::Result<std::string> RenderWorker::start(const std::function<void()>& onUp) {
    std::promise<proto::Result<std::string>> ready;
    auto readyFuture = ready.get_future();
    mRenderThread = std::thread([this, &ready, &onUp] {
        nameThisThread("render-" + std::to_string(mIndex));
        // Made here, on the thread that uses it: a GL context is bound to the thread that created it.
        auto renderer = mCtx.makeRenderer(mIndex);
        if (!renderer) {
            ready.set_value(renderer.error());
            return;
        }
        mRenderer = std::move(renderer.value());
        mMetrics.up = 1;
        {
            std::lock_guard lock(mCtx.mutex);
            if (onUp) {
                onUp();
            }
            mCtx.placement.bringUp(mIndex);
        }
        ready.set_value(mRenderer->name());
        renderLoop();
        // On this thread, which its GL context is bound to; frees the device when taken out.
        mRenderer.reset();
    });
    auto result = readyFuture.get();
    if (result) {
        mEncodeThread = std::thread([this] {
            nameThisThread("encode-" + std::to_string(mIndex));
            encodeLoop();
        });
    }
    return result;
}

void RenderWorker::join() {
    if (mRenderThread.joinable()) {
        mRenderThread.join();
    }
    if (mEncodeThread.joinable()) {
        mEncodeThread.join();
    }
}

void RenderWorker::notifyAll() {
    mWakeRender.notify_all();
    mWakeEncoder.notify_all();
    mEncoderFree.notify_all();
}

void RenderWorker::wakeRenderer() {
    mWakeRender.notify_all();
}

void RenderWorker::renderLoop() {
    std::unique_lock lock(mCtx.mutex);
    while (mCtx.running && mCtx.placement.up(mIndex)) {
        if (const uint64_t evictions = mCtx.store.counts().evictions; evictions != mEvictionsSeen) {
            mEvictionsSeen = evictions;
            lock.unlock();
            const bool alive = dropEvicted();
            lock.lock();
            if (!alive) {
                break;
            }
            continue;
        }
        std::optional<Clock::time_point> wakeAt;
        bool woke = false;
        std::vector<RenderJob> jobs = mCtx.slots.pickJobs(mIndex, Clock::now(), wakeAt, woke);
        if (woke && mCtx.wake) {
            lock.unlock();
            mCtx.wake();
            lock.lock();
            continue;
        }
        if (jobs.empty() && mIdle.pending()) {
            calibrateIdle(lock);
            continue;
        }
        if (jobs.empty()) {
            if (wakeAt) {
                mWakeRender.wait_until(lock, *wakeAt);
            } else {
                mWakeRender.wait(lock);
            }
            continue;
        }
        lock.unlock();
        EncodeWork work = renderGroup(std::move(jobs));
        lock.lock();
        if (!afterRender(work, lock)) {
            continue;
        }
        // Hand over to the encoder thread (one group in flight: the render thread waits rather than
        // queue), and go on rendering the next group while it encodes.
        mEncoderFree.wait(lock, [&] { return !mEncodeSlot || !mCtx.running; });
        if (!mCtx.running) {
            break;
        }
        mEncodeSlot = std::move(work);
        mWakeEncoder.notify_one();
    }
}

EncodeWork RenderWorker::renderGroup(std::vector<RenderJob> jobs) {
    EncodeWork work;
    work.jobs = std::move(jobs);
    for (const RenderJob& job : work.jobs) {
        if (work.encoded.count(job.encodeKey)) {
            continue;
        }
        if (auto cached = mCtx.cache.find(job.encodeKey)) {
            mCtx.metrics.renderShares++;
            work.encoded[job.encodeKey] = cached;
            continue;
        }
        if (work.images) {
            continue;
        }
        const auto t0 = Clock::now();
        auto id = residentId(job.request.volumeIndex, job.volume);
        const auto injected = mCtx.faults ? mCtx.faults->beforeRender(mIndex) : std::nullopt;
        auto r = !id ? proto::Result<payload::StereoPair>(id.error())
                 : injected
                     ? proto::Result<payload::StereoPair>(*injected)
                     : mRenderer->render(id.value(), job.effectiveView, job.renderOptions, &work.stats);
        const auto dt = Clock::now() - t0;
        mMetrics.busyNs += nanoseconds(dt);
        if (!r) {
            work.failure = r.error();
            break;
        }
        work.images = std::make_shared<const payload::StereoPair>(std::move(r.value()));
        work.renderUs = microseconds(dt);
        mCtx.metrics.renders++;
        mMetrics.renders++;
        mCtx.metrics.renderSeconds.observe(seconds(dt));
        if (work.stats.fromProjectionCache) {
            mCtx.metrics.projectionCacheHits++;
        }
    }
    return work;
}

bool RenderWorker::afterRender(EncodeWork& work, std::unique_lock<std::mutex>& lock) {
    if (work.failure) {
        mMetrics.failures++;
    }
    if (!work.failure || !isBackendFailure(*work.failure)) {
        if (!work.failure && work.images) {
            mConsecutiveFailures = 0;
        }
        return true;
    }
    // The device's fault, maybe: each session is tried once more on another worker (if one is
    // up) rather than told; MAX_CONSECUTIVE_FAILURES in a row take this worker out. A lost
    // context is the renderer's end, not the request's: the worker makes its renderer again
    // at once, and a session with no other worker to go to is tried again here on the new one.
    const bool lost = isContextLost(*work.failure);
    const bool takeOut = ++mConsecutiveFailures >= MAX_CONSECUTIVE_FAILURES;
    work.jobs = mCtx.slots.retryElsewhere(mIndex, std::move(work.jobs), lost, takeOut, mCtx.wakeRenderer);
    if (takeOut) {
        const bool errors = takeOutLocked(std::to_string(mConsecutiveFailures) +
                                          " renders in a row failed, the last: " + work.failure->message);
        if (errors && mCtx.wake) {
            lock.unlock();
            mCtx.wake();
            lock.lock();
        }
    } else if (lost) {
        if (mCtx.warn) {
            mCtx.warn("render worker " + std::to_string(mIndex) + ": " + work.failure->message +
                      "; making its renderer again");
        }
        // If it cannot be made, remakeRenderer takes the worker out, which moves (or tells)
        // the sessions that were to be tried again here.
        lock.unlock();
        (void)remakeRenderer(mVolumes);
        lock.lock();
    }
    return !work.jobs.empty();
}

void RenderWorker::calibrateIdle(std::unique_lock<std::mutex>& lock) {
    const std::optional<IdleCalibrator::Task> task = mIdle.take();
    if (!task) {
        return;
    }
    lock.unlock();
    const auto t0 = Clock::now();
    std::optional<PairError> e;
    if (auto id = residentId(task->pair.volumeIndex, task->pair.volume)) {
        e = mIdle.measure(*mRenderer, *id, *task, mMetrics.busyNs);
    }
    mCtx.metrics.calibrationIdleNs += nanoseconds(Clock::now() - t0);
    lock.lock();
    if (e) {
        mIdle.record(*task, *e);
    }
}

bool RenderWorker::takeOutLocked(const std::string& why) {
    const auto moves = mCtx.placement.takeOut(mIndex);
    if (!moves) {
        return false;
    }
    if (mCtx.warn) {
        mCtx.warn("render worker " + std::to_string(mIndex) + " taken out: " + why);
    }
    const bool errors = mCtx.slots.movedOff(*moves, mIndex, why);
    mCtx.notifyWorkers();
    return errors;
}

void RenderWorker::encodeLoop() {
    payload::ImageEncoder encoder;
    std::unique_lock lock(mCtx.mutex);
    while (true) {
        // A worker taken out still encodes and delivers the group it had rendered.
        mWakeEncoder.wait(lock, [&] { return mEncodeSlot.has_value() || !mCtx.running; });
        if (!mCtx.running) {
            return;
        }
        EncodeWork work = std::move(*mEncodeSlot);
        mEncodeSlot.reset();
        // Being encoded now: the render thread may render these sessions' next requests meanwhile.
        const auto shown = mCtx.slots.beginEncoding(work.jobs, work.images != nullptr);
        mEncoderFree.notify_one();
        mCtx.notifyRenderers();
        lock.unlock();

        const auto calibrationStart = Clock::now();
        const auto calibrated = measureShown(shown, work);
        if (!shown.empty()) {
            mCtx.metrics.calibrationShownNs += nanoseconds(Clock::now() - calibrationStart);
        }
        const auto encodeFailures = encodeGroup(work, encoder);
        if (work.failure || !encodeFailures.empty()) {
            mCtx.metrics.renderErrors++;
        }

        lock.lock();
        for (const auto& [key, measurement] : calibrated) {
            mCtx.calibrations.observe(key, measurement.first, measurement.second);
        }
        for (const CodecLoss& c : mCodecLosses) {
            mCtx.calibrations.observeCodecLoss(c.key, c.scale, c.meanCounts);
        }
        mCodecLosses.clear();
        // The newest final pair, for an idle calibration while some kind of step is unmeasured.
        if (mIdle.offer(work)) {
            mCtx.notifyRenderers();
        }
        const bool delivered = mCtx.slots.deliver(work, encodeFailures);
        // The sessions' outboxes changed: their workers may have sessions to pick again.
        mCtx.notifyRenderers();
        if (delivered && mCtx.wake) {
            lock.unlock();
            mCtx.wake();
            lock.lock();
        }
    }
}

std::vector<std::pair<CalibrationKey, std::pair<int, PairError>>> RenderWorker::measureShown(
    const std::vector<SessionSlots::ShownInteractive>& shown, const EncodeWork& work) const {
    // The calibration (the volume, and what the shown pair's encoding lost), step and error.
    std::vector<std::pair<CalibrationKey, std::pair<int, PairError>>> calibrated;
    for (const SessionSlots::ShownInteractive& s : shown) {
        const proto::FrameHeader& h = s.pair->header;
        if (auto e = VolumeCalibrations::measureShown(*s.pair, *work.images, work.jobs.front().mono())) {
            calibrated.push_back({CalibrationKey::of(s.volumeIndex, h.encoding, h.quality), {s.step, *e}});
        }
    }
    return calibrated;
}

std::map<std::string, proto::Error> RenderWorker::encodeGroup(EncodeWork& work,
                                                              payload::ImageEncoder& encoder) {
    // A failed encoding fails only the sessions that wanted it (by encode key); a failed render
    // fails the whole group.
    std::map<std::string, proto::Error> encodeFailures;
    for (const RenderJob& job : work.jobs) {
        if (work.failure || work.encoded.count(job.encodeKey) || encodeFailures.count(job.encodeKey) ||
            !work.images) {
            continue;
        }
        auto pair = job.video ? encodeVideoJob(job, work) : encodeJob(job, work, encoder);
        if (!pair) {
            encodeFailures.emplace(job.encodeKey, pair.error());
            continue;
        }
        if (!job.video) {
            mCtx.cache.put(job.encodeKey, pair.value());
        }
        work.encoded[job.encodeKey] = std::move(pair.value());
    }
    return encodeFailures;
}

proto::Result<std::shared_ptr<EncodedPair>> RenderWorker::encodeJob(const RenderJob& job,
                                                                    const EncodeWork& work,
                                                                    payload::ImageEncoder& encoder) {
    const payload::StereoPair& images = *work.images;
    const auto t0 = Clock::now();
    const bool mono = job.mono();
    const auto injected = mCtx.faults ? mCtx.faults->beforeEncode() : std::nullopt;
    using Encoded = decltype(encoder.encode(images.left, job.encoding, job.jpegQuality));
    auto left = injected ? Encoded(*injected) : encoder.encode(images.left, job.encoding, job.jpegQuality);
    if (!left) {
        return left.error();
    }
    auto pair = std::make_shared<EncodedPair>();
    if (mono) {
        pair->right = left.value().bytes;
    } else {
        auto right = encoder.encode(images.right, job.encoding, job.jpegQuality);
        if (!right) {
            return right.error();
        }
        pair->right = std::move(right.value().bytes);
    }
    pair->left = std::move(left.value().bytes);
    fillHeader(job, work, left.value().bits, Clock::now() - t0, *pair);
    if (job.measureCodecLoss && !injected) {
        measureCodecLoss(job, work, *pair);
    }
    return pair;
}

void RenderWorker::measureCodecLoss(const RenderJob& job, const EncodeWork& work, EncodedPair& pair) {
    const auto t0 = Clock::now();
    // Against the images as rendered (same size): what the encoding alone lost.
    const auto loss = VolumeCalibrations::measureShown(pair, *work.images, job.mono());
    mCtx.metrics.calibrationShownNs += nanoseconds(Clock::now() - t0);
    if (!loss) {
        return;
    }
    mCodecLosses.push_back({CalibrationKey::of(job.request.volumeIndex, job.encoding, job.jpegQuality),
                            job.sentScale, loss->meanAbsCounts});
    uint16_t& reported = pair.header.errorCentiCounts;
    if (reported != proto::FRAME_ERROR_UNMEASURED) {
        reported = std::max(reported,
                            static_cast<uint16_t>(std::min(65534.0, std::round(100 * loss->meanAbsCounts))));
    }
}

proto::Result<std::shared_ptr<EncodedPair>> RenderWorker::encodeVideoJob(const RenderJob& job,
                                                                         const EncodeWork& work) {
    const auto t0 = Clock::now();
    const auto injected = mCtx.faults ? mCtx.faults->beforeEncode() : std::nullopt;
    if (injected) {
        return *injected;
    }
    const proto::View::Image& size = job.request.view.image;
    auto frame =
        job.video->encode(*work.images, job.mono(), job.videoKbps, job.videoPaceMs, size.width, size.height);
    if (!frame) {
        return frame.error();
    }
    auto pair = std::make_shared<EncodedPair>();
    pair->left = std::move(frame->bytes);
    fillHeader(job, work, 8, Clock::now() - t0, *pair);
    pair->header.width = static_cast<uint32_t>(size.width);  // the stream's size (SessionVideo::encode)
    pair->header.height = static_cast<uint32_t>(size.height);
    // The step's measured mean error (lossless calibration) plus what the codec lost in this very
    // frame: the frame's error as shown, at most (|shown - accurate| <= |shown - rendered| +
    // |rendered - accurate|) where the step's mean is this frame's.
    if (pair->header.errorCentiCounts != proto::FRAME_ERROR_UNMEASURED) {
        pair->header.errorCentiCounts = static_cast<uint16_t>(
            std::min(65534.0, pair->header.errorCentiCounts + std::round(100 * frame->lossCounts)));
    }
    if (frame->keyframe) {
        pair->header.flags |= proto::FRAME_KEYFRAME;
        mCtx.metrics.videoKeyframes++;
    }
    return pair;
}

void RenderWorker::fillHeader(const RenderJob& job, const EncodeWork& work, int bits,
                              std::chrono::steady_clock::duration encodeDt, EncodedPair& pair) {
    const payload::StereoPair& images = *work.images;
    mCtx.metrics.encodeSeconds.observe(seconds(encodeDt));
    proto::FrameHeader& h = pair.header;
    h.width = static_cast<uint32_t>(images.left.width);
    h.height = static_cast<uint32_t>(images.left.height);
    h.bits = static_cast<uint8_t>(bits);
    h.encoding = job.encoding;
    h.flags = static_cast<uint8_t>((job.quality == PairQuality::Final ? proto::FRAME_FINAL : 0) |
                                   (job.mono() ? proto::FRAME_MONO : 0) |
                                   (work.stats.fromProjectionCache ? proto::FRAME_CACHED_PROJECTION : 0));
    h.quality = static_cast<uint8_t>(job.jpegQuality);
    h.leftBytes = static_cast<uint32_t>(pair.left.size());
    h.rightBytes = static_cast<uint32_t>(pair.right.size());
    h.renderUs = work.renderUs;
    h.encodeUs = microseconds(encodeDt);
    // The ladder step (0, the accurate setting, for final pairs) and its measured mean error.
    const int step = job.quality == PairQuality::Final ? 0 : job.ladderStep;
    h.setting = step < 0 ? proto::FRAME_SETTING_UNMEASURED : static_cast<uint8_t>(step);
    h.errorCentiCounts = job.reportedCentiCounts();
}

proto::Result<int> RenderWorker::residentId(int volumeIndex, const std::shared_ptr<const volume::Volume>& v) {
    if (const auto it = mRendererIds.find(volumeIndex); it != mRendererIds.end()) {
        return it->second;
    }
    auto id = mRenderer->addVolume(v);
    if (!id) {
        return id.error();
    }
    mRendererIds[volumeIndex] = id.value();
    mVolumes[volumeIndex] = v;
    updateResidentBytes();
    std::lock_guard lock(mCtx.mutex);
    mCtx.placement.hold(mIndex, volumeIndex);
    return id;
}

void RenderWorker::updateResidentBytes() {
    uint64_t bytes = 0;
    for (const auto& [index, v] : mVolumes) {
        bytes += VolumeStore::bytesOf(*v);
    }
    mMetrics.residentBytes = bytes;
}

bool RenderWorker::dropEvicted() {
    std::map<int, std::shared_ptr<const volume::Volume>> keep;
    for (const auto& [index, v] : mVolumes) {
        if (mCtx.store.resident(index)) {
            keep.emplace(index, v);
        }
    }
    if (keep.size() == mVolumes.size()) {
        return true;
    }
    return remakeRenderer(std::move(keep));
}

bool RenderWorker::remakeRenderer(std::map<int, std::shared_ptr<const volume::Volume>> keep) {
    // The old renderer goes first, so that its device memory is free for the new one.
    mRenderer.reset();
    mRendererIds.clear();
    mVolumes.clear();
    {
        std::lock_guard lock(mCtx.mutex);
        mCtx.placement.dropHeld(mIndex);
    }
    updateResidentBytes();
    auto renderer = mCtx.makeRenderer(mIndex);
    if (!renderer) {
        mMetrics.failures++;
        std::lock_guard lock(mCtx.mutex);
        if (takeOutLocked("its renderer could not be made again: " + renderer.error().message) && mCtx.wake) {
            mCtx.wake();
        }
        return false;
    }
    mRenderer = std::move(renderer.value());
    if (mCtx.faults) {
        mCtx.faults->rendererMade(mIndex);
    }
    for (const auto& [index, v] : keep) {
        (void)residentId(index, v);  // a volume that fails now is uploaded again when next needed
    }
    return true;
}

}  // namespace slabcast::session
