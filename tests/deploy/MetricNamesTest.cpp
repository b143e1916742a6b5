// The metric table (proto/metrics.json, as slabcast/proto/MetricNames.hpp) against what uses it: every metric
// the server writes on /metrics is in it, its names are unique, and every slabcast metric the HPA manifest
// names is in it (or is the prometheus-adapter metric derived from one of it), so a renamed counter cannot
// leave the autoscaler reading a series nobody exports.

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "session/ServerMetrics.hpp"
#include "slabcast/proto/MetricNames.hpp"

namespace slabcast {
namespace {

std::set<std::string> tableNames() {
    std::set<std::string> names;
    for (const proto::MetricSpec* m : proto::ALL_METRICS) {
        names.insert(std::string(m->name));
    }
    return names;
}

TEST(MetricNames, AreUniqueAndTyped) {
    EXPECT_EQ(tableNames().size(), proto::ALL_METRICS.size());
    for (const proto::MetricSpec* m : proto::ALL_METRICS) {
        EXPECT_TRUE(m->type == "counter" || m->type == "gauge" || m->type == "histogram") << m->name;
        EXPECT_FALSE(m->help.empty()) << m->name;
        EXPECT_EQ(m->help.find('\n'), std::string_view::npos) << m->name;
    }
    for (const proto::DerivedMetric* d : proto::DERIVED_METRICS) {
        EXPECT_TRUE(tableNames().contains(std::string(d->from->name))) << d->name;
        EXPECT_FALSE(tableNames().contains(std::string(d->name))) << d->name << " is the server's own";
    }
}

TEST(MetricNames, EveryMetricTheServerWritesIsInTheTable) {
    session::ServerMetrics metrics;
    metrics.setRenderer("cpu", "cpu (test)");
    metrics.setWorkerCount(2);
    metrics.setQualityLadder({{"s1p1", 0.1}, {"s2p1", 1.5}});
    metrics.setVolumeErrors("phantom", "raw", {0.1, 1.4}, {1, 0});
    std::istringstream text(metrics.prometheusText());
    const std::set<std::string> names = tableNames();
    int families = 0;
    for (std::string line; std::getline(text, line);) {
        if (line.rfind("# HELP ", 0) == 0) {
            const std::string name = line.substr(7, line.find(' ', 7) - 7);
            EXPECT_TRUE(names.contains(name)) << name << " is written but not in proto/metrics.json";
            ++families;
        }
    }
    EXPECT_GT(families, 30);
}

TEST(MetricNames, TheHpaManifestNamesOnlyMetricsOfTheTable) {
    std::ifstream in(std::string(SLABCAST_SOURCE_DIR) + "/deploy/k8s/base/hpa.yaml");
    ASSERT_TRUE(in) << "deploy/k8s/base/hpa.yaml";
    const std::string yaml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::set<std::string> known = tableNames();
    for (const proto::DerivedMetric* d : proto::DERIVED_METRICS) {
        known.insert(std::string(d->name));
    }
    const std::regex name(R"(\bslabcast_[a-z0-9_]+)");
    int seen = 0;
    for (auto it = std::sregex_iterator(yaml.begin(), yaml.end(), name); it != std::sregex_iterator(); ++it) {
        EXPECT_TRUE(known.contains(it->str())) << it->str() << " (hpa.yaml) is not in proto/metrics.json";
        ++seen;
    }
    EXPECT_GT(seen, 0);
    // The metric the HPA scales on is the derived one, computed from the table's busy seconds.
    EXPECT_NE(yaml.find("name: " + std::string(proto::RENDER_BUSY_RATIO.name)), std::string::npos);
    EXPECT_NE(yaml.find(std::string(proto::RENDER_BUSY_RATIO.from->name)), std::string::npos);
}

}  // namespace
}  // namespace slabcast
