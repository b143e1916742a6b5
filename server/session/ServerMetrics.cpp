#include "session/ServerMetrics.hpp"

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <functional>

#include <sys/resource.h>
#include <unistd.h>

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

// A Prometheus label value: backslash, double quote and newline escaped.
std::string labelValue(const std::string& value) {
    std::string out;
    for (char c : value) {
        if (c == '\\' || c == '"') {
            out += '\\';
            out += c;
        } else if (c == '\n') {
            out += "\\n";
        } else {
            out += c;
        }
    }
    return out;
}

// Taken while the program starts (dynamic initialisation, before main).
const uint64_t PROCESS_START_S = static_cast<uint64_t>(std::time(nullptr));

// The standard process_* metrics of Prometheus client libraries, from getrusage and /proc.
void writeProcessMetrics(std::string& out) {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    const double cpu = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                       static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) * 1e-6;
    char line[128];
    std::snprintf(line, sizeof line, "%.6f", cpu);
    out +=
        "# HELP process_cpu_seconds_total User and system CPU time spent, in seconds.\n"
        "# TYPE process_cpu_seconds_total counter\nprocess_cpu_seconds_total " +
        std::string(line) + "\n";
    long pages = 0, residentPages = 0;
    if (std::ifstream statm("/proc/self/statm"); statm >> pages >> residentPages) {
        counter(out, "process_resident_memory_bytes", "Resident memory size in bytes.",
                static_cast<uint64_t>(residentPages) * static_cast<uint64_t>(sysconf(_SC_PAGESIZE)), "gauge");
    }
    counter(out, "process_start_time_seconds", "Start time of the process since the Unix epoch, in seconds.",
            PROCESS_START_S, "gauge");
}

}  // namespace

void ServerMetrics::setRenderer(std::string backend, std::string name) {
    std::lock_guard lock(mRendererMutex);
    mRendererBackend = std::move(backend);
    mRendererName = std::move(name);
}

void ServerMetrics::setWorkerCount(std::size_t n) {
    std::lock_guard lock(mRendererMutex);
    mWorkers.clear();
    for (std::size_t i = 0; i < n; ++i) {
        mWorkers.push_back(std::make_unique<WorkerMetrics>());
    }
    mWorkerDevices.assign(n, "");
}

std::size_t ServerMetrics::workerCount() const {
    std::lock_guard lock(mRendererMutex);
    return mWorkers.size();
}

void ServerMetrics::setWorkerDevice(std::size_t i, std::string device) {
    std::lock_guard lock(mRendererMutex);
    mWorkerDevices.at(i) = std::move(device);
}

void ServerMetrics::writeWorkerMetrics(std::string& out) const {
    std::lock_guard lock(mRendererMutex);
    if (mWorkers.empty()) {
        return;
    }
    struct Family {
        const char* name;
        const char* type;
        const char* help;
        std::function<std::string(const WorkerMetrics&)> value;
    };
    const Family families[] = {
        {"slabcast_worker_up", "gauge", "1 while the render worker renders, 0 once it has been taken out.",
         [](const WorkerMetrics& w) { return std::to_string(w.up.load()); }},
        {"slabcast_worker_renders_total", "counter", "Renders run by the worker.",
         [](const WorkerMetrics& w) { return std::to_string(w.renders.load()); }},
        {"slabcast_worker_busy_seconds_total", "counter", "Time the worker spent rendering and uploading.",
         [](const WorkerMetrics& w) {
             char v[32];
             std::snprintf(v, sizeof v, "%.6f", static_cast<double>(w.busyNs.load()) * 1e-9);
             return std::string(v);
         }},
        {"slabcast_worker_queue_length", "gauge", "The worker's sessions waiting for a render.",
         [](const WorkerMetrics& w) { return std::to_string(w.queue.load()); }},
        {"slabcast_worker_sessions", "gauge", "Sessions assigned to the worker.",
         [](const WorkerMetrics& w) { return std::to_string(w.sessions.load()); }},
        {"slabcast_worker_resident_bytes", "gauge", "HU bytes of the volumes the worker's renderer holds.",
         [](const WorkerMetrics& w) { return std::to_string(w.residentBytes.load()); }},
        {"slabcast_worker_failures_total", "counter", "Renders or renderer starts of the worker that failed.",
         [](const WorkerMetrics& w) { return std::to_string(w.failures.load()); }},
    };
    for (const Family& f : families) {
        out += std::string("# HELP ") + f.name + " " + f.help + "\n# TYPE " + f.name + " " + f.type + "\n";
        for (std::size_t i = 0; i < mWorkers.size(); ++i) {
            out += std::string(f.name) + "{worker=\"" + std::to_string(i) + "\",device=\"" +
                   labelValue(mWorkerDevices[i]) + "\"} " + f.value(*mWorkers[i]) + "\n";
        }
    }
}

