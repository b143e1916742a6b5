// slabcast-load's report on made-up client results (no server): bytes a pair, final and
// interactive apart, and the share of the server's link estimate the run used, per client and in
// total, in the JSON, the table and the CSV.
#include <gtest/gtest.h>

#include <string>

#include "LoadReport.hpp"

using slabcast::load::ClientResult;
using slabcast::load::LoadReport;

namespace {

ClientResult client(int index, uint64_t finals, uint64_t finalBytes, uint64_t interactives,
                    uint64_t interactiveBytes, double seconds, double linkBytesPerS) {
    ClientResult c;
    c.client = index;
    c.connected = true;
    c.pairsFinal = finals;
    c.pairsInteractive = interactives;
    c.pairs = finals + interactives;
    c.bytesFinal = finalBytes;
    c.bytesInteractive = interactiveBytes;
    c.bytes = finalBytes + interactiveBytes;
    c.seconds = seconds;
    c.linkReported = true;
    c.linkBytesPerS = linkBytesPerS;
    return c;
}

}  // namespace

TEST(LoadReport, BytesAPairAreMeansByKind) {
    LoadReport report;
    report.wallSeconds = 2;
    report.clients.push_back(client(0, 2, 300'000, 8, 200'000, 2, 0));
    const auto total = report.toJson().at("total");
    EXPECT_DOUBLE_EQ(total.at("bytes_per_pair").get<double>(), 50'000);
    EXPECT_DOUBLE_EQ(total.at("bytes_per_final_pair").get<double>(), 150'000);
    EXPECT_DOUBLE_EQ(total.at("bytes_per_interactive_pair").get<double>(), 25'000);
}

TEST(LoadReport, LinkShareIsTheReceivedRateOverTheEstimateOfTheMeasuredSessions) {
    LoadReport report;
    report.wallSeconds = 4;
    // 1 MB over 2 s on a 2 MB/s link: a quarter of it; 1.5 MB over 1 s on 2 MB/s: three quarters.
    report.clients.push_back(client(0, 1, 500'000, 4, 500'000, 2, 2e6));
    report.clients.push_back(client(1, 1, 500'000, 4, 1'000'000, 1, 2e6));
    // An unmeasured link (loopback) counts in bytes a pair but not in the share.
    report.clients.push_back(client(2, 1, 100'000, 0, 0, 1, 0));
    const auto j = report.toJson();
    EXPECT_DOUBLE_EQ(j.at("clients")[0].at("link").at("share_used").get<double>(), 0.25);
    EXPECT_DOUBLE_EQ(j.at("clients")[1].at("link").at("share_used").get<double>(), 0.75);
    EXPECT_TRUE(j.at("clients")[2].at("link").at("share_used").is_null());
    const auto& link = j.at("total").at("link");
    EXPECT_EQ(link.at("sessions_reported").get<int>(), 3);
    EXPECT_EQ(link.at("sessions_measured").get<int>(), 2);
    EXPECT_DOUBLE_EQ(link.at("rate_bytes_per_s").get<double>(), 4e6);
    EXPECT_DOUBLE_EQ(link.at("used_bytes_per_s").get<double>(), 2e6);
    EXPECT_DOUBLE_EQ(link.at("share_used").get<double>(), 0.5);
    const std::string table = report.table();
    EXPECT_NE(table.find("link%"), std::string::npos) << table;
    EXPECT_NE(table.find("50 % of the 4.00 MB/s the server measured for 2 session(s)"), std::string::npos)
        << table;
    const std::string csv = report.csv();
    EXPECT_NE(csv.find("link_share_used\n"), std::string::npos) << csv;
    EXPECT_NE(csv.find(",0.500000\n"), std::string::npos) << csv;
}

TEST(LoadReport, AServerWithoutALinkEstimateIsSaid) {
    LoadReport report;
    report.wallSeconds = 1;
    ClientResult c = client(0, 1, 1000, 0, 0, 1, 0);
    c.linkReported = false;
    report.clients.push_back(c);
    EXPECT_EQ(report.toJson().at("total").at("link").at("sessions_reported").get<int>(), 0);
    EXPECT_NE(report.table().find("the server reported no link estimate"), std::string::npos);
}
