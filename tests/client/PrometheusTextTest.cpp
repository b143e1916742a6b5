// slabcast-load's reading of /metrics: samples summed over labels, histograms by suffixed name,
// comments and malformed lines skipped; and each labelled series on its own.
#include <gtest/gtest.h>

#include "MetricsScrape.hpp"

using slabcast::load::parsePrometheusSeries;
using slabcast::load::parsePrometheusText;

TEST(PrometheusText, SumsLabelledSeriesAndSkipsWhatDoesNotParse) {
    const auto v = parsePrometheusText(
        "# HELP slabcast_pairs_sent_total Stereo pairs sent, by quality.\n"
        "# TYPE slabcast_pairs_sent_total counter\n"
        "slabcast_pairs_sent_total{quality=\"final\"} 12\n"
        "slabcast_pairs_sent_total{quality=\"interactive\"} 30\n"
        "process_cpu_seconds_total 1.25\n"
        "slabcast_render_seconds_bucket{le=\"0.001\"} 4\n"
        "slabcast_render_seconds_bucket{le=\"+Inf\"} 9\n"
        "slabcast_render_seconds_sum 0.5 1700000000000\n"
        "\n"
        "no_value\n"
        "broken{label=\"x\" 3\n"
        "{le=\"1\"} 7\n"
        "label_with_brace{path=\"}\\\"{\"} 2\n");
    EXPECT_DOUBLE_EQ(v.at("slabcast_pairs_sent_total"), 42);
    EXPECT_DOUBLE_EQ(v.at("process_cpu_seconds_total"), 1.25);
    EXPECT_DOUBLE_EQ(v.at("slabcast_render_seconds_bucket"), 13);
    EXPECT_DOUBLE_EQ(v.at("slabcast_render_seconds_sum"), 0.5);  // the timestamp is not the value
    EXPECT_EQ(v.count("no_value"), 0u);
    EXPECT_EQ(v.count("broken"), 0u);
    EXPECT_DOUBLE_EQ(v.at("label_with_brace"), 2);  // braces and an escaped quote inside the value
    EXPECT_EQ(v.size(), 5u);
}

TEST(PrometheusText, SeriesKeepTheirLabelsAsWritten) {
    const auto v = parsePrometheusSeries(
        "# TYPE slabcast_pairs_sent_total counter\n"
        "slabcast_pairs_sent_total{quality=\"final\"} 12\n"
        "slabcast_pairs_sent_total{quality=\"interactive\"} 30\n"
        "slabcast_error_counts{setting=\"s2p2\",volume=\"v\"} 0.25 1700000000000\n"
        "process_cpu_seconds_total 1.25\n"
        "broken{label=\"x\" 3\n"
        "label_with_brace{path=\"}\\\"{\"} 2\n");
    // No sum by name beside the series; what does not parse is skipped as by parsePrometheusText.
    const std::map<std::string, double> want = {
        {"slabcast_pairs_sent_total{quality=\"final\"}", 12},
        {"slabcast_pairs_sent_total{quality=\"interactive\"}", 30},
        {"slabcast_error_counts{setting=\"s2p2\",volume=\"v\"}", 0.25},
        {"process_cpu_seconds_total", 1.25},
        {"label_with_brace{path=\"}\\\"{\"}", 2}};
    EXPECT_EQ(v, want);
}
