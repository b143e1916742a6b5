#include "LoadReport.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace slabcast::load {

double percentile(std::vector<double> values, double p) {
    if (values.empty()) {
        return 0;
    }
    std::sort(values.begin(), values.end());
    const auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(values.size())));
    return values[std::min(values.size() - 1, rank == 0 ? 0 : rank - 1)];
}

namespace {

struct Summary {
    uint64_t commands = 0, pairs = 0, finals = 0, interactives = 0, distinct = 0, bytes = 0, errors = 0,
             wrong = 0, unanswered = 0, reconnects = 0, compared = 0, bytesFinal = 0, bytesInteractive = 0;
    // Over the sessions whose link the server measured: their estimates and the rates they received.
    int linkReported = 0, linkMeasured = 0;
    double linkBytesPerS = 0, linkUsedBytesPerS = 0;
    double seconds = 0;
    std::vector<double> outagesMs;
    double renderMs = 0, encodeMs = 0;
    std::vector<double> latencies;
    std::vector<double> beyondTwoRenders;
};

Summary summarise(const std::vector<const ClientResult*>& clients) {
    Summary s;
    for (const ClientResult* c : clients) {
        s.commands += c->commandsSent;
        s.pairs += c->pairs;
        s.finals += c->pairsFinal;
        s.interactives += c->pairsInteractive;
        s.distinct += c->distinctSeqs;
        s.bytes += c->bytes;
        s.bytesFinal += c->bytesFinal;
        s.bytesInteractive += c->bytesInteractive;
        s.linkReported += c->linkReported ? 1 : 0;
        if (c->linkBytesPerS > 0 && c->seconds > 0) {
            s.linkMeasured++;
            s.linkBytesPerS += c->linkBytesPerS;
            s.linkUsedBytesPerS += static_cast<double>(c->bytes) / c->seconds;
        }
        s.errors += c->errors + (c->connected ? 0 : 1);
        s.wrong += c->wrongPairs;
        s.compared += c->comparedPairs;
        s.unanswered += c->unanswered;
        s.reconnects += c->reconnects;
        s.outagesMs.insert(s.outagesMs.end(), c->outagesMs.begin(), c->outagesMs.end());
        s.seconds = std::max(s.seconds, c->seconds);
        s.renderMs += c->renderMsSum;
        s.encodeMs += c->encodeMsSum;
        s.latencies.insert(s.latencies.end(), c->latenciesMs.begin(), c->latenciesMs.end());
        s.beyondTwoRenders.insert(s.beyondTwoRenders.end(), c->beyondTwoRendersMs.begin(),
                                  c->beyondTwoRendersMs.end());
    }
    return s;
}

double mean(uint64_t sum, uint64_t n) {
    return n ? static_cast<double>(sum) / static_cast<double>(n) : 0.0;
}

// The share of the link the run used: what the sessions received a second (over each one's own
// window, from its first command to its last pair) over what the server measured their links to
// deliver while busy. A few tenths on a link the drag does not fill; about 1 where the link is the
// bottleneck. null where no session's link was measured (loopback usually: every pair drains at once).
nlohmann::json linkJson(const Summary& s) {
    return {{"sessions_reported", s.linkReported},
            {"sessions_measured", s.linkMeasured},
            {"rate_bytes_per_s", s.linkBytesPerS},
            {"used_bytes_per_s", s.linkUsedBytesPerS},
            {"share_used",
             s.linkMeasured ? nlohmann::json(s.linkUsedBytesPerS / s.linkBytesPerS) : nlohmann::json()}};
}

nlohmann::json summaryJson(const Summary& s, double seconds) {
    const double t = seconds > 0 ? seconds : 1;
    return {{"commands", s.commands},
            {"pairs", s.pairs},
            {"pairs_final", s.finals},
            {"pairs_interactive", s.interactives},
            {"pairs_per_s", static_cast<double>(s.pairs) / t},
            {"bytes", s.bytes},
            {"bytes_per_s", static_cast<double>(s.bytes) / t},
            {"bytes_per_pair", mean(s.bytes, s.pairs)},
            {"bytes_per_final_pair", mean(s.bytesFinal, s.finals)},
            {"bytes_per_interactive_pair", mean(s.bytesInteractive, s.interactives)},
            {"link", linkJson(s)},
            // 1 - (commands that got a pair of their own) / commands
            {"coalescing_ratio",
             s.commands ? 1.0 - static_cast<double>(s.distinct) / static_cast<double>(s.commands) : 0.0},
            {"latency_ms",
             {{"p50", percentile(s.latencies, 50)},
              {"p95", percentile(s.latencies, 95)},
              {"p99", percentile(s.latencies, 99)},
              {"max", s.latencies.empty() ? 0 : *std::max_element(s.latencies.begin(), s.latencies.end())},
              {"samples", s.latencies.size()}}},
            {"latency_beyond_two_renders_ms",
             {{"p50", percentile(s.beyondTwoRenders, 50)},
              {"p99", percentile(s.beyondTwoRenders, 99)},
              {"max", s.beyondTwoRenders.empty()
                          ? 0
                          : *std::max_element(s.beyondTwoRenders.begin(), s.beyondTwoRenders.end())}}},
            {"render_ms_mean", s.pairs ? s.renderMs / static_cast<double>(s.pairs) : 0.0},
            {"encode_ms_mean", s.pairs ? s.encodeMs / static_cast<double>(s.pairs) : 0.0},
            {"errors", s.errors},
            {"wrong_pairs", s.wrong},
            {"pairs_compared", s.compared},
            {"unanswered_commands", s.unanswered},
            {"reconnects", s.reconnects},
            {"outages_ms", s.outagesMs},
            {"outage_ms_max",
             s.outagesMs.empty() ? 0 : *std::max_element(s.outagesMs.begin(), s.outagesMs.end())},
            {"seconds", seconds}};
}

}  // namespace