void ServerMetrics::setVolumeErrors(const std::string& volume, const std::string& encoding,
                                    std::vector<double> stepErrors, std::vector<int> measurements) {
    std::lock_guard lock(mRendererMutex);
    stepErrors.resize(std::min(stepErrors.size(), MAX_LADDER_STEPS));
    measurements.resize(stepErrors.size());
    mVolumeErrors[{volume, encoding}] = VolumeErrors{std::move(stepErrors), std::move(measurements)};
}

void ServerMetrics::setQualityLadder(std::vector<std::pair<std::string, double>> namesAndErrors) {
    std::lock_guard lock(mRendererMutex);
    namesAndErrors.resize(std::min(namesAndErrors.size(), MAX_LADDER_STEPS));
    mLadder = std::move(namesAndErrors);
}

std::string ServerMetrics::prometheusText() const {
    std::string out;
    {
        // An info metric (the OpenMetrics convention as Prometheus clients write it: a gauge of 1
        // whose labels carry the information).
        std::lock_guard lock(mRendererMutex);
        if (!mRendererBackend.empty()) {
            out +=
                "# HELP slabcast_renderer_info The renderer in use: its backend and its name.\n"
                "# TYPE slabcast_renderer_info gauge\n"
                "slabcast_renderer_info{backend=\"" +
                labelValue(mRendererBackend) + "\",renderer=\"" + labelValue(mRendererName) + "\"} 1\n";
        }
        if (!mLadder.empty()) {
            out +=
                "# HELP slabcast_interactive_pairs_total Interactive pairs sent, by the quality setting "
                "that "
                "made them (hello's quality_ladder; \"other\": a fixed setting not on it).\n"
                "# TYPE slabcast_interactive_pairs_total counter\n";
            for (std::size_t i = 0; i < mLadder.size(); ++i) {
                out += "slabcast_interactive_pairs_total{setting=\"" + labelValue(mLadder[i].first) + "\"} " +
                       std::to_string(interactiveBySetting[i].load()) + "\n";
            }
            out += "slabcast_interactive_pairs_total{setting=\"other\"} " +
                   std::to_string(interactiveBySetting[MAX_LADDER_STEPS].load()) + "\n";
            auto number = [](double v) {
                char buf[32];
                std::snprintf(buf, sizeof buf, "%.4g", v);
                return std::string(buf);
            };
            out +=
                "# HELP slabcast_quality_setting_ladder_error_counts Each quality setting's mean absolute "
                "error against the float64 reference on the ladder's own volume (8-bit display counts; "
                "slabcast-bench quality).\n"
                "# TYPE slabcast_quality_setting_ladder_error_counts gauge\n";
            for (const auto& [name, error] : mLadder) {
                out += "slabcast_quality_setting_ladder_error_counts{setting=\"" + labelValue(name) + "\"} " +
                       number(error) + "\n";
            }
            if (!mVolumeErrors.empty()) {
                out +=
                    "# HELP slabcast_quality_setting_error_counts Each quality setting's mean absolute error "
                    "as pair headers now report it on each volume, to sessions whose interactive encoding "
                    "loses as `encoding` says: measured there against the accurate pair of the same view, "
                    "or the ladder's error scaled by the measured ones (8-bit display counts; s1p1 is the "
                    "interactive encoding's loss where that is lossy).\n"
                    "# TYPE slabcast_quality_setting_error_counts gauge\n";
                std::string measurements =
                    "# HELP slabcast_quality_setting_error_measurements How many measurements on the "
                    "volume each setting's reported error rests on (0: the ladder's, scaled).\n"
                    "# TYPE slabcast_quality_setting_error_measurements gauge\n";
                for (const auto& [key, v] : mVolumeErrors) {
                    for (std::size_t i = 0; i < v.errors.size() && i < mLadder.size(); ++i) {
                        const std::string labels = "{setting=\"" + labelValue(mLadder[i].first) +
                                                   "\",volume=\"" + labelValue(key.first) + "\",encoding=\"" +
                                                   labelValue(key.second) + "\"} ";
                        out += "slabcast_quality_setting_error_counts" + labels + number(v.errors[i]) + "\n";
                        measurements += "slabcast_quality_setting_error_measurements" + labels +
                                        std::to_string(i < v.measurements.size() ? v.measurements[i] : 0) +
                                        "\n";
                    }
                }
                out += measurements;
            }
        }
    }
    counter(out, "slabcast_sessions", "Open websocket sessions.", static_cast<uint64_t>(sessions.load()),
            "gauge");
    counter(out, "slabcast_sessions_total", "Websocket sessions accepted.", sessionsTotal.load());
    counter(out, "slabcast_commands_total", "Control messages received.", commands.load());
    out +=
        "# HELP slabcast_pairs_sent_total Stereo pairs sent, by quality.\n# TYPE "
        "slabcast_pairs_sent_total "
        "counter\n";
    out += "slabcast_pairs_sent_total{quality=\"final\"} " + std::to_string(pairsFinal.load()) + "\n";
    out += "slabcast_pairs_sent_total{quality=\"interactive\"} " + std::to_string(pairsInteractive.load()) +
           "\n";
    counter(out, "slabcast_pairs_coalesced_total",
            "View commands superseded by a later one before rendering.", pairsCoalesced.load());
    counter(out, "slabcast_pairs_replaced_total", "Rendered pairs replaced by a newer one before sending.",
            pairsReplaced.load());
    counter(out, "slabcast_pairs_link_limited_total",
            "Interactive pairs given a lower JPEG quality or scale to fit their session's measured link.",
            pairsLinkLimited.load());
    counter(out, "slabcast_renders_total", "Renders run.", renders.load());
    counter(out, "slabcast_render_shares_total",
            "Pairs that reused a render or encoding made for the same state.", renderShares.load());
    counter(out, "slabcast_projection_cache_hits_total", "Renders that only re-mapped the cached projection.",
            projectionCacheHits.load());
    counter(out, "slabcast_idle_calibrations_total",
            "Renders an idle worker made to measure a kind of quality step no pair had measured.",
            idleCalibrations.load());
    counter(out, "slabcast_bytes_sent_total", "Bytes of pair frames sent.", bytesSent.load());
    out +=
        "# HELP slabcast_errors_total Error messages sent to clients, by code.\n"
        "# TYPE slabcast_errors_total counter\n";
    for (std::size_t i = 0; i < errors.size(); ++i) {
        out += "slabcast_errors_total{code=\"" +
               std::string(proto::errorCodeName(static_cast<proto::ErrorCode>(i))) + "\"} " +
               std::to_string(errors[i].load(std::memory_order_relaxed)) + "\n";
    }
    counter(out, "slabcast_render_errors_total", "Renders or encodings that failed.", renderErrors.load());
    counter(out, "slabcast_refused_connections_total", "Connections refused (token, origin, session limit).",
            refusedConnections.load());
    counter(out, "slabcast_refused_full_total",
            "Websocket handshakes answered 503 because every session (max_sessions) was in use.",
            refusedFull.load());
    counter(out, "slabcast_volume_loads_total", "Volumes loaded from disk (at start-up or on open).",
            volumeLoads.load());
    counter(out, "slabcast_volume_load_failures_total", "Volume loads that failed.",
            volumeLoadFailures.load());
    counter(out, "slabcast_volume_evictions_total",
            "Resident volumes dropped (least recently used, no session open) to stay within the budget.",
            volumeEvictions.load());
    counter(out, "slabcast_volumes_resident_bytes", "HU bytes of the volumes held in host memory.",
            volumesResidentBytes.load(), "gauge");
    writeWorkerMetrics(out);
    renderSeconds.write(out, "slabcast_render_seconds", "Time one render took.");
    encodeSeconds.write(out, "slabcast_encode_seconds", "Time encoding one pair took.");
    writeProcessMetrics(out);
    return out;
}

}  // namespace slabcast::session
