#include "SnapshotRunner.hpp"

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <vector>

#include "ConnectionMessages.hpp"
#include "ViewerSession.hpp"
#include "slabcast/payload/ImageFileWriter.hpp"
#include "slabcast/proto/ViewCodec.hpp"

namespace slabcast::viewer {

using nlohmann::json;

int runSnapshot(const SnapshotOptions& options) {
    std::error_code ec;
    if (!std::filesystem::is_directory(options.directory, ec)) {
        std::filesystem::create_directories(options.directory, ec);
        if (ec) {
            std::cerr << "slabcast-view: cannot create --snapshot folder " << options.directory << ": "
                      << ec.message() << "\n";
            return 1;
        }
    }
    ViewerSession::Config config;
    config.volumeId = options.volumeId;
    if (!options.views.empty()) {
        if (auto r = proto::applyViewPatch(config.view, options.views.front()); !r) {
            std::cerr << "slabcast-view: --view: " << r.error().message << "\n";
            return 1;
        }
    }
    // Every pair final: a snapshot never wants the cheaper interactive ones.
    config.settings = options.settings.is_object() ? options.settings : json::object();
    config.settings["interactive"] = false;

    StreamClient::Options clientOptions = options.client;
    clientOptions.reconnect = false;
    StreamClient client(clientOptions);
    ViewerSession session(config, [&client](std::string text) { client.sendText(std::move(text)); });
    if (auto r = client.start(); !r) {
        std::cerr << "slabcast-view: " << r.error().message << "\n";
        return 1;
    }

    const auto deadline = std::chrono::steady_clock::now() + options.timeout;
    int saved = 0;
    uint32_t wantedSeq = 0;  // the seq of the open, then of each view command
    bool haveWanted = false;
    std::string lastReceived = "none";
    std::optional<std::vector<uint8_t>> held;
    while (saved < options.count) {
        const auto now = std::chrono::steady_clock::now();
        if (now >= deadline) {
            std::cerr << "slabcast-view: timed out after " << options.timeout.count() / 1000.0 << " s with "
                      << saved << " of " << options.count << " pairs saved, waiting for a final pair of seq "
                      << wantedSeq << " (last pair received: " << lastReceived << "; "
                      << (session.hello().is_null() ? "no hello"
                          : session.opened()        ? "opened"
                                                    : "hello, not opened")
                      << ")\n";
            return 1;
        }
        client.waitForActivity(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now));
        for (const auto& event : client.takeEvents()) {
            switch (event.kind) {
                case StreamClient::Event::Kind::Connected:
                    session.onConnected();
                    break;
                case StreamClient::Event::Kind::Text:
                    session.onText(event.text);
                    if (session.fatalError()) {
                        std::cerr << "slabcast-view: " << session.fatalError()->message << "\n";
                        return 1;
                    }
                    if (session.opened() && !haveWanted) {
                        wantedSeq = session.lastSeq();
                        haveWanted = true;
                    }
                    if (auto e = session.takeLastError()) {
                        std::cerr << "slabcast-view: server error: " << *e << "\n";
                    }
                    break;
                case StreamClient::Event::Kind::Disconnected:
                case StreamClient::Event::Kind::Failed:
                    std::cerr << "slabcast-view: " << describeConnectionFailure(event.text, options.client)
                              << "\n";
                    return 1;
            }
        }
        // A pair may be taken in the same turn as the text before it (opened) is still unread: keep it
        // until that text has been handled, or the pair we wait for would be lost.
        if (auto newest = client.takeLatestPair()) {
            held = std::move(newest);
        }
        if (!held || !haveWanted) {
            continue;
        }
        const std::vector<uint8_t> message = std::move(*held);
        held.reset();
        auto pair = session.decodePair(message);
        if (!pair) {
            std::cerr << "slabcast-view: bad pair from the server: " << pair.error().message << "\n";
            return 1;
        }
        lastReceived =
            "seq " + std::to_string(pair->header.seq) + (pair->header.isFinal() ? " final" : " interactive");
        if (!pair->header.isFinal() || pair->header.seq != wantedSeq) {
            continue;
        }
        ++saved;
        char stem[32];
        std::snprintf(stem, sizeof stem, "pair-%04d", saved);
        const auto base = std::filesystem::path(options.directory) / stem;
        const std::string left = base.string() + "-left.png";
        const std::string right = base.string() + "-right.png";
        for (const auto& [path, image] :
             {std::pair{left, &pair->images.left}, std::pair{right, &pair->images.right}}) {
            if (auto r = payload::writeGreyImage(path, *image); !r) {
                std::cerr << "slabcast-view: " << r.error().message << "\n";
                return 1;
            }
        }
        const auto& h = pair->header;
        // first_pair_ms: from the first connection to the first pair decoded (ViewerSession), as the
        // window's overlay shows it.
        std::printf("saved %s %s frame=%u seq=%u %ux%u bits=%u encoding=%s first_pair_ms=%.1f\n",
                    left.c_str(), right.c_str(), h.frameId, h.seq, h.width, h.height,
                    static_cast<unsigned>(h.bits), std::string(proto::encodingName(h.encoding)).c_str(),
                    session.firstPairMs().value_or(-1));
        std::fflush(stdout);
        if (saved < options.count) {
            const std::size_t next =
                std::min<std::size_t>(static_cast<std::size_t>(saved), options.views.size() - 1);
            const json patch = options.views.empty() ? json::object() : options.views[next];
            auto seq = session.changeView(patch);
            if (!seq) {
                std::cerr << "slabcast-view: --view: " << seq.error().message << "\n";
                return 1;
            }
            wantedSeq = seq.value();
        }
    }
    return 0;
}

}  // namespace slabcast::viewer
