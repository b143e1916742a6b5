#include "session/ServerMetrics.hpp"

#include <cstdio>

namespace slabcast::session {

void Histogram::observe(double seconds) {
    std::size_t i = 0;
    while (i < BOUNDS_S.size() && seconds > BOUNDS_S[i]) {
        ++i;
    }
    mBuckets[i].fetch_add(1, std::memory_order_relaxed);
    mCount.fetch_add(1, std::memory_order_relaxed);
    mSumNs.fetch_add(static_cast<uint64_t>(seconds * 1e9), std::memory_order_relaxed);
}

double Histogram::meanSeconds() const {
    const uint64_t n = mCount.load();
    return n == 0 ? 0.0 : static_cast<double>(mSumNs.load()) * 1e-9 / static_cast<double>(n);
}

void Histogram::write(std::string& out, const std::string& name, const std::string& help) const {
    out += "# HELP " + name + " " + help + "\n# TYPE " + name + " histogram\n";
    uint64_t cumulative = 0;
    char line[160];
    for (std::size_t i = 0; i <= BOUNDS_S.size(); ++i) {
        cumulative += mBuckets[i].load(std::memory_order_relaxed);
        if (i < BOUNDS_S.size()) {
            std::snprintf(line, sizeof line, "%s_bucket{le=\"%g\"} %llu\n", name.c_str(), BOUNDS_S[i],
                          static_cast<unsigned long long>(cumulative));
        } else {
            std::snprintf(line, sizeof line, "%s_bucket{le=\"+Inf\"} %llu\n", name.c_str(),
                          static_cast<unsigned long long>(cumulative));
        }
        out += line;
    }
    std::snprintf(line, sizeof line, "%s_sum %.9f\n%s_count %llu\n", name.c_str(),
                  static_cast<double>(mSumNs.load()) * 1e-9, name.c_str(),
                  static_cast<unsigned long long>(mCount.load()));
    out += line;
}

namespace {

void counter(std::string& out, const char* name, const char* help, uint64_t value,
             const char* type = "counter") {
    out += std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " " + type + "\n" + name + " " +
           std::to_string(value) + "\n";
}

}  // namespace

std::string ServerMetrics::prometheusText() const {
    std::string out;
    counter(out, "slabcast_sessions", "Open websocket sessions.", static_cast<uint64_t>(sessions.load()),
            "gauge");
    counter(out, "slabcast_sessions_total", "Websocket sessions accepted.", sessionsTotal.load());
    counter(out, "slabcast_commands_total", "Control messages received.", commands.load());
    out +=
        "# HELP slabcast_pairs_sent_total Stereo pairs sent, by quality.\n# TYPE slabcast_pairs_sent_total "
        "counter\n";
    out += "slabcast_pairs_sent_total{quality=\"final\"} " + std::to_string(pairsFinal.load()) + "\n";
    out += "slabcast_pairs_sent_total{quality=\"interactive\"} " + std::to_string(pairsInteractive.load()) +
           "\n";
    counter(out, "slabcast_pairs_coalesced_total",
            "View commands superseded by a later one before rendering.", pairsCoalesced.load());
    counter(out, "slabcast_pairs_replaced_total", "Rendered pairs replaced by a newer one before sending.",
            pairsReplaced.load());
    counter(out, "slabcast_renders_total", "Renders run.", renders.load());
    counter(out, "slabcast_render_shares_total",
            "Pairs that reused a render or encoding made for the same state.", renderShares.load());
    counter(out, "slabcast_projection_cache_hits_total", "Renders that only re-mapped the cached projection.",
            projectionCacheHits.load());
    counter(out, "slabcast_bytes_sent_total", "Bytes of pair frames sent.", bytesSent.load());
    counter(out, "slabcast_errors_total", "Error messages sent to clients.", errors.load());
    counter(out, "slabcast_render_errors_total", "Renders or encodings that failed.", renderErrors.load());
    counter(out, "slabcast_refused_connections_total", "Connections refused (token, origin, session limit).",
            refusedConnections.load());
    renderSeconds.write(out, "slabcast_render_seconds", "Time one render took.");
    encodeSeconds.write(out, "slabcast_encode_seconds", "Time encoding one pair took.");
    return out;
}

}  // namespace slabcast::session
