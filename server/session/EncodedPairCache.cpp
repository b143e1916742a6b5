#include "session/EncodedPairCache.hpp"

namespace slabcast::session {

namespace {

std::size_t payloadBytes(const EncodedPair& pair) {
    return pair.left.size() + pair.right.size();
}

}  // namespace

EncodedPairCache::EncodedPairCache(std::size_t maxBytes, std::size_t maxEntries)
    : mMaxBytes(maxBytes), mMaxEntries(maxEntries) {}

std::shared_ptr<const EncodedPair> EncodedPairCache::find(const std::string& key) {
    std::lock_guard lock(mMutex);
    for (auto it = mPairs.begin(); it != mPairs.end(); ++it) {
        if (it->first == key) {
            mPairs.splice(mPairs.begin(), mPairs, it);
            return mPairs.front().second;
        }
    }
    return nullptr;
}

void EncodedPairCache::put(const std::string& key, std::shared_ptr<const EncodedPair> pair) {
    std::lock_guard lock(mMutex);
    mBytes += payloadBytes(*pair);
    mPairs.emplace_front(key, std::move(pair));
    while (!mPairs.empty() && (mBytes > mMaxBytes || mPairs.size() > mMaxEntries)) {
        mBytes -= payloadBytes(*mPairs.back().second);
        mPairs.pop_back();
    }
}

std::size_t EncodedPairCache::entries() const {
    std::lock_guard lock(mMutex);
    return mPairs.size();
}

std::size_t EncodedPairCache::bytes() const {
    std::lock_guard lock(mMutex);
    return mBytes;
}

}  // namespace slabcast::session