nlohmann::json LoadReport::toJson() const {
    std::vector<const ClientResult*> all;
    for (const auto& c : clients) {
        all.push_back(&c);
    }
    nlohmann::json perClient = nlohmann::json::array();
    for (const auto& c : clients) {
        auto j = summaryJson(summarise({&c}), c.seconds);
        j["client"] = c.client;
        j["connected"] = c.connected;
        j["volume"] = c.volume;
        if (!c.failure.empty()) {
            j["failure"] = c.failure;
        }
        if (!c.errorSamples.empty()) {
            j["error_samples"] = c.errorSamples;
        }
        perClient.push_back(j);
    }
    const Summary total = summarise(all);
    const auto perPairMs = [](double seconds, double pairs) {
        return pairs > 0 ? seconds * 1e3 / pairs : 0.0;
    };
    nlohmann::json resourcesJson = {
        {"load_cpu_s", resources.loadCpuS},
        {"load_cpu_ms_per_pair", perPairMs(resources.loadCpuS, static_cast<double>(total.pairs))}};
    if (resources.serverKnown) {
        resourcesJson["server"] = {
            {"cpu_s", resources.serverCpuS},
            {"pairs_sent", resources.serverPairs},
            {"renders", resources.serverRenders},
            {"projection_cache_hits", resources.serverProjectionCacheHits},
            {"commands_coalesced", resources.serverCoalesced},
            {"cpu_ms_per_pair", perPairMs(resources.serverCpuS, resources.serverPairs)}};
    } else {
        resourcesJson["server_unavailable"] = resources.serverUnavailable;
    }
    return {{"settings", settings},
            {"total", summaryJson(total, wallSeconds)},
            {"clients", perClient},
            {"resources", resourcesJson},
            {"clean", clean()}};
}

