#pragma once
// What slabcast-load measured, per client and in total, and how it is printed: a table for people,
// JSON and CSV for tools. Plain data plus formatting; one thread.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace slabcast::load {

struct ClientResult {
    int client = 0;
    bool connected = false;
    std::string failure;
    uint64_t commandsSent = 0;
    uint64_t pairs = 0;
    uint64_t pairsFinal = 0;
    uint64_t pairsInteractive = 0;
    uint64_t distinctSeqs = 0;  // commands that got a pair of their own
    uint64_t bytes = 0;         // pair frames as received (header and both payloads)
    uint64_t bytesFinal = 0;
    uint64_t bytesInteractive = 0;
    uint64_t errors = 0;
    uint64_t wrongPairs = 0;     // bad frame, seq out of order or never sent, wrong size, content mismatch
    uint64_t comparedPairs = 0;  // pairs whose bytes were compared with an earlier pair of the same state
    uint64_t unanswered = 0;     // commands no pair ever reflected (at the end of the drain)
    std::string volume;
    uint64_t reconnects = 0;          // sessions reopened after a lost connection
    std::vector<double> outagesMs;    // each: from the loss to the first pair of the reopened session
    std::vector<double> latenciesMs;  // command sent -> first pair whose seq is at least its seq
    // Each latency less the render times of the pair that answered it and of the pair before (the
    // render a command may have had to wait for): what streaming added. Meaningful for one client.
    std::vector<double> beyondTwoRendersMs;
    double renderMsSum = 0;
    double encodeMsSum = 0;
    // The server's estimate of this session's link at the end of the run (stats link
    // rate_bytes_per_s): 0 when it had none (a link that drains every pair at once is never the
    // bottleneck, so it is not measured) or no link object came (linkReported false).
    bool linkReported = false;
    double linkBytesPerS = 0;
    double seconds = 0;  // from the first command to the last pair
    double startS = 0;   // the first command, in seconds since the run started
    double endS = 0;     // the last pair, in seconds since the run started
    std::vector<std::string> errorSamples;
};

// What the run cost: the server's counters from /metrics before and after (every session's work in
// that time, not only this run's, if others use the server), and this process's own CPU time.
struct ResourceUse {
    bool serverKnown = false;
    std::string serverUnavailable;  // why not, when !serverKnown
    double serverCpuS = 0;
    double serverPairs = 0;
    double serverRenders = 0;
    double serverProjectionCacheHits = 0;
    double serverCoalesced = 0;
    double loadCpuS = 0;  // slabcast-load, all threads
};

struct LoadReport {
    nlohmann::json settings;
    double wallSeconds = 0;
    std::vector<ClientResult> clients;
    ResourceUse resources;

    nlohmann::json toJson() const;
    std::string table() const;
    std::string csv() const;
    // Lost, mismatched or torn pairs, failed connections (a loss not recovered by a reconnection) or
    // error messages: the run is not clean.
    bool clean() const;
};

// The p-th percentile (0..100) of the values, nearest rank; 0 for none.
double percentile(std::vector<double> values, double p);

}  // namespace slabcast::load
