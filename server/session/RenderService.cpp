#include "session/RenderService.hpp"

#include <algorithm>
#include <cmath>
#include <future>

#include <nlohmann/json.hpp>

#include "session/FaultInjection.hpp"
#include "slabcast/payload/ImageDecoder.hpp"
#include "slabcast/payload/ImageEncoder.hpp"
#include "slabcast/proto/ViewCodec.hpp"
#include "volume/VolumeLoader.hpp"

namespace slabcast::session {

using proto::Encoding;

namespace {

// Encoded pairs kept for sessions arriving at a state just rendered for another.
constexpr std::size_t CACHE_BYTES = 64u << 20;
constexpr std::size_t CACHE_ENTRIES = 32;

uint32_t microseconds(std::chrono::steady_clock::duration d) {
    return static_cast<uint32_t>(std::min<int64_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(d).count(), int64_t{UINT32_MAX}));
}

double seconds(std::chrono::steady_clock::duration d) {
    return std::chrono::duration<double>(d).count();
}

bool isBackendFailure(const proto::Error& e) {
    return e.code == proto::ErrorCode::BackendError || e.code == proto::ErrorCode::Internal;
}

}  // namespace

RenderService::RenderService(const Catalog& catalog, ServerMetrics& metrics, RendererMaker makeRenderer,
                             RenderServiceOptions options)
    : mCatalog(catalog),
      mMetrics(metrics),
      mMakeRenderer(std::move(makeRenderer)),
      mOptions(std::move(options)),
      mIdleFinal(mOptions.idleFinal),
      mLadder(mOptions.ladder),
      mStore(
          catalog, mOptions.residentBudgetBytes,
          mOptions.loader ? mOptions.loader
                          : [](const std::string& source) { return volume::loadVolume(source); }) {
    mOptions.workers = std::max(1, mOptions.workers);
}

RenderService::~RenderService() {
    stop();
}

proto::Result<std::string> RenderService::start(std::function<void()> wake) {
    mWake = std::move(wake);
    mStore.setOnChange([this] { onStoreChange(); });
    // --volume sources at start (an unreadable one is a start-up error); the catalogue too with preload
    // (one that fails is served as an error to whoever opens it).
    for (std::size_t i = 0; i < mCatalog.entries().size(); ++i) {
        const CatalogEntry& entry = mCatalog.entries()[i];
        if (entry.listed && !mOptions.preload) {
            continue;
        }
        auto loaded = mStore.loadNow(static_cast<int>(i));
        if (!loaded && !entry.listed) {
            return loaded.error();
        }
        if (!loaded && mOptions.warn) {
            mOptions.warn(loaded.error().message);
        }
    }
    mStore.startLoader();
    {
        std::lock_guard lock(mMutex);
        mRunning = true;
    }
    mMetrics.setWorkerCount(static_cast<std::size_t>(mOptions.workers));
    if (mWorkers.empty()) {
        for (int i = 0; i < mOptions.workers; ++i) {
            auto worker = std::make_unique<Worker>();
            worker->index = i;
            worker->metrics = &mMetrics.worker(static_cast<std::size_t>(i));
            mWorkers.push_back(std::move(worker));
        }
    }
    std::string firstName;
    std::string failures;
    for (int i = 0; i < mOptions.workers; ++i) {
        Worker& w = *mWorkers[static_cast<std::size_t>(i)];
        // One worker at a time: the first may probe the backends (--backend auto), and the others then
        // use its choice (ServerCommand), on a machine the probe had to itself.
        std::promise<proto::Result<std::string>> ready;
        auto readyFuture = ready.get_future();
        w.renderThread = std::thread([this, &w, &ready, &firstName] {
            // Made here, on the thread that uses it: a GL context is bound to the thread that created it.
            auto renderer = mMakeRenderer(w.index);
            if (!renderer) {
                ready.set_value(renderer.error());
                return;
            }
            w.renderer = std::move(renderer.value());
            w.metrics->up = 1;
            {
                std::lock_guard lock(mMutex);
                // The first renderer up says which backend serves; no worker has rendered yet, and
                // the workers after this one start once ready is set.
                if (firstName.empty() && mOptions.chooseLadder) {
                    mLadder = mOptions.chooseLadder();
                }
                w.up = true;
            }
            ready.set_value(w.renderer->name());
            renderLoop(w);
            // On this thread, which its GL context is bound to; frees the device when taken out.
            w.renderer.reset();
        });
        auto result = readyFuture.get();
        if (!result) {
            w.metrics->failures++;
            failures += (failures.empty() ? "" : "; ") + ("worker " + std::to_string(i) + ": ") +
                        result.error().message;
            if (mOptions.warn) {
                mOptions.warn("render worker " + std::to_string(i) +
                              " did not start: " + result.error().message);
            }
            continue;
        }
        const std::string device =
            static_cast<std::size_t>(i) < mOptions.devices.size() && !mOptions.devices[i].empty()
                ? mOptions.devices[static_cast<std::size_t>(i)]
                : result.value();
        mMetrics.setWorkerDevice(static_cast<std::size_t>(i), device);
        w.encodeThread = std::thread([this, &w] { encodeLoop(w); });
        if (firstName.empty()) {
            firstName = result.value();
        }
    }
    if (firstName.empty()) {
        stop();
        return proto::makeError(proto::ErrorCode::BackendError,
                                "no render worker started (" + failures + ")");
    }
    updateStoreMetrics();
    return firstName;
}

