#pragma once
// A fake render::Renderer for RenderService's unit tests, and a harness that runs a RenderService on
// it. Each fake pair's pixels all hold the view's window level (mod 256), so a test can tell which
// request a pair was made from; a gate holds renders back so that a test can line requests up while
// one is in progress; a rule can make renders fail. One FakeLog is shared by every renderer the maker
// makes (one per worker, and again when a worker drops evicted volumes).

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "TestVolumes.hpp"
#include "render/Renderer.hpp"
#include "session/Catalog.hpp"
#include "session/RenderService.hpp"

namespace slabcast::testing {

struct FakeRender {
    int worker = 0;
    double level = 0;
    int volumeId = 0;
};

struct FakeLog {
    std::mutex mutex;
    std::condition_variable changed;
    std::vector<FakeRender> renders;  // finished or failed, in order
    int started = 0;                  // renders that have begun (passed or waiting at the gate)
    bool gateOpen = true;
    std::map<int, int> made;  // worker -> renderers made
    // Returns an error to fail the render with.
    std::function<std::optional<proto::Error>(int worker, const proto::View&)> fail;
    std::function<std::optional<proto::Error>(int worker)> failMake;
    std::chrono::microseconds cost{0};  // each render takes this long (a stand-in for real work)

    void setGate(bool open) {
        {
            std::lock_guard lock(mutex);
            gateOpen = open;
        }
        changed.notify_all();
    }
    // Waits (bounded) until pred holds under the lock.
    bool waitFor(const std::function<bool()>& pred,
                 std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
        std::unique_lock lock(mutex);
        return changed.wait_for(lock, timeout, pred);
    }
    int rendersOf(const std::function<bool(const FakeRender&)>& pred) {
        std::lock_guard lock(mutex);
        int n = 0;
        for (const auto& r : renders) {
            n += pred(r) ? 1 : 0;
        }
        return n;
    }
};

// A grey 8-bit image whose every pixel holds `value`.
inline payload::GreyImage uniformImage(int width, int height, uint16_t value) {
    payload::GreyImage image;
    image.width = width;
    image.height = height;
    image.bits = 8;
    image.pixels.assign(static_cast<std::size_t>(width) * height, value);
    return image;
}

class FakeRenderer final : public render::Renderer {
  public:
    FakeRenderer(int worker, FakeLog& log) : mWorker(worker), mLog(log) {}
    std::string name() const override { return "fake " + std::to_string(mWorker); }
    proto::Result<int> addVolume(std::shared_ptr<const volume::Volume> volume) override {
        mVolumes.push_back(std::move(volume));
        return static_cast<int>(mVolumes.size());
    }
    proto::Result<payload::StereoPair> render(int volumeId, const proto::View& view,
                                              const render::RenderOptions&,
                                              render::RenderStats* stats) override {
        std::optional<proto::Error> failure;
        {
            std::unique_lock lock(mLog.mutex);
            mLog.started++;
            mLog.changed.notify_all();
            mLog.changed.wait(lock, [&] { return mLog.gateOpen; });
            if (mLog.fail) {
                failure = mLog.fail(mWorker, view);
            }
        }
        if (mLog.cost.count() > 0) {
            std::this_thread::sleep_for(mLog.cost);  // the fake's render time, not synchronisation
        }
        {
            std::lock_guard lock(mLog.mutex);
            mLog.renders.push_back({mWorker, view.window.level, volumeId});
        }
        mLog.changed.notify_all();
        if (volumeId < 1 || volumeId > static_cast<int>(mVolumes.size())) {
            return proto::makeError(proto::ErrorCode::Internal, "fake: unknown volume id");
        }
        if (failure) {
            return *failure;
        }
        if (stats) {
            *stats = {};
        }
        const auto image = uniformImage(view.image.width, view.image.height,
                                        static_cast<uint16_t>(static_cast<int>(view.window.level) & 0xff));
        return payload::StereoPair{image, image};
    }

  private:
    int mWorker;
    FakeLog& mLog;
    std::vector<std::shared_ptr<const volume::Volume>> mVolumes;
};

// What makes the renderers of a test: a FakeRenderer per call, each make counted in the log, failing
// where log.failMake says.
inline session::RendererMaker fakeRendererMaker(FakeLog& log) {
    return [&log](int worker) -> proto::Result<std::unique_ptr<render::Renderer>> {
        std::lock_guard lock(log.mutex);
        log.made[worker]++;
        if (log.failMake) {
            if (auto e = log.failMake(worker)) {
                return *e;
            }
        }
        return std::unique_ptr<render::Renderer>(std::make_unique<FakeRenderer>(worker, log));
    };
}

// A request the fakes answer: a 16 x 8 view of window level `level` (which the fake pair's pixels
// hold), raw, every pair final (a test's pairs are exactly its requests).
inline session::SessionRequest fakeRequest(int volumeIndex, double level, uint32_t seq) {
    session::SessionRequest r;
    r.volumeIndex = volumeIndex;
    r.view = proto::View::defaults();
    r.view.window.level = level;
    r.view.image.width = 16;
    r.view.image.height = 8;
    r.seq = seq;
    r.settings.finalEncoding = proto::Encoding::Raw;
    r.settings.interactive = false;
    return r;
}

// A RenderService over fake renderers, on a catalogue of the given names (listed: as if found by
// --catalog, so loaded on first open) at /data/catalogue/NAME; the loader makes a small uniform
// volume for any of them except those named in failingSources, whose load fails naming the file.
// Idle calibration (an extra render after a final) is off unless asked for: the tests count renders.
struct ServiceHarness {
    session::Catalog catalog;
    session::ServerMetrics metrics;
    FakeLog log;
    std::unique_ptr<session::RenderService> service;
    std::mutex wakeMutex;
    std::condition_variable woken;
    uint64_t wakes = 0;
    std::mutex loadsMutex;
    std::map<std::string, int> loads;  // source -> loads

