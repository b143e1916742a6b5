#pragma once
// slabcast-load --soak: everything a long unattended run throws at a server, all at once, for a
// duration, while the server's resident memory is sampled.
//   - well-behaved clients in rounds (connecting and leaving): runLoad with two clients replaying
//     the same states, so every pair is checked (decodes, right size, seq, same bytes as the other
//     client's) and every command must be answered;
//   - misbehaving clients on bare sockets (RawWebSocket), one after another: slow readers (whose
//     pairs are checked too), readers that never read, garbage senders, oversized and fragmented
//     frames, clients that vanish with a TCP reset mid-pair, and half-open connections;
//   - the server's RSS once a second, from /proc/PID/status with a PID, else from its /metrics
//     (process_resident_memory_bytes).
// After a warm-up, a least-squares line is fitted to RSS over time; the soak fails if its slope is
// over the bound and RSS rose over the bound's worth from the warm-up's end to the soak's end, if any pair
// was lost, torn or mismatched, or if the server stopped answering. Threads: the caller's (well-behaved
// rounds), one for the misbehavers, one sampler; joined before runSoak returns.

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "LoadRunner.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::load {

struct SoakOptions {
    LoadOptions load;  // host, port, token, volume, script, image size; clients and duration are the soak's
    double durationS = 60;         // the whole soak
    double roundS = 8;             // each well-behaved round
    int serverPid = 0;             // 0: sample RSS from /metrics
    double warmupS = -1;           // < 0: a quarter of the duration, at least 10 s
    double maxSlopeMbPerHour = 0;  // 0: the default bound (SoakReport::DEFAULT_MAX_SLOPE_MB_PER_HOUR)
};

struct RssSample {
    double tS = 0;
    double rssMb = 0;
};

struct SoakReport {
    // A slab server's heap settles within the warm-up; what remains is allocator noise of a few MB,
    // which over an hour-long fit is well under this. A leak of one pair's buffers per session (a
    // 512x512 pair is 0.5 MB) at the soak's churn grows by hundreds of MB an hour.
    static constexpr double DEFAULT_MAX_SLOPE_MB_PER_HOUR = 60;

    double durationS = 0;
    double warmupS = 0;
    double maxSlopeMbPerHour = 0;
    std::vector<RssSample> rss;
    double slopeMbPerHour = 0;  // fitted after the warm-up
    double rssStartMb = 0, rssAfterWarmupMb = 0, rssEndMb = 0, rssMaxMb = 0;
    bool serverAliveAtEnd = false;
    std::string rssSource;

    // Well-behaved rounds.
    int rounds = 0;
    uint64_t commands = 0, pairs = 0, lost = 0, wrong = 0, errors = 0, failedConnections = 0;
    std::vector<std::string> problems;  // first few, for the table
    // Misbehavers: episodes per kind, and the slow readers' pairs.
    std::vector<std::pair<std::string, uint64_t>> episodes;
    uint64_t slowReaderPairs = 0, slowReaderTorn = 0;
    double serverPairsSent = 0;  // slabcast_pairs_sent_total over the soak (every client's)

    // A leak grows RSS steadily, so both the fitted slope and the rise from the warm-up's end to the
    // soak's end are over the bound. An allocator step that is given back (ASan's quarantine in a
    // CI sanitizer soak of 60 s: 441 MB after the warm-up, a step to 476, 421 at the end, a fit of
    // +2,071 MB/h against the bound's 2,000) bends the fit but not the rise; the soak fails only
    // when both are over.
    double riseBoundMb() const { return maxSlopeMbPerHour * std::max(0.0, durationS - warmupS) / 3600.0; }
    bool slopeOk() const {
        return slopeMbPerHour <= maxSlopeMbPerHour || rssEndMb - rssAfterWarmupMb <= riseBoundMb();
    }
    bool clean() const;
    std::string table() const;
    std::string csv() const;
    // Writes CSV to csvPath and, when pngPath is not empty, a plot with gnuplot (a warning on stderr
    // when gnuplot is missing). Returns false when a file could not be written.
    bool write(const std::string& csvPath, const std::string& pngPath) const;
};

// Least-squares slope of y over x; 0 for fewer than two points.
double fitSlope(const std::vector<RssSample>& samples, double fromS);

proto::Result<SoakReport> runSoak(const SoakOptions& options);

}  // namespace slabcast::load