void RenderService::stop() {
    {
        std::lock_guard lock(mMutex);
        mRunning = false;
    }
    notifyWorkers();
    for (auto& w : mWorkers) {
        if (w->renderThread.joinable()) {
            w->renderThread.join();
        }
        if (w->encodeThread.joinable()) {
            w->encodeThread.join();
        }
    }
    mStore.stopLoader();
}

void RenderService::notifyWorkers() {
    // The list is made in start() before any thread that calls this exists, and fixed from then on.
    for (auto& w : mWorkers) {
        w->wakeRender.notify_all();
        w->wakeEncoder.notify_all();
        w->encoderFree.notify_all();
    }
}

void RenderService::notifyRenderers() {
    for (auto& w : mWorkers) {
        w->wakeRender.notify_all();
    }
}

void RenderService::updateStoreMetrics() {
    const auto counts = mStore.counts();
    mMetrics.volumeLoads = counts.loads;
    mMetrics.volumeLoadFailures = counts.failures;
    mMetrics.volumeEvictions = counts.evictions;
    mMetrics.volumesResidentBytes = counts.residentBytes;
}

void RenderService::onStoreChange() {
    updateStoreMetrics();
    // Taking the lock orders this after any worker's look at the store and before its wait, so the
    // wake-up is not lost.
    { std::lock_guard lock(mMutex); }
    notifyRenderers();
}

int RenderService::chooseWorker(int volumeIndex, int exclude) const {
    std::vector<int> sessionsOfVolume(mWorkers.size(), 0);
    for (const auto& [id, slot] : mSlots) {
        if (slot.worker >= 0 && slot.request.volumeIndex == volumeIndex) {
            sessionsOfVolume[static_cast<std::size_t>(slot.worker)]++;
        }
    }
    int least = -1, holder = -1;
    for (const auto& w : mWorkers) {
        if (!w->up || w->index == exclude) {
            continue;
        }
        if (least < 0 || w->sessions < mWorkers[static_cast<std::size_t>(least)]->sessions) {
            least = w->index;
        }
        const bool holds =
            w->held.count(volumeIndex) || sessionsOfVolume[static_cast<std::size_t>(w->index)] > 0;
        if (holds && (holder < 0 || w->sessions < mWorkers[static_cast<std::size_t>(holder)]->sessions)) {
            holder = w->index;
        }
    }
    if (holder >= 0 && mWorkers[static_cast<std::size_t>(holder)]->sessions <=
                           mWorkers[static_cast<std::size_t>(least)]->sessions + 1) {
        return holder;
    }
    return least;
}

void RenderService::assign(Slot& slot, int worker) {
    if (slot.worker >= 0) {
        Worker& old = *mWorkers[static_cast<std::size_t>(slot.worker)];
        old.sessions--;
        old.metrics->sessions = old.sessions;
    }
    slot.worker = worker;
    if (worker >= 0) {
        Worker& w = *mWorkers[static_cast<std::size_t>(worker)];
        w.sessions++;
        w.metrics->sessions = w.sessions;
    }
}

bool RenderService::takeOutLocked(Worker& w, const std::string& why) {
    if (!w.up) {
        return false;
    }
    w.up = false;
    w.metrics->up = 0;
    if (mOptions.warn) {
        mOptions.warn("render worker " + std::to_string(w.index) + " taken out: " + why);
    }
    bool errors = false;
    for (auto& [id, slot] : mSlots) {
        if (slot.worker != w.index) {
            continue;
        }
        const int to = chooseWorker(slot.request.volumeIndex, w.index);
        assign(slot, to);
        if (to < 0 && slot.rendering) {
            continue;  // the render in flight brings its own outcome; the next request is told
        }
        if (to < 0) {
            slot.outbox.reset();
            slot.error = proto::makeError(
                proto::ErrorCode::BackendError,
                "no render worker is left (worker " + std::to_string(w.index) + ": " + why + ")");
            slot.pickedVersion = slot.version;
            slot.finalOwed = false;
            mReady.push_back(id);
            errors = true;
        } else if (!slot.rendering) {
            // Rendered afresh on its new worker.
            slot.pickedVersion = slot.version - 1;
            slot.firstUnrendered = Clock::now();
        }
    }
    notifyWorkers();
    return errors;
}

