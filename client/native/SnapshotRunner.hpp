#pragma once
// slabcast-view --snapshot: no window. Connects, opens the volume with the first view, and saves
// final-quality pairs as DIR/pair-NNNN-left.png and -right.png. Pair i is of view i (each --view is a
// partial view applied on top of the previous ones; after the last, the last is asked for again)
// until `count` pairs are saved. Prints one line per saved pair. Runs on the calling thread.

#include <chrono>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "StreamClient.hpp"

namespace slabcast::viewer {

struct SnapshotOptions {
    StreamClient::Options client;
    std::string volumeId;
    std::vector<nlohmann::json> views;  // partial views; may be empty
    nlohmann::json settings;            // settings message body, or null
    std::string directory;
    int count = 1;
    std::chrono::milliseconds timeout{60000};
};

// 0: all pairs saved; 1: the connection failed, the server refused, or the timeout passed (the
// reason is printed on stderr).
int runSnapshot(const SnapshotOptions& options);

}  // namespace slabcast::viewer
