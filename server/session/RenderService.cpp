#include "session/RenderService.hpp"

#include <algorithm>
#include <cmath>
#include <future>

#include <nlohmann/json.hpp>

#include "encode/ImageEncoder.hpp"
#include "slabcast/proto/ViewCodec.hpp"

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

}  // namespace

RenderService::RenderService(const Catalog& catalog, ServerMetrics& metrics, RendererMaker makeRenderer,
                             std::chrono::milliseconds idleFinal, QualityLadder ladder)
    : mCatalog(catalog),
      mMetrics(metrics),
      mMakeRenderer(std::move(makeRenderer)),
      mIdleFinal(idleFinal),
      mLadder(std::move(ladder)) {}

RenderService::~RenderService() {
    stop();
}

proto::Result<std::string> RenderService::start(std::function<void()> wake) {
    std::promise<proto::Result<std::string>> ready;
    auto readyFuture = ready.get_future();
    {
        std::lock_guard lock(mMutex);
        mRunning = true;
    }
    mEncodeThread = std::thread([this, wake = std::move(wake)] { encodeLoop(wake); });
    mThread = std::thread([this, &ready] {
        // Made here, on the thread that uses it: a GL context is bound to the thread that created it.
        auto renderer = mMakeRenderer();
        if (!renderer) {
            ready.set_value(renderer.error());
            return;
        }
        for (const auto& entry : mCatalog.entries()) {
            auto id = renderer.value()->addVolume(entry.volume);
            if (!id) {
                ready.set_value(
                    proto::makeError(id.error().code, "uploading " + entry.id + ": " + id.error().message));
                return;
            }
            mRendererVolumeIds.push_back(id.value());
        }
        ready.set_value(renderer.value()->name());
        renderLoop(*renderer.value());
    });
    auto result = readyFuture.get();
    if (!result) {
        stop();
    }
    return result;
}

void RenderService::stop() {
    {
        std::lock_guard lock(mMutex);
        mRunning = false;
    }
    mWakeRender.notify_all();
    mWakeEncoder.notify_all();
    mEncoderFree.notify_all();
    if (mThread.joinable()) {
        mThread.join();
    }
    if (mEncodeThread.joinable()) {
        mEncodeThread.join();
    }
}

uint64_t RenderService::addSession() {
    std::lock_guard lock(mMutex);
    const uint64_t id = mNextSession++;
    mSlots.emplace(id, Slot{});
    return id;
}

void RenderService::removeSession(uint64_t id) {
    std::lock_guard lock(mMutex);
    mSlots.erase(id);
}

void RenderService::submit(uint64_t id, const SessionRequest& request, bool isCommand) {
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
        slot.request = request;
        ++slot.version;
        if (isCommand) {
            slot.lastCommand = now;
            ++slot.commandsSinceRender;
        }
    }
    mWakeRender.notify_one();
}

RenderService::Delivery RenderService::take(uint64_t id) {
    Delivery d;
    {
        std::lock_guard lock(mMutex);
        const auto it = mSlots.find(id);
        if (it == mSlots.end()) {
            return d;
        }
        d.pair = std::move(it->second.outbox);
        d.error = std::move(it->second.error);
        it->second.outbox.reset();
        it->second.error.reset();
    }
    // The outbox is empty again: the render thread may make this session's next pair.
    mWakeRender.notify_one();
    return d;
}

std::vector<uint64_t> RenderService::takeReady() {
    std::lock_guard lock(mMutex);
    std::vector<uint64_t> out;
    out.swap(mReady);
    return out;
}