uint64_t RenderService::addSession() {
    std::lock_guard lock(mMutex);
    const uint64_t id = mNextSession++;
    mSlots.emplace(id, Slot{});
    return id;
}

void RenderService::removeSession(uint64_t id) {
    std::lock_guard lock(mMutex);
    const auto it = mSlots.find(id);
    if (it == mSlots.end()) {
        return;
    }
    assign(it->second, -1);
    const int volumeIndex = it->second.request.volumeIndex;
    mSlots.erase(it);
    if (volumeIndex >= 0 && mStore.release(volumeIndex)) {
        updateStoreMetrics();
        notifyWorkers();
    }
}

void RenderService::submit(uint64_t id, const SessionRequest& request, bool isCommand) {
    bool noWorker = false;
    {
        std::lock_guard lock(mMutex);
        const auto it = mSlots.find(id);
        if (it == mSlots.end()) {
            return;
        }
        Slot& slot = it->second;
        const auto now = Clock::now();
        if (slot.version == slot.pickedVersion) {
            slot.firstUnrendered = now;
        }
        const int before = slot.request.volumeIndex;
        slot.request = request;
        ++slot.version;
        if (isCommand) {
            slot.lastCommand = now;
            ++slot.commandsSinceRender;
        }
        if (request.volumeIndex >= 0) {
            if (request.volumeIndex != before) {
                mStore.retain(request.volumeIndex);
                if (before >= 0 && mStore.release(before)) {
                    updateStoreMetrics();
                    notifyWorkers();
                }
            }
            // An open (or settings) tries a failed load again; a view command does not.
            mStore.want(request.volumeIndex, !isCommand);
            const bool workerUp = slot.worker >= 0 && mWorkers[static_cast<std::size_t>(slot.worker)]->up;
            if (request.volumeIndex != before || !workerUp) {
                assign(slot, -1);  // so that it does not count as a session of the volume where it was
                assign(slot, chooseWorker(request.volumeIndex, -1));
            }
            if (slot.worker < 0) {
                slot.error = proto::makeError(proto::ErrorCode::BackendError,
                                              "no render worker is left to render this");
                slot.pickedVersion = slot.version;
                mReady.push_back(id);
                noWorker = true;
            } else {
                mWorkers[static_cast<std::size_t>(slot.worker)]->wakeRender.notify_all();
            }
        }
    }
    if (noWorker && mWake) {
        mWake();
    }
}

RenderService::Delivery RenderService::take(uint64_t id) {
    Delivery d;
    std::lock_guard lock(mMutex);
    const auto it = mSlots.find(id);
    if (it == mSlots.end()) {
        return d;
    }
    d.pair = std::move(it->second.outbox);
    d.error = std::move(it->second.error);
    it->second.outbox.reset();
    it->second.error.reset();
    // The outbox is empty again: the worker may make this session's next pair.
    if (it->second.worker >= 0) {
        mWorkers[static_cast<std::size_t>(it->second.worker)]->wakeRender.notify_all();
    }
    return d;
}

std::vector<uint64_t> RenderService::takeReady() {
    std::lock_guard lock(mMutex);
    std::vector<uint64_t> out;
    out.swap(mReady);
    return out;
}

nlohmann::json RenderService::volumesJson() const {
    return mStore.toJson();
}

int RenderService::workerOf(uint64_t id) const {
    std::lock_guard lock(mMutex);
    const auto it = mSlots.find(id);
    return it == mSlots.end() ? -1 : it->second.worker;
}

int RenderService::workersUp() const {
    std::lock_guard lock(mMutex);
    int n = 0;
    for (const auto& w : mWorkers) {
        n += w->up ? 1 : 0;
    }
    return n;
}

