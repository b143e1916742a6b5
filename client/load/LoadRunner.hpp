#pragma once
// Runs N concurrent libwebsockets clients against a slabcast-server, each replaying the load script
// at a fixed command rate (open loop: commands go out on schedule whether or not pairs come back,
// like a hand dragging a mouse), for a bounded time and count, then waits for each client's final
// pair and reports. One lws context, one thread: every client is serviced by the caller's thread.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "LoadReport.hpp"
#include "LoadScript.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::load {

struct LoadOptions {
    std::string host = "127.0.0.1";
    int port = 8765;
    std::string token;
    int clients = 1;
    double commandsPerS = 30;  // per client
    double durationS = 10;
    long maxCommands = 0;  // per client; 0: until the duration ends
    double drainS = 5;     // after the last command: how long to wait for its final pair
    double connectTimeoutS = 20;
    std::string volume;  // empty: the first volume of the catalogue
    ScriptOptions script;
    long stagger = 97;  // client k starts at script index k * stagger, so clients look at different states
    nlohmann::json settings = nlohmann::json::object();  // sent as a settings message
    int interactiveScale = 0;  // what settings asks for (to check sizes); 0: the server's default, from hello
};

proto::Result<LoadReport> runLoad(const LoadOptions& options);

// The view patches a run with these options sends (about rate x duration a client, at most
// maxCommands), interleaved by command: client 0's first, client 1's first, ..., then everyone's
// second. slabcast-render --bench-views renders them, for a benchmark of the same views.
std::vector<nlohmann::json> scriptedViews(const LoadOptions& options);

}  // namespace slabcast::load
