#include "session/VolumeStore.hpp"

#include <filesystem>
#include <limits>

#include <nlohmann/json.hpp>

#include "session/ThreadName.hpp"

namespace slabcast::session {

namespace {

// The loaders' messages name the file by its full path; a client (and the log) is told the file's
// name within the volume's folder (e.g. "IM0004"), or the volume's id for the volume itself, never
// the source's path or name, which may be a patient's (Catalog.hpp).
std::string withoutPath(std::string message, const std::string& source, const std::string& id) {
    auto replaceAll = [&message](const std::string& what, const std::string& with) {
        if (what.empty()) {
            return;
        }
        for (std::size_t at = message.find(what); at != std::string::npos;
             at = message.find(what, at + with.size())) {
            message.replace(at, what.size(), with);
        }
    };
    std::string path = source;
    while (path.size() > 1 && path.back() == '/') {
        path.pop_back();
    }
    replaceAll(path + "/", "");
    replaceAll(path, id);
    return message;
}

}  // namespace

VolumeStore::VolumeStore(const Catalog& catalog, uint64_t budgetBytes, VolumeLoaderFn loader)
    : mCatalog(catalog),
      mBudgetBytes(budgetBytes),
      mLoader(std::move(loader)),
      mEntries(catalog.entries().size()) {}

VolumeStore::~VolumeStore() {
    stopLoader();
}

void VolumeStore::setOnChange(std::function<void()> onChange) {
    std::lock_guard lock(mMutex);
    mOnChange = std::move(onChange);
}

void VolumeStore::startLoader() {
    std::lock_guard lock(mMutex);
    if (mLoaderRunning) {
        return;
    }
    mLoaderRunning = true;
    mLoaderThread = std::thread([this] {
        nameThisThread("volume-loader");
        loaderLoop();
    });
}

void VolumeStore::stopLoader() {
    {
        std::lock_guard lock(mMutex);
        mLoaderRunning = false;
    }
    mWakeLoader.notify_all();
    if (mLoaderThread.joinable()) {
        mLoaderThread.join();
    }
}

void VolumeStore::notifyChange() {
    std::function<void()> onChange;
    {
        std::lock_guard lock(mMutex);
        onChange = mOnChange;
    }
    if (onChange) {
        onChange();
    }
}

proto::Result<void> VolumeStore::loadUnlocked(int index) {
    const CatalogEntry& entry = mCatalog.entries().at(static_cast<std::size_t>(index));
    auto loaded = mLoader(entry.source);
    std::unique_lock lock(mMutex);
    Entry& e = mEntries.at(static_cast<std::size_t>(index));
    e.loading = false;
    mLoadDone.notify_all();
    if (!loaded || !loaded.value()) {
        proto::Error error = loaded
                                 ? proto::makeError(proto::ErrorCode::Internal, "the loader returned nothing")
                                 : loaded.error();
        error.message = "volume " + entry.id +
                        " could not be loaded: " + withoutPath(error.message, entry.source, entry.id);
        e.failure = error;
        e.failureCount++;
        mCounts.failures++;
        return error;
    }
    const volume::Volume& v = *loaded.value();
    e.known = Known{v.dims, v.spacingMm, v.name, v.modality};
    e.failure.reset();
    mCounts.loads++;
    if (!e.volume) {
        mCounts.residentBytes += bytesOf(v);
        e.volume = std::move(loaded.value());
    }
    e.lastUsed = ++mUseClock;
    evictLocked(index);
    return {};
}

proto::Result<void> VolumeStore::loadNow(int index) {
    {
        std::unique_lock lock(mMutex);
        Entry& e = mEntries.at(static_cast<std::size_t>(index));
        // One load of an entry at a time: wait for the loader thread's, if it has one under way.
        mLoadDone.wait(lock, [&] { return !e.loading; });
        if (e.volume) {
            e.lastUsed = ++mUseClock;
            return {};
        }
        e.loading = true;
    }
    auto result = loadUnlocked(index);
    notifyChange();
    return result;
}

void VolumeStore::want(int index, bool retryFailed) {
    {
        std::lock_guard lock(mMutex);
        Entry& e = mEntries.at(static_cast<std::size_t>(index));
        if (e.volume || e.loading || (e.failure && !retryFailed)) {
            return;
        }
        e.loading = true;
        mQueue.push_back(index);
    }
    mWakeLoader.notify_one();
}

void VolumeStore::loaderLoop() {
    std::unique_lock lock(mMutex);
    while (true) {
        mWakeLoader.wait(lock, [&] { return !mQueue.empty() || !mLoaderRunning; });
        if (!mLoaderRunning) {
            // Queued loads will not happen: say so, so that nobody waits on them.
            for (int index : mQueue) {
                mEntries.at(static_cast<std::size_t>(index)).loading = false;
            }
            mQueue.clear();
            mLoadDone.notify_all();
            return;
        }
        const int index = mQueue.front();
        mQueue.pop_front();
        lock.unlock();
        (void)loadUnlocked(index);  // the outcome is recorded in the entry, for whoever looks
        notifyChange();
        lock.lock();
    }
}

VolumeState VolumeStore::lookup(int index) {
    std::lock_guard lock(mMutex);
    Entry& e = mEntries.at(static_cast<std::size_t>(index));
    if (e.volume) {
        e.lastUsed = ++mUseClock;
    }
    return {e.volume, e.loading ? std::nullopt : e.failure, e.failureCount, e.loading};
}

bool VolumeStore::resident(int index) const {
    std::lock_guard lock(mMutex);
    return mEntries.at(static_cast<std::size_t>(index)).volume != nullptr;
}

void VolumeStore::retain(int index) {
    std::lock_guard lock(mMutex);
    Entry& e = mEntries.at(static_cast<std::size_t>(index));
    e.openSessions++;
    e.lastUsed = ++mUseClock;
}

bool VolumeStore::release(int index) {
    std::lock_guard lock(mMutex);
    Entry& e = mEntries.at(static_cast<std::size_t>(index));
    if (e.openSessions > 0) {
        e.openSessions--;
    }
    return evictLocked(-1);
}

bool VolumeStore::evictLocked(int keep) {
    bool any = false;
    while (mBudgetBytes > 0 && mCounts.residentBytes > mBudgetBytes) {
        int oldest = -1;
        uint64_t oldestUse = std::numeric_limits<uint64_t>::max();
        for (std::size_t i = 0; i < mEntries.size(); ++i) {
            const Entry& e = mEntries[i];
            if (e.volume && e.openSessions == 0 && static_cast<int>(i) != keep && e.lastUsed < oldestUse) {
                oldest = static_cast<int>(i);
                oldestUse = e.lastUsed;
            }
        }
        if (oldest < 0) {
            break;  // every resident volume is open (or is the one just loaded)
        }
        Entry& e = mEntries[static_cast<std::size_t>(oldest)];
        mCounts.residentBytes -= bytesOf(*e.volume);
        e.volume.reset();
        mCounts.evictions++;
        any = true;
    }
    return any;
}

VolumeStore::Counts VolumeStore::counts() const {
    std::lock_guard lock(mMutex);
    return mCounts;
}

nlohmann::json VolumeStore::toJson() const {
    std::lock_guard lock(mMutex);
    auto out = nlohmann::json::array();
    for (std::size_t i = 0; i < mEntries.size(); ++i) {
        const CatalogEntry& c = mCatalog.entries()[i];
        const Entry& e = mEntries[i];
        nlohmann::json v = {{"id", c.id}, {"name", c.name}, {"resident", e.volume != nullptr}};
        if (e.known) {
            const Known& k = *e.known;
            if (!k.name.empty() && !c.named) {
                v["name"] = k.name;
            }
            v["dims"] = {k.dims.x, k.dims.y, k.dims.z};
            v["spacing_mm"] = {k.spacingMm.x, k.spacingMm.y, k.spacingMm.z};
            v["modality"] = k.modality;
        }
        out.push_back(std::move(v));
    }
    return out;
}

}  // namespace slabcast::session