std::vector<RenderService::Job> RenderService::pickJobs(Worker& w, Clock::time_point now,
                                                        std::optional<Clock::time_point>& wakeAt,
                                                        bool& woke) {
    struct Candidate {
        uint64_t id;
        Quality quality;
        Clock::time_point due;
        std::shared_ptr<const volume::Volume> volume;
    };
    std::vector<Candidate> candidates;
    for (auto& [id, slot] : mSlots) {
        // Not while one of its renders is in progress or waiting for the encoder, nor while the
        // client has not taken its last pair (a slow reader costs no renders).
        if (slot.worker != w.index || slot.request.volumeIndex < 0 || slot.rendering || slot.outbox ||
            slot.error) {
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
            candidates.push_back({id, interactive ? Quality::Interactive : Quality::Final,
                                  slot.firstUnrendered, state.volume});
        } else if (slot.finalOwed) {
            if (idle) {
                candidates.push_back({id, Quality::Final, finalAt, state.volume});
            } else if (!wakeAt || finalAt < *wakeAt) {
                wakeAt = finalAt;
            }
        }
    }
    w.metrics->queue = static_cast<int64_t>(candidates.size());
    if (candidates.empty()) {
        return {};
    }
    auto makeJob = [&](const Candidate& c) {
        Slot& slot = mSlots.at(c.id);
        Job job;
        job.sessionId = c.id;
        job.version = slot.version;
        job.quality = c.quality;
        job.request = slot.request;
        job.volume = c.volume;
        job.effectiveView = slot.request.view;
        const StreamSettings& s = slot.request.settings;
        if (c.quality == Quality::Interactive) {
            const InteractiveQuality::Target target{s.interactiveTargetMs, s.maxErrorCounts};
            render::QualitySetting setting{s.interactiveScale, s.interactivePlaneStep,
                                           s.interactiveRefineCounts, s.interactiveSliceKnots,
                                           s.interactiveWindowCull};
            // A lossy interactive encoding makes even the accurate step's interactive pairs inexact.
            const bool lossy = !proto::encodingIsLossless(s.interactiveEncoding);
            const std::vector<double> errors =
                mCalibration[calibrationKey(slot.request.volumeIndex, s.interactiveEncoding, s.jpegQuality)]
                    .errors(mLadder, lossy);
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
            if (job.ladderStep >= 0) {
                job.errorCounts = errors[static_cast<std::size_t>(job.ladderStep)];
            }
            job.effectiveView = render::applySetting(slot.request.view, setting);
            job.renderOptions = render::renderOptions(setting);
            job.encoding = s.interactiveEncoding;
        } else {
            job.encoding = s.finalEncoding;
        }
        job.jpegQuality = job.encoding == Encoding::Jpeg ? s.jpegQuality : 0;
        job.calibrationKey =
            std::to_string(slot.request.volumeIndex) + "|" + proto::viewToJson(slot.request.view).dump();
        // A refined, slice-knot or culled pair has the view's size and samples: the key tells it from
        // the accurate render of the view.
        job.renderKey =
            std::to_string(slot.request.volumeIndex) + "|" + proto::viewToJson(job.effectiveView).dump() +
            (job.renderOptions.refines() ? "|r" + std::to_string(job.renderOptions.refineScale) + "x" +
                                               std::to_string(job.renderOptions.refineCounts)
                                         : "") +
            (job.renderOptions.slicePlanes ? "|k" : "") +
            // A culled pair equals the accurate one, but leaves no projection to re-window: apart.
            (job.renderOptions.windowCulled ? "|w" : "");
        job.encodeKey = job.renderKey + "|" + std::to_string(static_cast<int>(job.encoding)) + "|" +
                        std::to_string(job.jpegQuality) + "|" + (c.quality == Quality::Final ? "f" : "i");
        return job;
    };
    // The most overdue session goes first; every other session wanting the same render joins it.
    const auto first = std::min_element(candidates.begin(), candidates.end(),
                                        [](const Candidate& a, const Candidate& b) { return a.due < b.due; });
    std::vector<Job> jobs;
    jobs.push_back(makeJob(*first));
    for (const auto& c : candidates) {
        if (c.id == first->id) {
            continue;
        }
        Job j = makeJob(c);
        if (j.renderKey == jobs.front().renderKey) {
            jobs.push_back(std::move(j));
        }
    }
    for (const auto& j : jobs) {
        Slot& slot = mSlots.at(j.sessionId);
        slot.rendering = true;
        slot.pickedVersion = j.version;
        slot.finalOwed = j.quality == Quality::Interactive;
        if (slot.commandsSinceRender > 1) {
            mMetrics.pairsCoalesced += slot.commandsSinceRender - 1;
        }
        slot.commandsSinceRender = 0;
    }
    return jobs;
}

std::shared_ptr<const EncodedPair> RenderService::findCached(const std::string& key) {
    std::lock_guard lock(mCacheMutex);
    for (auto it = mCache.begin(); it != mCache.end(); ++it) {
        if (it->first == key) {
            mCache.splice(mCache.begin(), mCache, it);
            return mCache.front().second;
        }
    }
    return nullptr;
}

void RenderService::putCached(const std::string& key, std::shared_ptr<const EncodedPair> pair) {
    std::lock_guard lock(mCacheMutex);
    mCacheBytes += pair->left.size() + pair->right.size();
    mCache.emplace_front(key, std::move(pair));
    while (!mCache.empty() && (mCacheBytes > CACHE_BYTES || mCache.size() > CACHE_ENTRIES)) {
        mCacheBytes -= mCache.back().second->left.size() + mCache.back().second->right.size();
        mCache.pop_back();
    }
}

proto::Result<int> RenderService::residentId(Worker& w, int volumeIndex,
                                             const std::shared_ptr<const volume::Volume>& v) {
    if (const auto it = w.rendererIds.find(volumeIndex); it != w.rendererIds.end()) {
        return it->second;
    }
    auto id = w.renderer->addVolume(v);
    if (!id) {
        return id.error();
    }
    w.rendererIds[volumeIndex] = id.value();
    w.volumes[volumeIndex] = v;
    updateResidentBytes(w);
    std::lock_guard lock(mMutex);
    w.held.insert(volumeIndex);
    return id;
}

