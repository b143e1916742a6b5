#include "MetricsScrape.hpp"

#include <chrono>
#include <cstdlib>
#include <sstream>

#include "slabcast/connection/ClientContext.hpp"
#include "slabcast/connection/HttpFetch.hpp"

namespace slabcast::load {

using proto::ErrorCode;
using proto::makeError;

namespace {

// Calls sample(name, series, value) for each line that is a sample: `series` is the name with its
// {labels} as written, or the name alone.
template <class Sample>
void forEachSample(std::string_view text, Sample&& sample) {
    std::istringstream lines{std::string(text)};
    std::string line;
    while (std::getline(lines, line)) {
        if (line.empty() || line[0] == '#') {
            continue;
        }
        // name, optional {labels}, value (an optional timestamp after it is ignored).
        std::size_t nameEnd = line.find_first_of("{ ");
        if (nameEnd == std::string::npos || nameEnd == 0) {
            continue;
        }
        std::size_t valueStart = nameEnd;
        if (line[nameEnd] == '{') {
            // The closing brace outside any quoted label value (which may hold braces and \").
            bool quoted = false;
            valueStart = std::string::npos;
            for (std::size_t i = nameEnd + 1; i < line.size(); ++i) {
                if (quoted && line[i] == '\\') {
                    ++i;
                } else if (line[i] == '"') {
                    quoted = !quoted;
                } else if (!quoted && line[i] == '}') {
                    valueStart = i + 1;
                    break;
                }
            }
            if (valueStart == std::string::npos) {
                continue;
            }
        }
        const char* begin = line.c_str() + valueStart;
        char* end = nullptr;
        const double v = std::strtod(begin, &end);
        if (end == begin) {
            continue;
        }
        sample(line.substr(0, nameEnd), line.substr(0, valueStart), v);
    }
}

}  // namespace

std::map<std::string, double> parsePrometheusText(std::string_view text) {
    std::map<std::string, double> values;
    forEachSample(text,
                  [&](std::string name, const std::string&, double v) { values[std::move(name)] += v; });
    return values;
}

std::map<std::string, double> parsePrometheusSeries(std::string_view text) {
    std::map<std::string, double> values;
    forEachSample(text,
                  [&](const std::string&, std::string series, double v) { values[std::move(series)] += v; });
    return values;
}

proto::Result<std::string> fetchMetricsText(const std::string& host, int port, double timeoutS) {
    connection::ClientContext::logErrorsOnly();
    connection::HttpRequest request;
    request.host = host;
    request.port = port;
    request.path = "/metrics";
    request.origin = host;
    request.timeout = std::chrono::milliseconds(static_cast<int64_t>(timeoutS * 1000));
    auto response = connection::fetchHttp(request);
    const std::string where = "http://" + host + ":" + std::to_string(port) + "/metrics";
    if (!response) {
        return makeError(response.error().code, where + ": " + response.error().message);
    }
    if (response->status != 200) {
        return makeError(ErrorCode::IoError, where + ": HTTP status " + std::to_string(response->status));
    }
    return std::move(response->body);
}

proto::Result<std::map<std::string, double>> scrapeMetrics(const std::string& host, int port,
                                                           double timeoutS) {
    auto text = fetchMetricsText(host, port, timeoutS);
    if (!text) {
        return text.error();
    }
    return parsePrometheusText(*text);
}

double metricDelta(const std::map<std::string, double>& before, const std::map<std::string, double>& after,
                   const proto::MetricSpec& metric) {
    const std::string name(metric.name);
    const auto a = after.find(name), b = before.find(name);
    return a == after.end() || b == before.end() ? 0.0 : a->second - b->second;
}

}  // namespace slabcast::load
