#pragma once
// Reads a slabcast-server's /metrics (Prometheus text) before and after a load run, so that the
// report can say what the run cost the server: CPU seconds a pair, renders, cached-projection hits.
// The load tester shares the machine with the server on loopback, so its pairs/s alone cannot tell
// a slow server from a saturated client; the server's own CPU per pair can.

#include <map>
#include <string>
#include <string_view>

#include "slabcast/proto/MetricNames.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::load {

// Each sample's value summed over its labels, by metric name: "slabcast_pairs_sent_total" is the
// sum of its final and interactive series; histogram lines keep their suffixed names. Comments and
// lines that do not parse are skipped.
std::map<std::string, double> parsePrometheusText(std::string_view text);

// Each sample's value by its series: the name with its labels as the server wrote them
// (`slabcast_pairs_sent_total{quality="final"}`), or the name alone where it has none. What
// parsePrometheusText skips, this skips too.
std::map<std::string, double> parsePrometheusSeries(std::string_view text);

// The text of GET http://host:port/metrics (connection::fetchHttp: libwebsockets' HTTP client in a
// context of its own, a few milliseconds). Fails on a connection error, a status other than 200 or
// after timeoutS.
proto::Result<std::string> fetchMetricsText(const std::string& host, int port, double timeoutS = 5);

// fetchMetricsText read with parsePrometheusText (called outside the run).
proto::Result<std::map<std::string, double>> scrapeMetrics(const std::string& host, int port,
                                                           double timeoutS = 5);

// What a metric (summed over its labels) grew by between two scrapes; 0 when either lacks it.
double metricDelta(const std::map<std::string, double>& before, const std::map<std::string, double>& after,
                   const proto::MetricSpec& metric);

}  // namespace slabcast::load