void RenderService::updateResidentBytes(Worker& w) {
    uint64_t bytes = 0;
    for (const auto& [index, v] : w.volumes) {
        bytes += VolumeStore::bytesOf(*v);
    }
    w.metrics->residentBytes = bytes;
}

bool RenderService::dropEvicted(Worker& w) {
    std::map<int, std::shared_ptr<const volume::Volume>> keep;
    for (const auto& [index, v] : w.volumes) {
        if (mStore.resident(index)) {
            keep.emplace(index, v);
        }
    }
    if (keep.size() == w.volumes.size()) {
        return true;
    }
    return remakeRenderer(w, std::move(keep));
}

bool RenderService::remakeRenderer(Worker& w, std::map<int, std::shared_ptr<const volume::Volume>> keep) {
    // The old renderer goes first, so that its device memory is free for the new one.
    w.renderer.reset();
    w.rendererIds.clear();
    w.volumes.clear();
    {
        std::lock_guard lock(mMutex);
        w.held.clear();
    }
    updateResidentBytes(w);
    auto renderer = mMakeRenderer(w.index);
    if (!renderer) {
        w.metrics->failures++;
        std::lock_guard lock(mMutex);
        if (takeOutLocked(w, "its renderer could not be made again: " + renderer.error().message) && mWake) {
            mWake();
        }
        return false;
    }
    w.renderer = std::move(renderer.value());
    if (mOptions.faults) {
        mOptions.faults->rendererMade(w.index);
    }
    for (const auto& [index, v] : keep) {
        (void)residentId(w, index, v);  // a volume that fails now is uploaded again when next needed
    }
    return true;
}

void RenderService::renderLoop(Worker& w) {
    std::unique_lock lock(mMutex);
    while (mRunning && w.up) {
        if (const uint64_t evictions = mStore.counts().evictions; evictions != w.evictionsSeen) {
            w.evictionsSeen = evictions;
            lock.unlock();
            const bool alive = dropEvicted(w);
            lock.lock();
            if (!alive) {
                break;
            }
            continue;
        }
        std::optional<Clock::time_point> wakeAt;
        bool woke = false;
        std::vector<Job> jobs = pickJobs(w, Clock::now(), wakeAt, woke);
        if (woke && mWake) {
            lock.unlock();
            mWake();
            lock.lock();
            continue;
        }
        if (jobs.empty() && w.idleCalibration) {
            IdleCalibration c = std::move(*w.idleCalibration);
            w.idleCalibration.reset();
            const CalibrationKey key = calibrationKey(c.volumeIndex, c.encoding, c.jpegQuality);
            const std::optional<int> step = mCalibration[key].nextToMeasure(mLadder);
            if (step) {
                lock.unlock();
                const std::optional<PairError> e = measureIdle(w, c, *step);
                lock.lock();
                if (e) {
                    mMetrics.idleCalibrations++;
                    observeError(key, *step, *e);
                }
            }
            continue;
        }
        if (jobs.empty()) {
            if (wakeAt) {
                w.wakeRender.wait_until(lock, *wakeAt);
            } else {
                w.wakeRender.wait(lock);
            }
            continue;
        }
        lock.unlock();

        // One render for the group, unless every encoding it needs is in the cache.
        EncodeWork work;
        work.jobs = std::move(jobs);
        for (const Job& job : work.jobs) {
            if (work.encoded.count(job.encodeKey)) {
                continue;
            }
            if (auto cached = findCached(job.encodeKey)) {
                mMetrics.renderShares++;
                work.encoded[job.encodeKey] = cached;
                continue;
            }
            if (!work.images) {
                const auto t0 = Clock::now();
                auto id = residentId(w, job.request.volumeIndex, job.volume);
                const auto injected = mOptions.faults ? mOptions.faults->beforeRender(w.index) : std::nullopt;
                auto r = !id        ? proto::Result<payload::StereoPair>(id.error())
                         : injected ? proto::Result<payload::StereoPair>(*injected)
                                    : w.renderer->render(id.value(), job.effectiveView, job.renderOptions,
                                                         &work.stats);
                const auto dt = Clock::now() - t0;
                w.metrics->busyNs +=
                    static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(dt).count());
                if (!r) {
                    work.failure = r.error();
                    break;
                }
                work.images = std::move(r.value());
                work.renderUs = microseconds(dt);
                mMetrics.renders++;
                w.metrics->renders++;
                mMetrics.renderSeconds.observe(seconds(dt));
                if (work.stats.fromProjectionCache) {
                    mMetrics.projectionCacheHits++;
                }
            }
        }

        lock.lock();
        if (work.failure) {
            w.metrics->failures++;
        }
        if (work.failure && isBackendFailure(*work.failure)) {
            // The device's fault, maybe: each session is tried once more on another worker (if one is
            // up) rather than told; MAX_CONSECUTIVE_FAILURES in a row take this worker out. A lost
            // context is the renderer's end, not the request's: the worker makes its renderer again
            // at once, and a session with no other worker to go to is tried again here on the new one.
            const bool lost = isContextLost(*work.failure);
            const bool takeOut = ++w.consecutiveFailures >= MAX_CONSECUTIVE_FAILURES;
            std::vector<Job> kept;
            for (Job& job : work.jobs) {
                const auto it = mSlots.find(job.sessionId);
                if (it == mSlots.end()) {
                    continue;
                }
                Slot& slot = it->second;
                int other =
                    slot.retriedAt == job.version ? -1 : chooseWorker(job.request.volumeIndex, w.index);
                if (other < 0 && lost && !takeOut && slot.retriedAt != job.version) {
                    other = w.index;
                }
                if (other < 0) {
                    kept.push_back(std::move(job));
                    continue;
                }
                slot.retriedAt = job.version;
                slot.rendering = false;
                assign(slot, other);
                slot.pickedVersion = slot.version - 1;
                if (other != w.index) {
                    mWorkers[static_cast<std::size_t>(other)]->wakeRender.notify_all();
                }
            }
            work.jobs = std::move(kept);
            if (takeOut) {
                const bool errors =
                    takeOutLocked(w, std::to_string(w.consecutiveFailures) +
                                         " renders in a row failed, the last: " + work.failure->message);
                if (errors && mWake) {
                    lock.unlock();
                    mWake();
                    lock.lock();
                }
            } else if (lost) {
                if (mOptions.warn) {
                    mOptions.warn("render worker " + std::to_string(w.index) + ": " + work.failure->message +
                                  "; making its renderer again");
                }
                // If it cannot be made, remakeRenderer takes the worker out, which moves (or tells)
                // the sessions that were to be tried again here.
                lock.unlock();
                (void)remakeRenderer(w, w.volumes);
                lock.lock();
            }
            if (work.jobs.empty()) {
                continue;
            }
        } else if (!work.failure && work.images) {
            w.consecutiveFailures = 0;
        }

        // Hand over to the encoder thread (one group in flight: the render thread waits rather than
        // queue), and go on rendering the next group while it encodes.
        w.encoderFree.wait(lock, [&] { return !w.encodeSlot || !mRunning; });
        if (!mRunning) {
            break;
        }
        w.encodeSlot = std::move(work);
        w.wakeEncoder.notify_one();
    }
}

