#pragma once
// One metric of the server's /metrics as the table proto/metrics.json lists it (the constants are in
// the generated slabcast/proto/MetricNames.hpp), and the Prometheus text lines every writer of
// /metrics starts a metric with.

#include <string>
#include <string_view>

namespace slabcast::proto {

struct MetricSpec {
    std::string_view name;
    std::string_view type;  // counter, gauge or histogram
    std::string_view help;
};

// A metric a prometheus-adapter rule computes from one of the server's (deploy/README.md has the
// rule); the HPA scales on one, so it is listed beside the metric it comes from.
struct DerivedMetric {
    std::string_view name;
    const MetricSpec* from;
    std::string_view help;
};

// A metric's "# HELP" and "# TYPE" lines in the Prometheus text format.
inline std::string metricHead(const MetricSpec& m) {
    const std::string name(m.name);
    return "# HELP " + name + " " + std::string(m.help) + "\n# TYPE " + name + " " + std::string(m.type) +
           "\n";
}

// A metric of one sample without labels: its head lines and "name value".
inline std::string metricText(const MetricSpec& m, const std::string& value) {
    return metricHead(m) + std::string(m.name) + " " + value + "\n";
}

}  // namespace slabcast::proto