std::vector<RenderService::Job> RenderService::pickJobs(Clock::time_point now,
                                                        std::optional<Clock::time_point>& wakeAt) {
    struct Candidate {
        uint64_t id;
        Quality quality;
        Clock::time_point due;
    };
    std::vector<Candidate> candidates;
    for (auto& [id, slot] : mSlots) {
        // Not while one of its renders is in progress or waiting for the encoder, nor while the
        // client has not taken its last pair (a slow reader costs no renders).
        if (slot.request.volumeIndex < 0 || slot.rendering || slot.outbox || slot.error) {
            continue;
        }
        const auto finalAt = slot.lastCommand + mIdleFinal;
        const bool idle = now >= finalAt;
        if (slot.version != slot.pickedVersion) {
            const bool interactive = slot.request.settings.interactive && !idle;
            candidates.push_back(
                {id, interactive ? Quality::Interactive : Quality::Final, slot.firstUnrendered});
        } else if (slot.finalOwed) {
            if (idle) {
                candidates.push_back({id, Quality::Final, finalAt});
            } else if (!wakeAt || finalAt < *wakeAt) {
                wakeAt = finalAt;
            }
        }
    }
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
        job.effectiveView = slot.request.view;
        const StreamSettings& s = slot.request.settings;
        if (c.quality == Quality::Interactive) {
            const InteractiveQuality::Target target{s.interactiveTargetMs, s.maxErrorCounts};
            render::QualitySetting setting{s.interactiveScale, s.interactivePlaneStep};
            if (target.any()) {
                job.ladderStep = slot.quality.pick(mLadder, target);
                setting = mLadder.steps()[static_cast<std::size_t>(job.ladderStep)].setting;
            } else {
                job.ladderStep = mLadder.find(setting).value_or(-1);
            }
            job.effectiveView = render::applySetting(slot.request.view, setting);
            job.encoding = s.interactiveEncoding;
        } else {
            job.encoding = s.finalEncoding;
        }
        job.jpegQuality = job.encoding == Encoding::Jpeg ? s.jpegQuality : 0;
        job.renderKey =
            std::to_string(slot.request.volumeIndex) + "|" + proto::viewToJson(job.effectiveView).dump();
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

void RenderService::renderLoop(render::Renderer& renderer) {
    std::unique_lock lock(mMutex);
    while (mRunning) {
        std::optional<Clock::time_point> wakeAt;
        std::vector<Job> jobs = pickJobs(Clock::now(), wakeAt);
        if (jobs.empty()) {
            if (wakeAt) {
                mWakeRender.wait_until(lock, *wakeAt);
            } else {
                mWakeRender.wait(lock);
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
                auto r = renderer.render(mRendererVolumeIds.at(job.request.volumeIndex), job.effectiveView,
                                         render::RenderOptions{}, &work.stats);
                const auto dt = Clock::now() - t0;
                if (!r) {
                    work.failure = r.error();
                    break;
                }
                work.images = std::move(r.value());
                work.renderUs = microseconds(dt);
                mMetrics.renders++;
                mMetrics.renderSeconds.observe(seconds(dt));
                if (work.stats.fromProjectionCache) {
                    mMetrics.projectionCacheHits++;
                }
            }
        }

        // Hand over to the encoder thread (one group in flight: the render thread waits rather than
        // queue), and go on rendering the next group while it encodes.
        lock.lock();
        mEncoderFree.wait(lock, [&] { return !mEncodeSlot || !mRunning; });
        if (!mRunning) {
            break;
        }
        mEncodeSlot = std::move(work);
        mWakeEncoder.notify_one();
    }
}

void RenderService::encodeLoop(const std::function<void()>& wake) {
    encode::ImageEncoder encoder;
    std::unique_lock lock(mMutex);
    while (true) {
        mWakeEncoder.wait(lock, [&] { return mEncodeSlot.has_value() || !mRunning; });
        if (!mRunning) {
            return;
        }
        EncodeWork work = std::move(*mEncodeSlot);
        mEncodeSlot.reset();
        // Being encoded now: the render thread may render these sessions' next requests meanwhile.
        for (const Job& job : work.jobs) {
            if (const auto it = mSlots.find(job.sessionId); it != mSlots.end()) {
                it->second.rendering = false;
            }
        }
        mEncoderFree.notify_one();
        mWakeRender.notify_one();
        lock.unlock();

        std::optional<proto::Error>& failure = work.failure;
        for (const Job& job : work.jobs) {
            if (failure || work.encoded.count(job.encodeKey) || !work.images) {
                continue;
            }
            const render::StereoPair& images = *work.images;
            const auto t0 = Clock::now();
            const bool mono = job.effectiveView.stereo.parallaxDeg == 0;
            auto left = encoder.encode(images.left, job.encoding, job.jpegQuality);
            if (!left) {
                failure = left.error();
                break;
            }
            auto pair = std::make_shared<EncodedPair>();
            if (mono) {
                pair->right = left.value().bytes;
            } else {
                auto right = encoder.encode(images.right, job.encoding, job.jpegQuality);
                if (!right) {
                    failure = right.error();
                    break;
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
            h.errorCentiCounts =
                step <= 0
                    ? (step < 0 ? proto::FRAME_ERROR_UNMEASURED : 0)
                    : static_cast<uint16_t>(std::min(
                          65534.0,
                          std::round(100 * mLadder.steps()[static_cast<std::size_t>(step)].meanErrorCounts)));
            putCached(job.encodeKey, pair);
            work.encoded[job.encodeKey] = std::move(pair);
        }
        if (failure) {
            mMetrics.renderErrors++;
        }

        lock.lock();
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
                if (job.quality == Quality::Interactive && job.ladderStep >= 0 && work.images &&
                    !work.stats.fromProjectionCache) {
                    slot.quality.observe(mLadder, job.ladderStep, work.renderUs / 1000.0);
                }
                slot.outbox = OutgoingPair{work.encoded.at(job.encodeKey), job.request.seq};
                if (i > 0) {
                    mMetrics.renderShares++;
                }
            }
            mReady.push_back(job.sessionId);
            delivered = true;
        }
        // The sessions' outboxes changed: the render thread may have sessions to pick again.
        mWakeRender.notify_one();
        if (delivered) {
            lock.unlock();
            wake();
            lock.lock();
        }
    }
}

}  // namespace slabcast::session