uint16_t RenderService::reportedCentiCounts(const Job& job) {
    if (job.quality == Quality::Final) {
        return 0;
    }
    // Step 0's error is 0 unless the interactive encoding is lossy (ErrorCalibration::errors).
    return job.ladderStep < 0 ? proto::FRAME_ERROR_UNMEASURED
                              : static_cast<uint16_t>(std::min(65534.0, std::round(100 * job.errorCounts)));
}

RenderService::CalibrationKey RenderService::calibrationKey(int volumeIndex,
                                                            proto::Encoding interactiveEncoding,
                                                            int jpegQuality) {
    return {volumeIndex,
            proto::encodingIsLossless(interactiveEncoding) ? 0 : std::clamp(jpegQuality, 1, 100)};
}

std::string RenderService::CalibrationKey::label() const {
    return loss == 0 ? "lossless" : "jpeg" + std::to_string(loss);
}

void RenderService::observeError(const CalibrationKey& key, int step, const PairError& error) {
    ErrorCalibration& calibration = mCalibration[key];
    calibration.observe(step, error);
    std::vector<int> measurements;
    for (std::size_t i = 0; i < mLadder.steps().size(); ++i) {
        measurements.push_back(calibration.samples(static_cast<int>(i)));
    }
    mMetrics.setVolumeErrors(mCatalog.entries().at(static_cast<std::size_t>(key.volumeIndex)).id, key.label(),
                             calibration.errors(mLadder, key.loss != 0), std::move(measurements));
}

