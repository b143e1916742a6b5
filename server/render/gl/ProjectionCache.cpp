#include "render/gl/ProjectionCache.hpp"

#include <algorithm>

namespace slabcast::render::gl {

ProjectionKey ProjectionKey::of(int volumeId, const proto::View& view) {
    ProjectionKey key{volumeId, view};
    key.view.window = {};
    return key;
}

ProjectionCache::ProjectionCache(std::size_t maxEntries, std::size_t maxBytes)
    : mMaxEntries(std::max<std::size_t>(maxEntries, 1)), mMaxBytes(maxBytes) {}

ProjectionCache::Entry* ProjectionCache::find(const ProjectionKey& key) {
    const auto it =
        std::find_if(mEntries.begin(), mEntries.end(), [&](const Entry& e) { return e.key == key; });
    if (it == mEntries.end()) {
        return nullptr;
    }
    mEntries.splice(mEntries.begin(), mEntries, it);
    return &mEntries.front();
}

ProjectionCache::Entry& ProjectionCache::insert(const ProjectionKey& key, int width, int height,
                                                std::vector<unsigned>& released) {
    Entry fresh{key, 0, width, height, {}};
    std::size_t bytes = fresh.bytes();
    for (const Entry& e : mEntries) {
        bytes += e.bytes();
    }
    // Evict from the least recent end until the new entry fits (it always stays, however large).
    while (!mEntries.empty() && (mEntries.size() + 1 > mMaxEntries || bytes > fresh.bytes() + mMaxBytes)) {
        Entry& old = mEntries.back();
        bytes -= old.bytes();
        if (fresh.texture == 0 && old.width == width && old.height == height) {
            fresh.texture = old.texture;
        } else if (old.texture != 0) {
            released.push_back(old.texture);
        }
        mEntries.pop_back();
    }
    mEntries.push_front(std::move(fresh));
    return mEntries.front();
}

void ProjectionCache::clear(std::vector<unsigned>& released) {
    for (const Entry& e : mEntries) {
        if (e.texture != 0) {
            released.push_back(e.texture);
        }
    }
    mEntries.clear();
}

}  // namespace slabcast::render::gl
