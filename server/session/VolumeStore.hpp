#pragma once
// The catalogue's volumes in host memory. A volume is loaded from disk on its first want (an `open`),
// on the store's own loader thread, so that no render worker and no network thread waits for a disk;
// or at start-up with loadNow (--volume sources, --preload). Loaded volumes stay in a
// least-recently-used list bounded by a byte budget: after each load, and whenever a volume's last
// session leaves it, the least recently used volumes that no session has open are dropped until the
// total is within the budget (volumes that are open are never dropped, so the total may stay over it
// while they are). A load that fails is remembered with its error, which names the file, and is tried
// again only when asked to (a new `open`).
//
// Threads: every public call is safe from any thread (one mutex). The loader thread (and loadNow)
// calls the onChange callback, with no lock of the store held, after each load ends (loaded or
// failed, with any eviction it caused), so that whoever waits on a volume can look again. The store owns the
// volumes it holds; a renderer that made one resident keeps its own reference until it lets go (RenderWorker
// drops its copies of evicted volumes).

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "session/Catalog.hpp"
#include "slabcast/proto/Result.hpp"
#include "volume/Volume.hpp"

namespace slabcast::session {

using VolumeLoaderFn =
    std::function<proto::Result<std::shared_ptr<const volume::Volume>>(const std::string& source)>;

// What the store knows of one entry right now.
struct VolumeState {
    std::shared_ptr<const volume::Volume> volume;  // resident, or null
    std::optional<proto::Error> failure;           // the last load failed (and none is under way)
    uint64_t failureCount = 0;                     // loads of this entry that failed, ever
    bool loading = false;                          // queued or being loaded
};

class VolumeStore {
  public:
    // budgetBytes: the bound on the HU bytes of resident volumes (0: no bound). loader: how a source is
    // read (volume::loadVolume in the server; a fake in tests).
    VolumeStore(const Catalog& catalog, uint64_t budgetBytes, VolumeLoaderFn loader);
    ~VolumeStore();
    VolumeStore(const VolumeStore&) = delete;
    VolumeStore& operator=(const VolumeStore&) = delete;

    void setOnChange(std::function<void()> onChange);
    void startLoader();
    void stopLoader();

    // Loads the entry on the calling thread unless it is resident; the error names the file.
    proto::Result<void> loadNow(int index);
    // Queues a load unless the entry is resident or loading; a failed entry is queued again only with
    // retryFailed.
    void want(int index, bool retryFailed);
    // Marks a resident entry used (for the LRU) and says where it stands.
    VolumeState lookup(int index);
    bool resident(int index) const;

    // Sessions holding the entry open: an open entry is never evicted. release evicts what the budget
    // asks once the entry is no longer open, and says whether it did (it does not call onChange, so
    // that a caller may hold its own lock).
    void retain(int index);
    [[nodiscard]] bool release(int index);

    struct Counts {
        uint64_t loads = 0;      // loads that succeeded
        uint64_t failures = 0;   // loads that failed
        uint64_t evictions = 0;  // bumps each time a volume is dropped: holders of copies look again
        uint64_t residentBytes = 0;
    };
    Counts counts() const;
    uint64_t budgetBytes() const { return mBudgetBytes; }
    // The hello message's "volumes": id and name always; dims, spacing_mm and modality once the
    // volume has been loaded (kept after an eviction); "resident" (bool).
    nlohmann::json toJson() const;

    static uint64_t bytesOf(const volume::Volume& v) { return v.hu.size() * sizeof(int16_t); }

  private:
    struct Known {  // what a load taught, kept after eviction
        glm::ivec3 dims{0};
        glm::dvec3 spacingMm{1.0};
        std::string name;
        std::string modality;
    };
    struct Entry {
        std::shared_ptr<const volume::Volume> volume;
        std::optional<Known> known;
        std::optional<proto::Error> failure;
        uint64_t failureCount = 0;
        bool loading = false;
        int openSessions = 0;
        uint64_t lastUsed = 0;
    };

    void loaderLoop();
    // Loads without the lock and records the outcome under it.
    proto::Result<void> loadUnlocked(int index);
    // Under mMutex: evicts unopened LRU entries (never `keep`) until within the budget; true if any went.
    bool evictLocked(int keep);
    void notifyChange();

    const Catalog& mCatalog;
    const uint64_t mBudgetBytes;
    VolumeLoaderFn mLoader;
    std::function<void()> mOnChange;

    mutable std::mutex mMutex;
    std::condition_variable mWakeLoader;
    std::condition_variable mLoadDone;
    std::vector<Entry> mEntries;
    std::deque<int> mQueue;
    uint64_t mUseClock = 0;
    Counts mCounts;
    bool mLoaderRunning = false;
    std::thread mLoaderThread;
};

}  // namespace slabcast::session