std::optional<PairError> RenderService::measureIdle(Worker& w, const IdleCalibration& c, int step) {
    const render::QualitySetting& setting = mLadder.steps().at(static_cast<std::size_t>(step)).setting;
    auto id = residentId(w, c.volumeIndex, c.volume);
    if (!id) {
        return std::nullopt;
    }
    const auto t0 = Clock::now();
    // Not through the projection cache: a one-off measurement must not evict the entries that the
    // sessions' window drags re-map.
    auto pair = w.renderer->render(*id, render::applySetting(c.view, setting),
                                   render::renderOptions(setting, {.useProjectionCache = false}));
    w.metrics->busyNs += static_cast<uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t0).count());
    if (!pair) {
        return std::nullopt;
    }
    // Through the session's interactive encoding and back, as its client would show the pair.
    const bool mono = c.view.stereo.parallaxDeg == 0;
    payload::ImageEncoder encoder;
    payload::StereoPair shown;
    for (int eye = 0; eye < (mono ? 1 : 2); ++eye) {
        const payload::GreyImage& image = eye == 0 ? pair->left : pair->right;
        const int quality = c.encoding == proto::Encoding::Jpeg ? c.jpegQuality : 0;
        auto bytes = encoder.encode(image, c.encoding, quality);
        if (!bytes) {
            return std::nullopt;
        }
        auto back =
            payload::ImageDecoder::decode(bytes->bytes, c.encoding, image.width, image.height, bytes->bits);
        if (!back) {
            return std::nullopt;
        }
        (eye == 0 ? shown.left : shown.right) = std::move(*back);
    }
    auto e = shownPairError(shown, *c.accurate, mono);
    return e ? std::optional<PairError>(*e) : std::nullopt;
}