    ServiceHarness(int workers, const std::vector<std::pair<std::string, bool>>& sources,
                   session::RenderServiceOptions options = {}, std::vector<std::string> failingSources = {},
                   bool idleCalibration = false) {
        for (const auto& [name, listed] : sources) {
            catalog.add(name, "/data/catalogue/" + name, listed);
        }
        options.workers = workers;
        options.idleFinal = std::chrono::milliseconds(30);
        options.idleCalibration = idleCalibration;
        options.loader =
            [this, failingSources](
                const std::string& source) -> proto::Result<std::shared_ptr<const volume::Volume>> {
            {
                std::lock_guard lock(loadsMutex);
                loads[source]++;
            }
            for (const auto& bad : failingSources) {
                if (source == "/data/catalogue/" + bad) {
                    return proto::makeError(proto::ErrorCode::CorruptData, source + ": truncated pixel data");
                }
            }
            return std::shared_ptr<const volume::Volume>(
                testvol::uniformVolume({32, 32, 8}, {1.0, 1.0, 2.0}, 100));  // 16 KiB of HU
        };
        service = std::make_unique<session::RenderService>(catalog, metrics, fakeRendererMaker(log), options);
    }
    ~ServiceHarness() { service->stop(); }

    proto::Result<std::string> start() {
        return service->start([this] {
            {
                std::lock_guard lock(wakeMutex);
                wakes++;
            }
            woken.notify_all();
        });
    }

    int loadsOf(const std::string& name) {
        std::lock_guard lock(loadsMutex);
        return loads["/data/catalogue/" + name];
    }

    static session::SessionRequest request(int volumeIndex, double level, uint32_t seq) {
        return fakeRequest(volumeIndex, level, seq);
    }

    // The session's next delivery (a pair or an error), waiting for the service's wake-ups; nullopt
    // after the timeout.
    std::optional<session::RenderService::Delivery> next(
        uint64_t id, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
        const auto until = std::chrono::steady_clock::now() + timeout;
        std::unique_lock lock(wakeMutex);
        while (true) {
            uint64_t seen = wakes;
            lock.unlock();
            auto d = service->take(id);
            lock.lock();
            if (d.pair || d.error) {
                return d;
            }
            if (!woken.wait_until(lock, until, [&] { return wakes != seen; })) {
                return std::nullopt;
            }
        }
    }

    // The session's next delivery when it is a pair of the view level `level`; nullopt, and a test
    // failure saying what came instead, when it is not.
    std::optional<session::OutgoingPair> nextPair(uint64_t id, int level) {
        auto d = next(id);
        if (!d || !d->pair) {
            ADD_FAILURE() << "session " << id
                          << " got no pair: " << (d && d->error ? d->error->message : "nothing");
            return std::nullopt;
        }
        if (levelOf(*d->pair) != level) {
            ADD_FAILURE() << "session " << id << " got a pair of level " << levelOf(*d->pair) << ", not "
                          << level;
            return std::nullopt;
        }
        return d->pair;
    }

    // The session's next delivery when it is an error of `code`; nullopt, and a test failure, when
    // it is not.
    std::optional<proto::Error> nextError(uint64_t id, proto::ErrorCode code) {
        auto d = next(id);
        if (!d || !d->error || d->error->code != code) {
            ADD_FAILURE() << "session " << id << " got no " << proto::errorCodeName(code) << " error: "
                          << (d && d->error ? d->error->message
                              : d           ? "a pair"
                                            : "nothing");
            return std::nullopt;
        }
        return d->error;
    }

    // Deliveries until one answers seq `last` (a pair with that seq or an error), at most `limit`.
    std::vector<session::RenderService::Delivery> until(uint64_t id, uint32_t last, int limit = 1000) {
        std::vector<session::RenderService::Delivery> out;
        for (int i = 0; i < limit; ++i) {
            auto d = next(id);
            if (!d) {
                ADD_FAILURE() << "no delivery for session " << id << " within the timeout";
                break;
            }
            out.push_back(*d);
            if (d->error || d->pair->seq == last) {
                break;
            }
        }
        return out;
    }

    static int levelOf(const session::OutgoingPair& p) { return p.pair->left.empty() ? -1 : p.pair->left[0]; }
};

}  // namespace slabcast::testing
