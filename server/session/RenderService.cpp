#include "session/RenderService.hpp"

#include <algorithm>

#include <nlohmann/json.hpp>

#include "volume/VolumeLoader.hpp"

namespace slabcast::session {

RenderService::RenderService(const Catalog& catalog, ServerMetrics& metrics, RendererMaker makeRenderer,
                             RenderServiceOptions options)
    : mCatalog(catalog),
      mMetrics(metrics),
      mMakeRenderer(std::move(makeRenderer)),
      mOptions(std::move(options)),
      mLadder(mOptions.ladder),
      mStore(
          catalog, mOptions.residentBudgetBytes,
          mOptions.loader ? mOptions.loader
                          : [](const std::string& source) { return volume::loadVolume(source); }),
      mPlacement(std::max(1, mOptions.workers)),
      mCalibrations(catalog, mLadder, metrics),
      mSlots(mStore, mPlacement, mCalibrations, mLadder, metrics, mOptions.idleFinal),
      mContext{.mutex = mMutex,
               .running = mRunning,
               .slots = mSlots,
               .placement = mPlacement,
               .calibrations = mCalibrations,
               .ladder = mLadder,
               .store = mStore,
               .cache = mCache,
               .metrics = metrics,
               .makeRenderer = mMakeRenderer,
               .faults = mOptions.faults.get(),
               .idleCalibration = mOptions.idleCalibration,
               .warn = mOptions.warn,
               .wake = mWake,
               .notifyRenderers = [this] { notifyRenderers(); },
               .notifyWorkers = [this] { notifyWorkers(); },
               .wakeRenderer =
                   [this](int worker) { mWorkers[static_cast<std::size_t>(worker)]->wakeRenderer(); }} {
    mOptions.workers = std::max(1, mOptions.workers);
}

RenderService::~RenderService() {
    stop();
}

proto::Result<void> RenderService::loadAtStart() {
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
    return {};
}

proto::Result<std::string> RenderService::start(std::function<void()> wake) {
    mWake = std::move(wake);
    mStore.setOnChange([this] { onStoreChange(); });
    if (auto loaded = loadAtStart(); !loaded) {
        return loaded.error();
    }
    mStore.startLoader();
    {
        std::lock_guard lock(mMutex);
        mRunning = true;
    }
    mMetrics.setWorkerCount(static_cast<std::size_t>(mOptions.workers));
    if (mWorkers.empty()) {
        for (int i = 0; i < mOptions.workers; ++i) {
            mPlacement.setMetrics(i, &mMetrics.worker(static_cast<std::size_t>(i)));
            mWorkers.push_back(std::make_unique<RenderWorker>(i, mContext));
        }
    }
    std::string firstName;
    std::string failures;
    for (int i = 0; i < mOptions.workers; ++i) {
        // One worker at a time: the first may probe the backends (--backend auto), and the others then
        // use its choice (ServerCommand), on a machine the probe had to itself.
        auto result = startWorker(i, firstName);
        if (!result) {
            failures += (failures.empty() ? "" : "; ") + ("worker " + std::to_string(i) + ": ") +
                        result.error().message;
            continue;
        }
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

proto::Result<std::string> RenderService::startWorker(int i, const std::string& firstName) {
    const std::size_t index = static_cast<std::size_t>(i);
    auto result = mWorkers[index]->start([this, &firstName] {
        // Under mMutex, on the worker's render thread. The first renderer up says which backend
        // serves; no worker has rendered yet, and the workers after this one start once it is up.
        if (firstName.empty() && mOptions.chooseLadder) {
            mLadder = mOptions.chooseLadder();
        }
    });
    if (!result) {
        mMetrics.worker(index).failures++;
        if (mOptions.warn) {
            mOptions.warn("render worker " + std::to_string(i) + " did not start: " + result.error().message);
        }
        return result;
    }
    const std::string device = index < mOptions.devices.size() && !mOptions.devices[index].empty()
                                   ? mOptions.devices[index]
                                   : result.value();
    mMetrics.setWorkerDevice(index, device);
    return result;
}

void RenderService::stop() {
    {
        std::lock_guard lock(mMutex);
        mRunning = false;
    }
    notifyWorkers();
    for (auto& w : mWorkers) {
        w->join();
    }
    mStore.stopLoader();
}

void RenderService::notifyWorkers() {
    // The list is made in start() before any thread that calls this exists, and fixed from then on.
    for (auto& w : mWorkers) {
        w->notifyAll();
    }
}

void RenderService::notifyRenderers() {
    for (auto& w : mWorkers) {
        w->wakeRenderer();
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

uint64_t RenderService::addSession() {
    std::lock_guard lock(mMutex);
    return mSlots.add();
}

void RenderService::removeSession(uint64_t id) {
    std::lock_guard lock(mMutex);
    const int volumeIndex = mSlots.remove(id);
    if (volumeIndex >= 0 && mStore.release(volumeIndex)) {
        updateStoreMetrics();
        notifyWorkers();
    }
}

void RenderService::submit(uint64_t id, const SessionRequest& request, bool isCommand) {
    bool noWorker = false;
    {
        std::lock_guard lock(mMutex);
        const SessionSlots::Submitted submitted = mSlots.submit(id, request, isCommand, [this] {
            updateStoreMetrics();
            notifyWorkers();
        });
        noWorker = submitted.noWorker;
        if (submitted.wake >= 0) {
            mWorkers[static_cast<std::size_t>(submitted.wake)]->wakeRenderer();
        }
    }
    if (noWorker && mWake) {
        mWake();
    }
}

RenderService::Delivery RenderService::take(uint64_t id) {
    std::lock_guard lock(mMutex);
    int wake = -1;
    Delivery d = mSlots.take(id, wake);
    // The outbox is empty again: the worker may make this session's next pair.
    if (wake >= 0) {
        mWorkers[static_cast<std::size_t>(wake)]->wakeRenderer();
    }
    return d;
}

void RenderService::setLinkRate(uint64_t id, double bytesPerSecond) {
    std::lock_guard lock(mMutex);
    mSlots.setLinkRate(id, bytesPerSecond);
}

void RenderService::requestKeyframe(uint64_t id) {
    std::lock_guard lock(mMutex);
    mSlots.requestKeyframe(id);
}

std::vector<uint64_t> RenderService::takeReady() {
    std::lock_guard lock(mMutex);
    return mSlots.takeReady();
}

nlohmann::json RenderService::volumesJson() const {
    return mStore.toJson();
}

int RenderService::workerOf(uint64_t id) const {
    std::lock_guard lock(mMutex);
    return mPlacement.workerOf(id);
}

int RenderService::workersUp() const {
    std::lock_guard lock(mMutex);
    return mPlacement.workersUp();
}

}  // namespace slabcast::session
