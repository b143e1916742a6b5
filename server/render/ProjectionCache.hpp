#pragma once
// A small LRU of HU projections, shared by every backend, so that a change of window level or width
// re-maps a cached projection instead of casting rays again. Keyed by the volume and every view field
// but the window (image size and bits included). What an entry holds is the backend's Payload (GL: a
// 2-layer R32F texture name and its host copy; CPU: the host projection only); the cache only does
// the bookkeeping, so it makes no GL calls and its evicted payloads go back to the caller, who frees
// or reuses them (on its own thread, for GL). Payload needs a `std::size_t bytes() const`.
// Not thread-safe: owned by one renderer and called from the thread that renders.

#include <cstddef>
#include <list>
#include <vector>

#include "slabcast/proto/View.hpp"

namespace slabcast::render {

struct ProjectionKey {
    int volumeId = 0;
    proto::View view;  // window zeroed

    static ProjectionKey of(int volumeId, const proto::View& view) {
        ProjectionKey key{volumeId, view};
        key.view.window = {};
        return key;
    }
    bool operator==(const ProjectionKey&) const = default;
};

// The mode can be cast once in HU and re-windowed: g is monotone, so max g = g(max hu) and
// min g = g(min hu); the mean is windowed after averaging anyway. Weighted mip is not: max w g(v)
// depends on the window.
inline bool projectionCacheable(proto::ProjectionMode mode, double falloffPerPlane) {
    return mode != proto::ProjectionMode::Mip || falloffPerPlane == 0.0;
}

template <class Payload>
class ProjectionCache {
  public:
    struct Entry {
        ProjectionKey key;
        Payload payload;
    };

    // At most maxEntries entries and, beyond the newest one, maxBytes of payloads.
    ProjectionCache(std::size_t maxEntries, std::size_t maxBytes)
        : mMaxEntries(maxEntries > 0 ? maxEntries : 1), mMaxBytes(maxBytes) {}

    // The entry for key (now the most recent), or null.
    Entry* find(const ProjectionKey& key) {
        for (auto it = mEntries.begin(); it != mEntries.end(); ++it) {
            if (it->key == key) {
                mEntries.splice(mEntries.begin(), mEntries, it);
                return &mEntries.front();
            }
        }
        return nullptr;
    }

    // A new most-recent entry for key (which must not be cached) holding fresh. Evicts the least
    // recent entries until the limits hold (the new entry always stays, however large), appending
    // their payloads to evicted, oldest first, for the caller to reuse or free.
    Entry& insert(const ProjectionKey& key, Payload fresh, std::vector<Payload>& evicted) {
        const std::size_t freshBytes = fresh.bytes();
        std::size_t bytes = freshBytes;
        for (const Entry& e : mEntries) {
            bytes += e.payload.bytes();
        }
        while (!mEntries.empty() && (mEntries.size() + 1 > mMaxEntries || bytes > freshBytes + mMaxBytes)) {
            bytes -= mEntries.back().payload.bytes();
            evicted.push_back(std::move(mEntries.back().payload));
            mEntries.pop_back();
        }
        mEntries.push_front(Entry{key, std::move(fresh)});
        return mEntries.front();
    }

    // Removes key's entry if cached (e.g. a cast into it failed), appending its payload to evicted.
    void erase(const ProjectionKey& key, std::vector<Payload>& evicted) {
        for (auto it = mEntries.begin(); it != mEntries.end(); ++it) {
            if (it->key == key) {
                evicted.push_back(std::move(it->payload));
                mEntries.erase(it);
                return;
            }
        }
    }

    // Empties the cache, appending every payload to evicted.
    void clear(std::vector<Payload>& evicted) {
        for (Entry& e : mEntries) {
            evicted.push_back(std::move(e.payload));
        }
        mEntries.clear();
    }

    std::size_t size() const { return mEntries.size(); }
    std::size_t bytes() const {
        std::size_t b = 0;
        for (const Entry& e : mEntries) {
            b += e.payload.bytes();
        }
        return b;
    }

  private:
    std::size_t mMaxEntries;
    std::size_t mMaxBytes;
    std::list<Entry> mEntries;  // most recent first
};

}  // namespace slabcast::render