void RenderService::encodeLoop(Worker& w) {
    payload::ImageEncoder encoder;
    std::unique_lock lock(mMutex);
    while (true) {
        // A worker taken out still encodes and delivers the group it had rendered.
        w.wakeEncoder.wait(lock, [&] { return w.encodeSlot.has_value() || !mRunning; });
        if (!mRunning) {
            return;
        }
        EncodeWork work = std::move(*w.encodeSlot);
        w.encodeSlot.reset();
        // Being encoded now: the render thread may render these sessions' next requests meanwhile.
        // A final pair of the view a session's last interactive pair showed measures that pair's step.
        std::vector<std::pair<int, Slot::ShownInteractive>> toCalibrate;  // volume index, the pair
        for (const Job& job : work.jobs) {
            if (const auto it = mSlots.find(job.sessionId); it != mSlots.end()) {
                Slot& slot = it->second;
                slot.rendering = false;
                if (job.quality == Quality::Final && work.images && slot.lastInteractive &&
                    slot.lastInteractive->viewKey == job.calibrationKey) {
                    toCalibrate.emplace_back(job.request.volumeIndex, std::move(*slot.lastInteractive));
                    slot.lastInteractive.reset();
                }
            }
        }
        w.encoderFree.notify_one();
        notifyRenderers();
        lock.unlock();

        // The calibration (the volume, and what the shown pair's encoding lost), step and error.
        std::vector<std::pair<CalibrationKey, std::pair<int, PairError>>> calibrated;
        for (const auto& [volumeIndex, shown] : toCalibrate) {
            const bool mono = work.jobs.front().effectiveView.stereo.parallaxDeg == 0;
            // Decoded as the client decodes it, once a drag (here, not for every interactive pair).
            const proto::FrameHeader& h = shown.pair->header;
            auto decode = [&](const std::vector<uint8_t>& bytes) {
                return payload::ImageDecoder::decode(bytes, h.encoding, static_cast<int>(h.width),
                                                     static_cast<int>(h.height), h.bits);
            };
            auto left = decode(shown.pair->left);
            auto right = decode(shown.pair->right);
            if (!left || !right) {
                continue;
            }
            const payload::StereoPair shownImages{std::move(*left), std::move(*right)};
            if (auto e = shownPairError(shownImages, *work.images, mono)) {
                calibrated.push_back({calibrationKey(volumeIndex, h.encoding, h.quality), {shown.step, *e}});
            }
        }
        // A failed encoding fails only the sessions that wanted it (by encode key); a failed render
        // fails the whole group.
        std::map<std::string, proto::Error> encodeFailures;
        for (const Job& job : work.jobs) {
            if (work.failure || work.encoded.count(job.encodeKey) || encodeFailures.count(job.encodeKey) ||
                !work.images) {
                continue;
            }
            const payload::StereoPair& images = *work.images;
            const auto t0 = Clock::now();
            const bool mono = job.effectiveView.stereo.parallaxDeg == 0;
            const auto injected = mOptions.faults ? mOptions.faults->beforeEncode() : std::nullopt;
            using Encoded = decltype(encoder.encode(images.left, job.encoding, job.jpegQuality));
            auto left =
                injected ? Encoded(*injected) : encoder.encode(images.left, job.encoding, job.jpegQuality);
            if (!left) {
                encodeFailures.emplace(job.encodeKey, left.error());
                continue;
            }
            auto pair = std::make_shared<EncodedPair>();
            if (mono) {
                pair->right = left.value().bytes;
            } else {
                auto right = encoder.encode(images.right, job.encoding, job.jpegQuality);
                if (!right) {
                    encodeFailures.emplace(job.encodeKey, right.error());
                    continue;
                }
                pair->right = std::move(right.value().bytes);
            }
            pair->left = std::move(left.value().bytes);
            const auto encodeDt = Clock::now() - t0;
            mMetrics.encodeSeconds.observe(seconds(encodeDt));
            proto::FrameHeader& h = pair->header;
            h.width = static_cast<uint32_t>(images.left.width);
            h.height = static_cast<uint32_t>(images.left.height);
            h.bits = static_cast<uint8_t>(left.value().bits);
            h.encoding = job.encoding;
            h.flags = static_cast<uint8_t>(
                (job.quality == Quality::Final ? proto::FRAME_FINAL : 0) | (mono ? proto::FRAME_MONO : 0) |
                (work.stats.fromProjectionCache ? proto::FRAME_CACHED_PROJECTION : 0));
            h.quality = static_cast<uint8_t>(job.jpegQuality);
            h.leftBytes = static_cast<uint32_t>(pair->left.size());
            h.rightBytes = static_cast<uint32_t>(pair->right.size());
            h.renderUs = work.renderUs;
            h.encodeUs = microseconds(encodeDt);
            // The ladder step (0, the accurate setting, for final pairs) and its measured mean error.
            const int step = job.quality == Quality::Final ? 0 : job.ladderStep;
            h.setting = step < 0 ? proto::FRAME_SETTING_UNMEASURED : static_cast<uint8_t>(step);
            h.errorCentiCounts = reportedCentiCounts(job);
            putCached(job.encodeKey, pair);
            work.encoded[job.encodeKey] = std::move(pair);
        }
        if (work.failure || !encodeFailures.empty()) {
            mMetrics.renderErrors++;
        }

        lock.lock();
        for (const auto& [key, measurement] : calibrated) {
            observeError(key, measurement.first, measurement.second);
        }
        // The newest final pair, for an idle calibration while some kind of step is unmeasured.
        if (mOptions.idleCalibration && work.images && !work.failure) {
            for (const Job& job : work.jobs) {
                const StreamSettings& s = job.request.settings;
                if (job.quality != Quality::Final || job.request.volumeIndex < 0 ||
                    !mCalibration[calibrationKey(job.request.volumeIndex, s.interactiveEncoding,
                                                 s.jpegQuality)]
                         .nextToMeasure(mLadder)) {
                    continue;
                }
                w.idleCalibration = IdleCalibration{
                    job.request.volumeIndex, job.volume,
                    job.request.view,        s.interactiveEncoding,
                    s.jpegQuality,           std::make_shared<const payload::StereoPair>(*work.images)};
                notifyRenderers();
                break;
            }
        }
        bool delivered = false;
        for (std::size_t i = 0; i < work.jobs.size(); ++i) {
            const Job& job = work.jobs[i];
            const auto it = mSlots.find(job.sessionId);
            if (it == mSlots.end()) {
                continue;  // closed meanwhile
            }
            Slot& slot = it->second;
            // The newest result replaces an older one the client has not taken, pair or error alike.
            if (slot.outbox) {
                mMetrics.pairsReplaced++;
                slot.outbox.reset();
            }
            slot.error.reset();
            std::optional<proto::Error> failure = work.failure;
            if (const auto f = encodeFailures.find(job.encodeKey); !failure && f != encodeFailures.end()) {
                failure = f->second;
            }
            if (failure) {
                // Not retried until the client changes the request (pickedVersion is its version
                // already), so a bad view cannot spin; nor is a final owed for it, unless a newer
                // job has been picked since.
                slot.error = failure;
                if (slot.pickedVersion == job.version) {
                    slot.finalOwed = false;
                }
            } else {
                // What this render cost tells the session's adaptive pick (a window-only re-map of a
                // cached projection says nothing about a cast's cost).
                // A final pair is a cast at step 0.
                const int castStep = job.quality == Quality::Final ? 0 : job.ladderStep;
                if (castStep >= 0 && work.images && !work.stats.fromProjectionCache) {
                    slot.quality.observe(mLadder, castStep, work.renderUs / 1000.0);
                    mAccurateMsByVolume[job.request.volumeIndex] = slot.quality.accurateMsEstimate();
                }
                // Step 0 is measured too when its encoding lost something.
                if (job.quality == Quality::Interactive &&
                    (job.ladderStep > 0 ||
                     (job.ladderStep == 0 && !proto::encodingIsLossless(job.encoding)))) {
                    slot.lastInteractive = Slot::ShownInteractive{job.calibrationKey, job.ladderStep,
                                                                  work.encoded.at(job.encodeKey)};
                }
                // (A cached pair's header has the error reported when it was encoded; the one now is sent.)
                slot.outbox =
                    OutgoingPair{work.encoded.at(job.encodeKey), job.request.seq, reportedCentiCounts(job)};
                if (i > 0) {
                    mMetrics.renderShares++;
                }
            }
            mReady.push_back(job.sessionId);
            delivered = true;
        }
        // The sessions' outboxes changed: their workers may have sessions to pick again.
        notifyRenderers();
        if (delivered && mWake) {
            lock.unlock();
            mWake();
            lock.lock();
        }
    }
}

}  // namespace slabcast::session
