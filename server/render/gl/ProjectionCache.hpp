#pragma once
// A small LRU of HU projections (one R32F 2-layer texture a view: left and right eye), so that a
// change of window level or width re-maps a cached projection instead of casting rays again. Keyed
// by the volume and every view field but the window (image size and bits included). Holds GL texture
// names but makes no GL calls: the renderer allocates and deletes them on its context's thread.
// An entry also holds a host copy of its projection once the renderer has read it back (at the
// first window-only change), so the rest of a window/level drag is windowed on the CPU.

#include <cstddef>
#include <list>
#include <vector>

#include "slabcast/proto/View.hpp"

namespace slabcast::render::gl {

struct ProjectionKey {
    int volumeId = 0;
    proto::View view;  // window zeroed

    static ProjectionKey of(int volumeId, const proto::View& view);
    bool operator==(const ProjectionKey&) const = default;
};

class ProjectionCache {
  public:
    struct Entry {
        ProjectionKey key;
        unsigned texture = 0;  // 0: the caller must allocate one of width x height x 2
        int width = 0;
        int height = 0;
        std::vector<float> hostHu;  // empty, or both layers read back: left eye rows, then right
        std::size_t bytes() const {
            return static_cast<std::size_t>(width) * height * 2 * sizeof(float) +
                   hostHu.size() * sizeof(float);
        }
    };

    // At most maxEntries entries and, beyond the newest one, maxBytes of textures.
    ProjectionCache(std::size_t maxEntries, std::size_t maxBytes);

    // The entry for key (now the most recent), or null.
    Entry* find(const ProjectionKey& key);

    // A new most-recent entry for key (which must not be cached). Evicts the least recent entries
    // over the limits; an evicted texture of the same size is handed to the new entry, the others
    // are appended to released for the caller to delete.
    Entry& insert(const ProjectionKey& key, int width, int height, std::vector<unsigned>& released);

    // Empties the cache, appending every texture to released.
    void clear(std::vector<unsigned>& released);

    std::size_t size() const { return mEntries.size(); }

  private:
    std::size_t mMaxEntries;
    std::size_t mMaxBytes;
    std::list<Entry> mEntries;  // most recent first
};

}  // namespace slabcast::render::gl