std::string LoadReport::table() const {
    const auto j = toJson();
    std::string out;
    char line[256];
    std::snprintf(line, sizeof line, "%-7s %8s %7s %8s %6s %6s %9s %8s %6s %8s %8s %8s %8s %6s %5s\n",
                  "client", "commands", "pairs", "pairs/s", "final", "inter", "MB/s", "KB/pair", "link%",
                  "p50 ms", "p95 ms", "p99 ms", "max ms", "coal", "err");
    out += line;
    auto row = [&](const std::string& name, const nlohmann::json& s) {
        const auto& share = s["link"]["share_used"];
        const std::string linkPercent =
            share.is_null() ? "-" : std::to_string(std::lround(100 * share.get<double>()));
        std::snprintf(
            line, sizeof line,
            "%-7s %8llu %7llu %8.1f %6llu %6llu %9.2f %8.1f %6s %8.1f %8.1f %8.1f %8.1f %6.2f %5llu\n",
            name.c_str(), s["commands"].get<unsigned long long>(), s["pairs"].get<unsigned long long>(),
            s["pairs_per_s"].get<double>(), s["pairs_final"].get<unsigned long long>(),
            s["pairs_interactive"].get<unsigned long long>(), s["bytes_per_s"].get<double>() / 1e6,
            s["bytes_per_pair"].get<double>() / 1e3, linkPercent.c_str(),
            s["latency_ms"]["p50"].get<double>(), s["latency_ms"]["p95"].get<double>(),
            s["latency_ms"]["p99"].get<double>(), s["latency_ms"]["max"].get<double>(),
            s["coalescing_ratio"].get<double>(),
            s["errors"].get<unsigned long long>() + s["wrong_pairs"].get<unsigned long long>());
        out += line;
    };
    for (const auto& c : j["clients"]) {
        row(std::to_string(c["client"].get<int>()), c);
    }
    row("total", j["total"]);
    const auto& t = j["total"];
    std::snprintf(line, sizeof line,
                  "wrong pairs %llu, unanswered commands %llu, errors %llu, render %.2f ms, encode %.2f ms a "
                  "pair: %s\n",
                  t["wrong_pairs"].get<unsigned long long>(),
                  t["unanswered_commands"].get<unsigned long long>(), t["errors"].get<unsigned long long>(),
                  t["render_ms_mean"].get<double>(), t["encode_ms_mean"].get<double>(),
                  clean() ? "clean" : "NOT CLEAN");
    out += line;
    if (t["reconnects"].get<unsigned long long>() > 0 || !t["outages_ms"].empty()) {
        std::snprintf(line, sizeof line,
                      "reconnects %llu (%zu outages; the longest %.0f ms from the loss to the first pair of "
                      "the reopened session)\n",
                      t["reconnects"].get<unsigned long long>(), t["outages_ms"].size(),
                      t["outage_ms_max"].get<double>());
        out += line;
    }
    const auto& link = t["link"];
    std::string linkText = "no session's link measured (a link that drains every pair at once is not)";
    if (!link["share_used"].is_null()) {
        char buffer[160];
        std::snprintf(buffer, sizeof buffer, "%.0f %% of the %.2f MB/s the server measured for %d session(s)",
                      100 * link["share_used"].get<double>(), link["rate_bytes_per_s"].get<double>() / 1e6,
                      link["sessions_measured"].get<int>());
        linkText = buffer;
    } else if (link["sessions_reported"].get<int>() == 0) {
        linkText = "the server reported no link estimate";
    }
    std::snprintf(line, sizeof line,
                  "bytes a pair %.1f KB (final %.1f KB, interactive %.1f KB); link used: %s\n",
                  t["bytes_per_pair"].get<double>() / 1e3, t["bytes_per_final_pair"].get<double>() / 1e3,
                  t["bytes_per_interactive_pair"].get<double>() / 1e3, linkText.c_str());
    out += line;
    const auto& beyond = t["latency_beyond_two_renders_ms"];
    std::snprintf(line, sizeof line,
                  "latency beyond the answering pair's render and the one before it: p50 %.1f, p99 %.1f, "
                  "max %.1f ms\n",
                  beyond["p50"].get<double>(), beyond["p99"].get<double>(), beyond["max"].get<double>());
    out += line;
    const auto& r = j["resources"];
    if (r.contains("server")) {
        const auto& sv = r["server"];
        std::snprintf(line, sizeof line,
                      "server: %.2f CPU ms a pair (%.0f pairs sent, %.0f renders, %.0f from the cached "
                      "projection); slabcast-load: %.2f CPU ms a pair\n",
                      sv["cpu_ms_per_pair"].get<double>(), sv["pairs_sent"].get<double>(),
                      sv["renders"].get<double>(), sv["projection_cache_hits"].get<double>(),
                      r["load_cpu_ms_per_pair"].get<double>());
    } else {
        std::snprintf(
            line, sizeof line, "server metrics unavailable (%s); slabcast-load: %.2f CPU ms a pair\n",
            r["server_unavailable"].get<std::string>().c_str(), r["load_cpu_ms_per_pair"].get<double>());
    }
    out += line;
    return out;
}

std::string LoadReport::csv() const {
    const auto j = toJson();
    std::string out =
        "client,commands,pairs,pairs_per_s,pairs_final,pairs_interactive,bytes_per_s,coalescing_ratio,p50_ms,"
        "p95_ms,"
        "p99_ms,max_ms,errors,wrong_pairs,unanswered_commands,bytes_per_pair,bytes_per_final_pair,"
        "bytes_per_interactive_pair,link_rate_bytes_per_s,link_share_used\n";
    auto row = [&](const std::string& name, const nlohmann::json& s) {
        char line[512];
        const auto& share = s["link"]["share_used"];
        const std::string shareText = share.is_null() ? "" : std::to_string(share.get<double>());
        std::snprintf(line, sizeof line,
                      "%s,%llu,%llu,%.3f,%llu,%llu,%.1f,%.4f,%.3f,%.3f,%.3f,%.3f,%llu,%llu,%llu,%.1f,%.1f,%."
                      "1f,%.1f,%s\n",
                      name.c_str(), s["commands"].get<unsigned long long>(),
                      s["pairs"].get<unsigned long long>(), s["pairs_per_s"].get<double>(),
                      s["pairs_final"].get<unsigned long long>(),
                      s["pairs_interactive"].get<unsigned long long>(), s["bytes_per_s"].get<double>(),
                      s["coalescing_ratio"].get<double>(), s["latency_ms"]["p50"].get<double>(),
                      s["latency_ms"]["p95"].get<double>(), s["latency_ms"]["p99"].get<double>(),
                      s["latency_ms"]["max"].get<double>(), s["errors"].get<unsigned long long>(),
                      s["wrong_pairs"].get<unsigned long long>(),
                      s["unanswered_commands"].get<unsigned long long>(), s["bytes_per_pair"].get<double>(),
                      s["bytes_per_final_pair"].get<double>(), s["bytes_per_interactive_pair"].get<double>(),
                      s["link"]["rate_bytes_per_s"].get<double>(), shareText.c_str());
        out += line;
    };
    for (const auto& c : j["clients"]) {
        row(std::to_string(c["client"].get<int>()), c);
    }
    row("total", j["total"]);
    return out;
}

bool LoadReport::clean() const {
    for (const auto& c : clients) {
        if (!c.connected || !c.failure.empty() || c.errors || c.wrongPairs || c.unanswered) {
            return false;
        }
    }
    return !clients.empty();
}

}  // namespace slabcast::load
