#include "session/ServerMetrics.hpp"

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <functional>

#include <sys/resource.h>
#include <unistd.h>

#include "slabcast/proto/MetricNames.hpp"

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

void Histogram::write(std::string& out, const proto::MetricSpec& metric) const {
    out += proto::metricHead(metric);
    const std::string name(metric.name);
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

namespace metric = proto::metric;

// A metric of one unlabelled sample.
void single(std::string& out, const proto::MetricSpec& m, uint64_t value) {
    out += proto::metricText(m, std::to_string(value));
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
    out += proto::metricText(metric::PROCESS_CPU_SECONDS, line);
    long pages = 0, residentPages = 0;
    if (std::ifstream statm("/proc/self/statm"); statm >> pages >> residentPages) {
        single(out, metric::PROCESS_RESIDENT_MEMORY,
               static_cast<uint64_t>(residentPages) * static_cast<uint64_t>(sysconf(_SC_PAGESIZE)));
    }
    single(out, metric::PROCESS_START_TIME, PROCESS_START_S);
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
        const proto::MetricSpec& metric;
        std::function<std::string(const WorkerMetrics&)> value;
    };
    const Family families[] = {
        {metric::WORKER_UP, [](const WorkerMetrics& w) { return std::to_string(w.up.load()); }},
        {metric::WORKER_RENDERS, [](const WorkerMetrics& w) { return std::to_string(w.renders.load()); }},
        {metric::WORKER_BUSY_SECONDS,
         [](const WorkerMetrics& w) {
             char v[32];
             std::snprintf(v, sizeof v, "%.6f", static_cast<double>(w.busyNs.load()) * 1e-9);
             return std::string(v);
         }},
        {metric::WORKER_QUEUE_LENGTH, [](const WorkerMetrics& w) { return std::to_string(w.queue.load()); }},
        {metric::WORKER_SESSIONS, [](const WorkerMetrics& w) { return std::to_string(w.sessions.load()); }},
        {metric::WORKER_RESIDENT_BYTES,
         [](const WorkerMetrics& w) { return std::to_string(w.residentBytes.load()); }},
        {metric::WORKER_FAILURES, [](const WorkerMetrics& w) { return std::to_string(w.failures.load()); }},
    };
    for (const Family& f : families) {
        out += proto::metricHead(f.metric);
        for (std::size_t i = 0; i < mWorkers.size(); ++i) {
            out += std::string(f.metric.name) + "{worker=\"" + std::to_string(i) + "\",device=\"" +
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

// The ladder's interactive pairs and errors, and each volume's measured ones (mRendererMutex held).
void ServerMetrics::writeQualityMetrics(std::string& out) const {
    auto sample = [](const proto::MetricSpec& m, const std::string& labels, const std::string& value) {
        return std::string(m.name) + "{" + labels + "} " + value + "\n";
    };
    if (!mLadder.empty()) {
        out += proto::metricHead(metric::INTERACTIVE_PAIRS);
        for (std::size_t i = 0; i < mLadder.size(); ++i) {
            out += sample(metric::INTERACTIVE_PAIRS, "setting=\"" + labelValue(mLadder[i].first) + "\"",
                          std::to_string(interactiveBySetting[i].load()));
        }
        out += sample(metric::INTERACTIVE_PAIRS, "setting=\"other\"",
                      std::to_string(interactiveBySetting[MAX_LADDER_STEPS].load()));
        auto number = [](double v) {
            char buf[32];
            std::snprintf(buf, sizeof buf, "%.4g", v);
            return std::string(buf);
        };
        out += proto::metricHead(metric::LADDER_ERROR_COUNTS);
        for (const auto& [name, error] : mLadder) {
            out += sample(metric::LADDER_ERROR_COUNTS, "setting=\"" + labelValue(name) + "\"", number(error));
        }
        if (!mVolumeErrors.empty()) {
            out += proto::metricHead(metric::ERROR_COUNTS);
            std::string measurements = proto::metricHead(metric::ERROR_MEASUREMENTS);
            for (const auto& [key, v] : mVolumeErrors) {
                for (std::size_t i = 0; i < v.errors.size() && i < mLadder.size(); ++i) {
                    const std::string labels = "setting=\"" + labelValue(mLadder[i].first) + "\",volume=\"" +
                                               labelValue(key.first) + "\",encoding=\"" +
                                               labelValue(key.second) + "\"";
                    out += sample(metric::ERROR_COUNTS, labels, number(v.errors[i]));
                    measurements += sample(metric::ERROR_MEASUREMENTS, labels,
                                           std::to_string(i < v.measurements.size() ? v.measurements[i] : 0));
                }
            }
            out += measurements;
        }
    }
}

std::string ServerMetrics::prometheusText() const {
    // A labelled sample: the metric's name, its labels and its value.
    auto sample = [](const proto::MetricSpec& m, const std::string& labels, const std::string& value) {
        return std::string(m.name) + "{" + labels + "} " + value + "\n";
    };
    std::string out;
    {
        // An info metric (the OpenMetrics convention as Prometheus clients write it: a gauge of 1
        // whose labels carry the information).
        std::lock_guard lock(mRendererMutex);
        if (!mRendererBackend.empty()) {
            out += proto::metricHead(metric::RENDERER_INFO) +
                   sample(metric::RENDERER_INFO,
                          "backend=\"" + labelValue(mRendererBackend) + "\",renderer=\"" +
                              labelValue(mRendererName) + "\"",
                          "1");
        }
        writeQualityMetrics(out);
    }
    single(out, metric::SESSIONS, static_cast<uint64_t>(sessions.load()));
    single(out, metric::SESSIONS_TOTAL, sessionsTotal.load());
    single(out, metric::COMMANDS, commands.load());
    out += proto::metricHead(metric::PAIRS_SENT);
    out += sample(metric::PAIRS_SENT, "quality=\"final\"", std::to_string(pairsFinal.load()));
    out += sample(metric::PAIRS_SENT, "quality=\"interactive\"", std::to_string(pairsInteractive.load()));
    single(out, metric::PAIRS_COALESCED, pairsCoalesced.load());
    single(out, metric::PAIRS_REPLACED, pairsReplaced.load());
    single(out, metric::PAIRS_LINK_LIMITED, pairsLinkLimited.load());
    single(out, metric::FINALS_FOR_SLOW_LINKS, finalsForSlowLinks.load());
    single(out, metric::VIDEO_KEYFRAMES, videoKeyframes.load());
    single(out, metric::VIDEO_FRAMES_REPLACED, videoFramesReplaced.load());
    single(out, metric::RENDERS, renders.load());
    single(out, metric::RENDER_SHARES, renderShares.load());
    single(out, metric::PROJECTION_CACHE_HITS, projectionCacheHits.load());
    single(out, metric::IDLE_CALIBRATIONS, idleCalibrations.load());
    out += proto::metricHead(metric::CALIBRATION_SECONDS);
    for (const auto& [kind, ns] :
         {std::pair{"shown", &calibrationShownNs}, std::pair{"idle", &calibrationIdleNs}}) {
        out += sample(metric::CALIBRATION_SECONDS, std::string("kind=\"") + kind + "\"",
                      std::to_string(static_cast<double>(ns->load()) * 1e-9));
    }
    single(out, metric::BYTES_SENT, bytesSent.load());
    out += proto::metricHead(metric::ERRORS);
    for (std::size_t i = 0; i < errors.size(); ++i) {
        out += sample(metric::ERRORS,
                      "code=\"" + std::string(proto::errorCodeName(static_cast<proto::ErrorCode>(i))) + "\"",
                      std::to_string(errors[i].load(std::memory_order_relaxed)));
    }
    single(out, metric::RENDER_ERRORS, renderErrors.load());
    single(out, metric::REFUSED_CONNECTIONS, refusedConnections.load());
    single(out, metric::REFUSED_FULL, refusedFull.load());
    single(out, metric::VOLUME_LOADS, volumeLoads.load());
    single(out, metric::VOLUME_LOAD_FAILURES, volumeLoadFailures.load());
    single(out, metric::VOLUME_EVICTIONS, volumeEvictions.load());
    single(out, metric::VOLUMES_RESIDENT_BYTES, volumesResidentBytes.load());
    writeWorkerMetrics(out);
    renderSeconds.write(out, metric::RENDER_SECONDS);
    encodeSeconds.write(out, metric::ENCODE_SECONDS);
    writeProcessMetrics(out);
    return out;
}

}  // namespace slabcast::session
