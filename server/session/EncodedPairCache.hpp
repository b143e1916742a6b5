#pragma once
// Encoded pairs kept for sessions arriving at a state just rendered for another: a session that
// asks for a view another session has just been sent gets that pair without a render. Bounded in
// bytes and in entries, the least recently used going first.
//
// Shared by every render worker: looked up by the render threads (before they render a group),
// filled by the encoder threads (after they encode one). It holds its own mutex, taken alone: never
// while the RenderService's mutex is held, and nothing else is locked under it. The pairs are
// immutable and shared (shared_ptr<const>), so one handed out stays valid after it is evicted.

#include <cstddef>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "session/SessionRequest.hpp"

namespace slabcast::session {

class EncodedPairCache {
  public:
    static constexpr std::size_t DEFAULT_MAX_BYTES = 64u << 20;
    static constexpr std::size_t DEFAULT_MAX_ENTRIES = 32;

    explicit EncodedPairCache(std::size_t maxBytes = DEFAULT_MAX_BYTES,
                              std::size_t maxEntries = DEFAULT_MAX_ENTRIES);

    // The pair encoded under `key` (the render key, encoding and quality), or null; a hit becomes the
    // most recently used.
    std::shared_ptr<const EncodedPair> find(const std::string& key);
    // Keeps `pair` as the most recently used, then drops the least recently used entries until both
    // bounds hold (so a pair over the byte bound on its own is not kept).
    void put(const std::string& key, std::shared_ptr<const EncodedPair> pair);

    std::size_t entries() const;
    std::size_t bytes() const;  // of the pairs' left and right payloads

  private:
    const std::size_t mMaxBytes;
    const std::size_t mMaxEntries;
    mutable std::mutex mMutex;
    std::list<std::pair<std::string, std::shared_ptr<const EncodedPair>>> mPairs;  // most recent first
    std::size_t mBytes = 0;
};

}  // namespace slabcast::session
