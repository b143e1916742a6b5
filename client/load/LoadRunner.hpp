#pragma once
// Runs N concurrent libwebsockets clients against a slabcast-server, each replaying the load script
// at a fixed command rate (open loop: commands go out on schedule whether or not pairs come back,
// like a hand dragging a mouse), for a bounded time and count, then waits for each client's final
// pair and reports. One lws context, one thread: every client is a connection::WebSocketConnection
// (client/connection) in one ClientContext, serviced by the caller's thread.
//
// Each client names its volume in the URL (/stream?volume=ID) when it knows it, so that a router in
// front of several servers can place it. With reconnects > 0 a lost connection is reopened after
// proto::ReconnectBackoff's wait (as slabcast-view does), at most that many attempts a loss; the new
// session is opened at the state of the last command sent (its seq echoed), so every pair can still
// be checked, and the time from the loss to the first pair of the new session is reported.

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
    // Client k opens volumes[k % size]; empty: the catalogue's first (from the first hello).
    std::vector<std::string> volumes;
    int reconnects = 0;  // attempts to reopen a lost connection, per loss; 0: a loss ends the client
    ScriptOptions script;
    long firstIndex = 0;  // client 0 starts at this script index (a second run sees states a first did not)
    long stagger = 97;    // client k starts at script index k * stagger, so clients look at different states
    nlohmann::json settings = nlohmann::json::object();  // sent as a settings message
    int interactiveScale = 0;  // what settings asks for (to check sizes); 0: the server's default, from hello
    // Whether fixed interactive pairs are refined, hence full size (set from settings or hello's defaults).
    bool interactiveRefined = false;
    // Non-empty: pairs are saved here as they arrive, for slabcast-bench verify-pairs to measure
    // independently of the server (SavedPairs.hpp): every 5th pair of each quality setting, at most
    // savePairsPerSetting of each.
    std::string savePairsDir;
    int savePairsPerSetting = 8;
};

proto::Result<LoadReport> runLoad(const LoadOptions& options);

// The view patches a run with these options sends (about rate x duration a client, at most
// maxCommands), interleaved by command: client 0's first, client 1's first, ..., then everyone's
// second. slabcast-render --bench-views renders them, for a benchmark of the same views.
std::vector<nlohmann::json> scriptedViews(const LoadOptions& options);

}  // namespace slabcast::load
