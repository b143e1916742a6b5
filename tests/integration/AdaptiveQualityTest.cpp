// Interactive quality through the real server: hello lists the measured quality ladder; with a
// frame-time target the server picks ladder steps per session and each interactive pair's header
// names the step and its measured error; with a fixed scale and plane step the header names that
// step; every final pair is the accurate setting (step 0, error 0) at full size; stats and /metrics
// count interactive pairs by step. A final pair of the view the last interactive pair showed measures
// that step's error on the volume: later pairs of the step report the measured error, which the test
// measures itself from the two pairs it received.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <thread>

#include "AdaptiveQualitySupport.hpp"
#include "BenchRows.hpp"
#include "IntegrationSupport.hpp"
#include "ServerProcess.hpp"
#include "session/ErrorCalibration.hpp"
#include "session/VolumeCalibrations.hpp"
#include "slabcast/proto/MetricNames.hpp"

namespace slabcast::testing {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

const json WIDE_VIEW = {{"image", {{"width", 96}, {"height", 64}}}};

// Sends a settings message with these fields and reads its reply: false, with the failure recorded,
// when the next message is not a settings reply.
bool changeSettings(TestClient& client, json fields) {
    fields["type"] = "settings";
    client.sendJson(fields);
    const auto reply = client.nextJson();
    const bool ok = reply && reply->value("type", "") == "settings";
    EXPECT_TRUE(ok) << (reply ? reply->dump() : "no reply to " + fields.dump());
    return ok;
}

// The index of the step with this setting name in hello's ladder; -1 when it has none.
int stepNamed(const json& ladder, const std::string& setting) {
    for (std::size_t i = 0; i < ladder.size(); ++i) {
        if (ladder[i].at("setting") == setting) {
            return static_cast<int>(i);
        }
    }
    return -1;
}

// A quality-setting series of /metrics: the step's, on the small phantom, in one interactive
// encoding's calibration ("lossless", "jpeg50").
std::string stepSeries(const std::string& name, const std::string& setting,
                       const std::string& encoding = "lossless") {
    return name + "{setting=\"" + setting + "\",volume=\"" + SMALL_PHANTOM_ID + "\",encoding=\"" + encoding +
           "\"}";
}
const std::string ERROR_COUNTS(proto::metric::ERROR_COUNTS.name);
const std::string ERROR_MEASUREMENTS(proto::metric::ERROR_MEASUREMENTS.name);

// Scrapes /metrics until `ready` holds of it, bounded by the timeout. The server's measurements
// (idle calibration, a final pair's) end in no message a client sees, so this polls; the pause
// between scrapes only spares the server, the wait is for the condition.
std::optional<std::map<std::string, double>> awaitMetrics(
    int port, const std::function<bool(const std::map<std::string, double>&)>& ready,
    std::chrono::milliseconds timeout = 20s) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    do {
        auto series = metricSeries(port);
        if (ready(series)) {
            return series;
        }
        std::this_thread::sleep_for(20ms);
    } while (std::chrono::steady_clock::now() < deadline);
    return std::nullopt;
}

// The metrics once `encoding`'s calibration has measured this step at least once.
std::optional<std::map<std::string, double>> awaitMeasured(int port, const std::string& setting,
                                                           const std::string& encoding = "lossless") {
    return awaitMetrics(port, [&](const std::map<std::string, double>& series) {
        return seriesValue(series, stepSeries(ERROR_MEASUREMENTS, setting, encoding)).value_or(0) > 0;
    });
}

// Sends the views in turn as seqs firstSeq, firstSeq + 1, ..., each once the first pair of the one
// before has come, then reads to the final pair of the last; every pair read goes to `read`. Each
// view is rendered, and each command goes out a render after the one before, well inside the
// servers' --idle-final-ms, so the pairs between are interactive: a pair, not the clock, paces the
// drag. False, with the failure recorded, when a pair did not come within its timeout.
bool dragThrough(TestClient& client, uint32_t firstSeq, const std::vector<json>& views,
                 const std::function<void(DecodedPair&)>& read) {
    const uint32_t lastSeq = firstSeq + static_cast<uint32_t>(views.size()) - 1;
    bool lastFinal = false;
    const auto readUntil = [&](uint32_t seq) {
        return readPairs(client, [&](DecodedPair& pair) {
            const bool ofSeq = pair.header.seq == seq;
            lastFinal = lastFinal || (pair.header.isFinal() && pair.header.seq == lastSeq);
            read(pair);
            return ofSeq && (seq != lastSeq || lastFinal);
        });
    };
    for (std::size_t i = 0; i + 1 < views.size(); ++i) {
        const uint32_t seq = firstSeq + static_cast<uint32_t>(i);
        client.sendJson({{"type", "view"}, {"seq", seq}, {"view", views[i]}});
        if (!readUntil(seq)) {
            return false;
        }
    }
    client.sendJson({{"type", "view"}, {"seq", lastSeq}, {"view", views.back()}});
    return readUntil(lastSeq);
}

// Slab positions -10 + i mm for i < views.
std::vector<json> slabViews(int views) {
    std::vector<json> out;
    for (int i = 0; i < views; ++i) {
        out.push_back({{"slab", {{"center_mm", -10.0 + i}}}});
    }
    return out;
}

struct Seen {
    int interactive = 0;
    std::map<int, int> bySetting;  // header setting -> interactive pairs
    std::optional<proto::FrameHeader> last;
    bool finalAfterLast = false;
    int measuredReports = 0;  // interactive pairs whose reported error was a measured one
    double maxReportedCounts = 0;
};

// What the server should report for each step: the ladder's error until a final pair has measured
// it, then the measurement, tracked here from the pairs this client received with the server's own
// model (ErrorCalibration: unmeasured steps scaled per knob by the measured ones), kept as the server
// keeps it: one calibration per JPEG quality (CalibrationKey), since a link fit may lower a pair's.
// The server here runs the cpu backend's built-in ladder, which hello lists, and no idle calibration
// (whose measurements no client sees; IdleCalibrationMeasuresAKindOfStepNoPairShowed covers it).
// Its --idle-final-ms (MODELLED_IDLE_FINAL_MS) is far longer than a drag's round trip even under
// the sanitizers: a final rendered mid-drag would be replaced in the outbox by the next interactive
// pair unseen, and the server's measurement of it would be one this client never made.
constexpr const char* MODELLED_IDLE_FINAL_MS = "1500";
struct ExpectedErrors {
    std::map<int, session::ErrorCalibration> byLoss;  // CalibrationKey::loss: 0, or the JPEG quality
    std::optional<DecodedPair> lastInteractive;
    bool lossy = false;  // the interactive encoding loses something: step 0 is measured too

    static int lossOf(const proto::FrameHeader& h) {
        return session::CalibrationKey::of(0, h.encoding, h.quality).loss;
    }
    session::ErrorCalibration& of(const proto::FrameHeader& h) { return byLoss[lossOf(h)]; }
    double reported(const proto::FrameHeader& h) const {
        const auto it = byLoss.find(lossOf(h));
        const session::ErrorCalibration none;
        return (it == byLoss.end() ? none : it->second)
            .errors(session::QualityLadder::builtIn("cpu"), lossy)
            .at(h.setting);
    }
    // Measured at some quality (the session's own, unless a link fit lowered it).
    std::optional<double> measured(int step) const {
        for (const auto& [loss, calibration] : byLoss) {
            if (auto m = calibration.measured(step)) {
                return m;
            }
        }
        return std::nullopt;
    }
    int samples(int step) const {
        int n = 0;
        for (const auto& [loss, calibration] : byLoss) {
            n += calibration.samples(step);
        }
        return n;
    }
    // Each step's error as the server's metrics show it for a lossless interactive encoding.
    double reportedLossless(int step) const {
        const auto it = byLoss.find(0);
        const session::ErrorCalibration none;
        return (it == byLoss.end() ? none : it->second)
            .errors(session::QualityLadder::builtIn("cpu"), lossy)
            .at(static_cast<std::size_t>(step));
    }
};

// Drags the slab through `views` positions (seqs firstSeq + 1 ..) and checks every pair: a final
// is the accurate setting at full size, and measures the step of the interactive pair of its view;
// an interactive pair is its ladder step's size and reports the step's expected error.
Seen drag(TestClient& client, uint32_t firstSeq, int views, const json& ladder, ExpectedErrors& expected) {
    Seen seen;
    const uint32_t lastSeq = firstSeq + static_cast<uint32_t>(views);
    dragThrough(client, firstSeq + 1, slabViews(views), [&](DecodedPair& pair) {
        const proto::FrameHeader& h = pair.header;
        if (h.isFinal()) {
            EXPECT_EQ(h.setting, 0) << "a final pair is the accurate setting";
            EXPECT_EQ(h.errorCentiCounts, 0);
            EXPECT_EQ(h.width, 96u);
            // The final of the view the last interactive pair showed measures that pair's step.
            auto& last = expected.lastInteractive;
            if (last && last->header.seq == h.seq) {
                const bool mono = (h.flags & proto::FRAME_MONO) != 0;
                auto e = session::shownPairError(last->images, pair.images, mono);
                EXPECT_TRUE(e.hasValue());
                if (e) {
                    expected.of(last->header).observe(last->header.setting, *e);
                }
            }
            last.reset();
            seen.finalAfterLast = h.seq == lastSeq;
            return;
        }
        seen.interactive++;
        seen.bySetting[h.setting]++;
        seen.last = h;
        if (h.setting == proto::FRAME_SETTING_UNMEASURED) {
            return;
        }
        EXPECT_LT(h.setting, ladder.size());
        const json& step = ladder.at(h.setting);
        // Refined steps are full size; their scale is the grid's.
        const unsigned scale = step.at("refine_counts") > 0 ? 1u : step.at("scale").get<unsigned>();
        EXPECT_EQ(h.width, 96u / scale);
        seen.maxReportedCounts = std::max(seen.maxReportedCounts, h.errorCentiCounts / 100.0);
        const auto measured = expected.of(h).measured(h.setting);
        seen.measuredReports += measured ? 1 : 0;
        const double want = expected.reported(h);
        const bool jpegUnmeasured =
            h.encoding == proto::Encoding::Jpeg && !expected.of(h).measured(h.setting);
        if (jpegUnmeasured) {
            // The server also knows the JPEG's own loss, measured as it encoded the first pairs of
            // each size (ErrorCalibration::observeCodecLoss), which this client cannot see: a step no
            // final has measured reports at least the model's error, and at most a JPEG's loss more.
            EXPECT_GE(h.errorCentiCounts, std::round(100 * want) - 1.0) << "seq " << h.seq;
            EXPECT_LE(h.errorCentiCounts, std::round(100 * want) + 1000.0) << "seq " << h.seq;
        } else {
            EXPECT_NEAR(h.errorCentiCounts, std::round(100 * want), 1.0)
                << "seq " << h.seq << " step " << int(h.setting) << " quality " << int(h.quality)
                << (measured ? ", measured" : ", the ladder's, scaled");
        }
        if (h.setting > 0 || expected.lossy) {
            expected.lastInteractive = std::move(pair);
        }
    });
    return seen;
}

// A fixed-setting drag of `views` slab positions (seqs firstSeq ..), ending at `lastCentreMm`: the
// interactive pairs' settings and reported errors (centicounts), and the last view's interactive and
// final pairs.
struct FixedDrag {
    std::vector<int> settings, reportedCentiCounts;  // per interactive pair, as they came
    std::optional<DecodedPair> lastInteractive, final;
};
FixedDrag dragTo(TestClient& client, uint32_t firstSeq, int views, double lastCentreMm) {
    FixedDrag out;
    std::vector<json> centres;
    for (int i = 0; i < views; ++i) {
        const double centre = i == views - 1 ? lastCentreMm : lastCentreMm - views + i;
        centres.push_back({{"slab", {{"center_mm", centre}}}});
    }
    const uint32_t lastSeq = firstSeq + static_cast<uint32_t>(views) - 1;
    dragThrough(client, firstSeq, centres, [&](DecodedPair& pair) {
        if (pair.header.isFinal()) {
            if (pair.header.seq == lastSeq) {
                out.final = std::move(pair);
            }
            return;
        }
        out.settings.push_back(pair.header.setting);
        out.reportedCentiCounts.push_back(pair.header.errorCentiCounts);
        if (pair.header.seq == lastSeq) {
            out.lastInteractive = std::move(pair);
        }
    });
    return out;
}

// The server the modelling tests drag against: the cpu backend's built-in ladder (which
// ExpectedErrors models), finals only after MODELLED_IDLE_FINAL_MS and no idle calibration; and a
// greeted client of it.
struct ModelledServer {
    ServerProcess server{cpuServer({"--idle-final-ms", MODELLED_IDLE_FINAL_MS, "--no-idle-calibration"})};
    Greeted greeted = server.port() > 0 ? connectAndGreet(server.port()) : Greeted{};

    // Whether it started, greeted and listed the modelled ladder (a test failure says what did not).
    bool ready() const {
        if (server.port() <= 0 || !greeted.client) {
            ADD_FAILURE() << "no server or no greeted client";
            return false;
        }
        const bool modelled =
            greeted.hello.at("quality_ladder") == session::QualityLadder::builtIn("cpu").toJson();
        EXPECT_TRUE(modelled) << "ExpectedErrors models the cpu backend's built-in ladder";
        return modelled;
    }
};

TEST(AdaptiveQuality, LadderStepsForInteractivePairsAndTheAccurateSettingForFinals) {
    ModelledServer m;
    ASSERT_TRUE(m.ready());
    auto& [client, hello] = m.greeted;
    const json ladder = hello.at("quality_ladder");
    ASSERT_GE(ladder.size(), 3u);
    EXPECT_EQ(ladder[0].at("setting"), "s1p1");
    EXPECT_EQ(ladder[0].at("relative_cost"), 1.0);
    EXPECT_TRUE(hello.at("renderer_options").contains("filter"));
    EXPECT_TRUE(hello.at("defaults").contains("interactive_target_ms"));

    // A 1 ms target: the steps whose time, predicted from the open's final pair (an accurate cast)
    // and the renders since, meets it. Every pair names its ladder step and reports its error.
    client->sendJson({{"type", "settings"},
                      {"encoding", "raw"},
                      {"interactive_encoding", "raw"},
                      {"interactive_target_ms", 1}});
    auto settings = client->nextJson();
    ASSERT_TRUE(settings);
    EXPECT_EQ(settings->at("interactive_target_ms"), 1);
    EXPECT_TRUE(settings->at("max_error_counts").is_null());
    client->sendJson({{"type", "open"}, {"volume", SMALL_PHANTOM_ID}, {"view", WIDE_VIEW}});
    ASSERT_TRUE(waitFinal(*client, 0));
    ExpectedErrors expected;
    Seen targeted = drag(*client, 0, 25, ladder, expected);
    EXPECT_TRUE(targeted.finalAfterLast);
    ASSERT_GT(targeted.interactive, 0);
    EXPECT_EQ(targeted.bySetting.count(proto::FRAME_SETTING_UNMEASURED), 0u);
    const int cheapest = static_cast<int>(ladder.size()) - 1;
    // A budget no step exceeds: the cheapest step for every interactive pair. The drag's final shows
    // the view of its last interactive pair: the step is measured now, and the next drag's pairs of
    // it report the measurement.
    ASSERT_TRUE(changeSettings(*client, {{"interactive_target_ms", nullptr}, {"max_error_counts", 255}}));
    Seen calibrating = drag(*client, 50, 10, ladder, expected);
    EXPECT_EQ(calibrating.bySetting.size(), 1u);
    EXPECT_GT(calibrating.bySetting[cheapest], 0) << "the cheapest step was not the one used";
    ASSERT_TRUE(expected.measured(cheapest)) << "no final pair measured the cheapest step";
    Seen again = drag(*client, 70, 10, ladder, expected);
    EXPECT_EQ(again.measuredReports, again.interactive);

    // An error budget alone: the cheapest step within it (step 1, window culling, is exact: the
    // budget is the next step's error).
    const double budget = ladder[2].at("mean_error_counts").get<double>();
    ASSERT_GT(budget, 0.0);
    ASSERT_TRUE(changeSettings(*client, {{"interactive_target_ms", nullptr}, {"max_error_counts", budget}}));
    Seen budgeted = drag(*client, 100, 20, ladder, expected);
    ASSERT_GT(budgeted.interactive, 0);
    // Each pair's step was within the budget by its error as known when it was picked (measured on
    // this volume where it had been), which its header reports.
    EXPECT_LE(budgeted.maxReportedCounts, budget + 0.01);

    // No target: the fixed scale and plane step, named by their ladder step when it has one.
    ASSERT_TRUE(changeSettings(
        *client, {{"max_error_counts", nullptr}, {"interactive_scale", 2}, {"interactive_plane_step", 2}}));
    // 23 views: it ends on a view no earlier drag ended on, so its final is rendered (not the
    // encoded-pair cache's) and measures s2p2 in the server as here.
    Seen fixed = drag(*client, 200, 23, ladder, expected);
    ASSERT_GT(fixed.interactive, 0);
    const int s2p2 = stepNamed(ladder, "s2p2");
    ASSERT_GE(s2p2, 0);
    EXPECT_EQ(fixed.bySetting.size(), 1u);
    EXPECT_GT(fixed.bySetting[s2p2], 0);

    client->sendJson({{"type", "stats"}});
    const auto stats = nextOfType(*client, "stats");
    ASSERT_TRUE(stats);
    EXPECT_GT(
        stats->at("interactive_by_setting").at(ladder[cheapest].at("setting").get<std::string>()).get<int>(),
        0);
    EXPECT_EQ(stats->at("last_setting"), 0);  // the last pair was a final
    const auto metrics = metricSeries(m.server.port());
    EXPECT_EQ(metrics.count("slabcast_interactive_pairs_total{setting=\"s2p2\"}"), 1u);
    EXPECT_EQ(seriesValue(metrics, "slabcast_quality_setting_ladder_error_counts{setting=\"s1p1\"}"), 0.0);
    // Each step's error as reported on this volume: the measured cheapest step, the others scaled.
    for (int i = 0; i < static_cast<int>(ladder.size()); ++i) {
        const std::string setting = ladder[i].at("setting");
        const auto shown = seriesValue(metrics, stepSeries(ERROR_COUNTS, setting));
        ASSERT_TRUE(shown) << stepSeries(ERROR_COUNTS, setting);
        EXPECT_NEAR(*shown, expected.reportedLossless(i), 1e-3 * std::max(1.0, expected.reportedLossless(i)))
            << setting;
        const auto count = seriesValue(metrics, stepSeries(ERROR_MEASUREMENTS, setting));
        ASSERT_TRUE(count) << stepSeries(ERROR_MEASUREMENTS, setting);
        // A final the server answers from its encoded-pair cache (a drag that ends on a view an
        // earlier one ended on) measures nothing there, though this client measures it: the counts
        // agree on whether the step was measured, and the server's is no larger.
        EXPECT_EQ(*count > 0, expected.samples(i) > 0) << setting;
        EXPECT_LE(*count, expected.samples(i)) << setting;
    }
}

// JPEG interactive pairs of an exact step are off by the encoding's loss: the final of the view the
// last one showed measures it, and later pairs of the step report it (not 0). With a target every
// render meets, the exact step is the cheapest of the exact ones, s1p1w; with the fixed accurate
// setting it is step 0.
TEST(AdaptiveQuality, TheExactStepsInALossyInteractiveEncodingReportTheirMeasuredLoss) {
    ModelledServer m;
    ASSERT_TRUE(m.ready());
    auto& [client, hello] = m.greeted;
    const json ladder = hello.at("quality_ladder");
    ASSERT_EQ(ladder[1].at("setting"), "s1p1w");
    // A target every render meets: s1p1w once the first render has been timed.
    ASSERT_TRUE(changeSettings(
        *client, {{"encoding", "raw"}, {"interactive_encoding", "jpeg"}, {"interactive_target_ms", 10000}}));
    client->sendJson({{"type", "open"}, {"volume", SMALL_PHANTOM_ID}, {"view", WIDE_VIEW}});
    ASSERT_TRUE(waitFinal(*client, 0));
    ExpectedErrors expected;
    expected.lossy = true;
    Seen first = drag(*client, 0, 10, ladder, expected);
    EXPECT_TRUE(first.finalAfterLast);
    EXPECT_GT(first.bySetting[1], 0) << "s1p1w was never used";
    EXPECT_EQ(first.bySetting[0], 0) << "s1p1 is as exact as s1p1w and dearer";
    ASSERT_TRUE(expected.measured(1)) << "no final measured s1p1w's JPEG pair";
    EXPECT_GT(*expected.measured(1), 0.0);
    Seen again = drag(*client, 30, 10, ladder, expected);
    EXPECT_GT(again.bySetting[1], 0) << [&] {
        std::string steps;
        for (const auto& [step, count] : again.bySetting) {
            steps += " " + std::to_string(step) + ":" + std::to_string(count);
        }
        return steps;
    }();
    EXPECT_GT(again.maxReportedCounts, 0.0) << "s1p1w in JPEG reported as exact";
    // The fixed accurate setting: step 0, measured and reported alike.
    ASSERT_TRUE(changeSettings(
        *client,
        {{"interactive_target_ms", nullptr}, {"interactive_scale", 1}, {"interactive_plane_step", 1}}));
    // 13 and 16 views: each ends on a view no earlier drag ended on, so its final is rendered, not
    // the encoded-pair cache's, and measures step 0 in the server as here.
    Seen fixed = drag(*client, 60, 13, ladder, expected);
    EXPECT_GT(fixed.bySetting[0], 0) << "the accurate step was never used";
    ASSERT_TRUE(expected.measured(0)) << "no final measured the accurate step's JPEG pair";
    EXPECT_GT(*expected.measured(0), 0.0);
    Seen fixedAgain = drag(*client, 90, 16, ladder, expected);
    EXPECT_GT(fixedAgain.maxReportedCounts, 0.0) << "step 0 in JPEG reported as exact";
}

// Idle calibration: after the open's final pair the idle worker measures the ladder's most accurate
// step that can be off (s2r4, step 2 of the cpu ladder: step 1, window culling alone, is exact and
// never measured) though no session was shown one. The first s2r4 pairs a session then gets report
// that measurement, and it is within 20 % of the client's own measurement of its last s2r4 pair
// against the final of the same view (the bar; here the drag ends on the view the
// calibration measured, so they agree closely).
TEST(AdaptiveQuality, IdleCalibrationMeasuresAKindOfStepNoPairShowed) {
    ServerProcess server(cpuServer({"--idle-final-ms", "300"}));
    ASSERT_GT(server.port(), 0);
    auto [client, hello] = connectAndGreet(server.port());
    ASSERT_TRUE(client);
    const json ladder = hello.at("quality_ladder");
    ASSERT_GE(ladder.size(), 3u);
    ASSERT_EQ(ladder[1].at("setting"), "s1p1w");
    ASSERT_EQ(ladder[2].at("setting"), "s2r4");
    client->sendJson({{"type", "settings"}, {"encoding", "raw"}, {"interactive_encoding", "raw"}});
    client->sendJson({{"type", "open"}, {"volume", SMALL_PHANTOM_ID}, {"view", WIDE_VIEW}});
    ASSERT_TRUE(waitFinal(*client, 0));
    const auto metrics = awaitMeasured(server.port(), "s2r4");
    ASSERT_TRUE(metrics) << "no idle calibration of s2r4 after the open's final";
    EXPECT_GT(seriesValue(*metrics, "slabcast_idle_calibrations_total").value_or(0), 0.0);
    const auto calibrated = seriesValue(*metrics, stepSeries(ERROR_COUNTS, "s2r4"));
    ASSERT_TRUE(calibrated);
    EXPECT_GT(*calibrated, 0.0);

    // Fixed s2r4 interactive pairs; a drag that ends on the opened view.
    client->sendJson({{"type", "settings"}, {"interactive_scale", 2}, {"interactive_refine_counts", 4}});
    const FixedDrag drag = dragTo(*client, 1, 6, 0.0);
    ASSERT_TRUE(drag.final) << "no final pair for the drag's last view";
    ASSERT_FALSE(drag.settings.empty());
    for (std::size_t i = 0; i < drag.settings.size(); ++i) {
        EXPECT_EQ(drag.settings[i], 2) << "a fixed s2r4 pair is step 2";
        // Every s2r4 pair reports the idle measurement: none was shown before this drag's final.
        EXPECT_NEAR(drag.reportedCentiCounts[i], std::round(100 * *calibrated), 1.0);
    }
    ASSERT_TRUE(drag.lastInteractive) << "the last view had no interactive pair";
    const bool mono = (drag.final->header.flags & proto::FRAME_MONO) != 0;
    auto independent = session::shownPairError(drag.lastInteractive->images, drag.final->images, mono);
    ASSERT_TRUE(independent);
    EXPECT_NEAR(drag.lastInteractive->header.errorCentiCounts / 100.0, independent->meanAbsCounts,
                0.2 * independent->meanAbsCounts + 0.01)
        << "the reported error against an independent measurement";
}

// A JPEG'd pair's error holds the encoding's loss, so a measurement in JPEG says what a JPEG session
// is shown, not a raw one. The calibration is per volume and interactive encoding: a raw session's
// s4r4 pairs report the ladder's error (nothing lossless measured yet), not a JPEG session's
// measurement of s4r4 on the same volume, and its own final then measures its own (/metrics: one
// series per encoding).
TEST(AdaptiveQuality, ARawSessionDoesNotReportWhatAJpegSessionMeasured) {
    ServerProcess server(cpuServer({"--no-idle-calibration"}));
    ASSERT_GT(server.port(), 0);
    // The s4r4 error measured in `encoding`'s calibration, once its first measurement is in.
    const auto measuredIn = [&](const std::string& encoding) -> std::optional<double> {
        const auto metrics = awaitMeasured(server.port(), "s4r4", encoding);
        return metrics ? seriesValue(*metrics, stepSeries(ERROR_COUNTS, "s4r4", encoding)) : std::nullopt;
    };
    const json fixedS4r4 = {{"type", "settings"},
                            {"encoding", "raw"},
                            {"interactive_scale", 4},
                            {"interactive_refine_counts", 4},
                            {"interactive_window_cull", false}};
    // A session with these interactive encoding settings opens the volume and drags to lastCentreMm.
    json ladder;
    auto openAndDrag = [&](const json& encoding, double lastCentreMm) {
        auto greeted = connectAndGreet(server.port());
        if (!greeted.client) {
            return FixedDrag{};
        }
        ladder = greeted.hello.at("quality_ladder");
        json settings = fixedS4r4;
        settings.update(encoding);
        greeted.client->sendJson(settings);
        greeted.client->sendJson({{"type", "open"}, {"volume", SMALL_PHANTOM_ID}, {"view", WIDE_VIEW}});
        EXPECT_TRUE(waitFinal(*greeted.client, 0));
        return dragTo(*greeted.client, 1, 6, lastCentreMm);
    };

    // A JPEG (quality 50) session measures s4r4 with its drag's final.
    const FixedDrag jpegDrag = openAndDrag({{"interactive_encoding", "jpeg"}, {"jpeg_quality", 50}}, 1.5);
    ASSERT_TRUE(jpegDrag.final && jpegDrag.lastInteractive) << "the JPEG drag's last view had no pairs";
    const int s4r4 = stepNamed(ladder, "s4r4");
    ASSERT_GE(s4r4, 0);
    const double ladderError = ladder[static_cast<std::size_t>(s4r4)].at("mean_error_counts").get<double>();
    const std::optional<double> jpegMeasured = measuredIn("jpeg50");
    ASSERT_TRUE(jpegMeasured) << "the JPEG drag's final measured no s4r4";
    ASSERT_GT(*jpegMeasured, 2 * ladderError + 0.2) << "JPEG at quality 50 loses more than s4r4 does";

    // A raw session on the same volume: its s4r4 pairs report the ladder's error.
    const FixedDrag rawDrag = openAndDrag({{"interactive_encoding", "raw"}}, 2.5);
    ASSERT_TRUE(rawDrag.final && rawDrag.lastInteractive) << "the raw drag's last view had no pairs";
    ASSERT_FALSE(rawDrag.reportedCentiCounts.empty());
    for (const int centi : rawDrag.reportedCentiCounts) {
        EXPECT_EQ(centi, static_cast<int>(std::round(100 * ladderError)))
            << "a raw s4r4 pair reported " << centi / 100.0 << " counts; the JPEG session measured "
            << *jpegMeasured;
    }
    // Its final measured its own s4r4, which the JPEG series does not take.
    const std::optional<double> rawMeasured = measuredIn("lossless");
    ASSERT_TRUE(rawMeasured) << "the raw drag's final measured no s4r4";
    const bool mono = (rawDrag.final->header.flags & proto::FRAME_MONO) != 0;
    const auto independent =
        session::shownPairError(rawDrag.lastInteractive->images, rawDrag.final->images, mono);
    ASSERT_TRUE(independent);
    EXPECT_NEAR(*rawMeasured, independent->meanAbsCounts, 1e-3 + 1e-3 * independent->meanAbsCounts);
    EXPECT_LT(*rawMeasured, *jpegMeasured);
    EXPECT_EQ(seriesValue(metricSeries(server.port()), stepSeries(ERROR_COUNTS, "s4r4", "jpeg50")),
              jpegMeasured);
}

// Each step of hello's ladder has its ladder-error series in /metrics.
void expectLadderInMetrics(int port, const json& ladder) {
    const auto metrics = metricSeries(port);
    for (const auto& step : ladder) {
        const std::string setting = step.at("setting");
        EXPECT_EQ(metrics.count(std::string(proto::metric::LADDER_ERROR_COUNTS.name) + "{setting=\"" +
                                setting + "\"}"),
                  1u)
            << setting;
    }
}

// hello's ladder is the serving backend's: gl (llvmpipe here) renders the cpu backend's refined,
// slice-knot and window-culled settings accurately, at the accurate cost, so its ladder has none;
// with --backend auto the ladder follows the backend the probe chose.
TEST(AdaptiveQuality, TheLadderIsTheServingBackends) {
    for (const std::string backend : {"gl", "auto"}) {
        ServerProcess server({"--volume", SMALL_PHANTOM, "--backend", backend, "--no-idle-calibration"});
        ASSERT_GT(server.port(), 0) << backend;
        auto [client, hello] = connectAndGreet(server.port());
        ASSERT_TRUE(client);
        const std::string serving = hello.at("backend").get<std::string>();
        const std::string chosen = serving.rfind("cpu", 0) == 0 ? "cpu" : "gl";
        if (backend == "gl") {
            EXPECT_EQ(chosen, "gl") << serving;
        }
        EXPECT_EQ(hello.at("quality_ladder"), session::QualityLadder::builtIn(chosen).toJson())
            << backend << " chose " << serving;
        expectLadderInMetrics(server.port(), hello.at("quality_ladder"));
    }
}

// A --quality-ladder file holds every backend's rows: the server serves the rows of the backend
// that serves, for auto the one the probe chose.
TEST(AdaptiveQuality, ALadderFileGivesTheServingBackendItsOwnRows) {
    const std::filesystem::path file = std::filesystem::temp_directory_path() /
                                       ("slabcast-two-ladders-" + std::to_string(::getpid()) + ".json");
    const auto row = [](const char* variant, int scale, int planeStep, double speedup, double mean) {
        return benchRow(variant, scale, planeStep, speedup, mean, 10 * mean);
    };
    std::ofstream(file) << json{{"settings",
                                 {row("cpu", 1, 1, 1, 0), row("cpu", 1, 3, 2.5, 2.0), row("gl", 1, 1, 1, 0),
                                  row("gl", 2, 3, 6, 3.0)}}}
                               .dump();
    for (const std::string backend : {"gl", "auto"}) {
        ServerProcess server({"--volume", SMALL_PHANTOM, "--backend", backend, "--no-idle-calibration",
                              "--quality-ladder", file.string()});
        ASSERT_GT(server.port(), 0) << backend;
        auto [client, hello] = connectAndGreet(server.port());
        ASSERT_TRUE(client);
        const bool cpu = hello.at("backend").get<std::string>().rfind("cpu", 0) == 0;
        const json& ladder = hello.at("quality_ladder");
        ASSERT_EQ(ladder.size(), 2u) << ladder.dump();
        EXPECT_EQ(ladder[1].at("setting"), cpu ? "s1p3" : "s2p3") << backend << ": " << ladder.dump();
    }
    std::filesystem::remove(file);
}

// Window drags re-window cached projections, which say nothing about a cast's cost, so a session
// whose every render was one measured nothing and kept its first, cheapest step for the whole drag
// (verify-drag.sh's second drag on CT5N: 483 pairs at s4p4). A session now starts from the accurate
// cost its volume's other sessions measured, and from its own final pairs.
TEST(AdaptiveQuality, ASessionThatOnlyReWindowsStartsFromWhatOthersMeasured) {
    ServerProcess server(cpuServer({"--idle-final-ms", "400", "--no-idle-calibration"}));
    ASSERT_GT(server.port(), 0);
    // Twelve window levels (seqs firstSeq + 1 ..): the interactive pairs by step.
    auto windowDrag = [&](TestClient& client, uint32_t firstSeq) {
        std::vector<json> views;
        for (int i = 1; i <= 12; ++i) {
            views.push_back({{"window", {{"level", -600 + 10 * i}, {"width", 1500}}}});
        }
        std::map<int, int> bySetting;
        dragThrough(client, firstSeq + 1, views, [&](DecodedPair& pair) {
            if (!pair.header.isFinal()) {
                bySetting[pair.header.setting]++;
            }
        });
        return bySetting;
    };
    auto session = [&] {
        auto greeted = connectAndGreet(server.port());
        if (!greeted.client) {
            return std::move(greeted.client);
        }
        changeSettings(*greeted.client,
                       {{"encoding", "raw"}, {"interactive_encoding", "raw"}, {"interactive_target_ms", 33}});
        greeted.client->sendJson({{"type", "open"}, {"volume", SMALL_PHANTOM_ID}, {"view", WIDE_VIEW}});
        EXPECT_TRUE(waitFinal(*greeted.client, 0));
        return std::move(greeted.client);
    };
    // The first session's open renders its final pair: the accurate cast's cost is known.
    auto first = session();
    ASSERT_TRUE(first);
    const auto firstSteps = windowDrag(*first, 0);
    ASSERT_FALSE(firstSteps.empty());
    // The second opens the same view (its final comes from the encoded-pair cache) and drags the
    // window over the cached projection: no render of its own measures anything.
    auto second = session();
    ASSERT_TRUE(second);
    const auto secondSteps = windowDrag(*second, 100);
    ASSERT_FALSE(secondSteps.empty());
    const int cheapest = static_cast<int>(session::QualityLadder::builtIn("cpu").steps().size()) - 1;
    for (const auto& [step, count] : secondSteps) {
        EXPECT_LE(step, 1) << count << " pairs at step " << step
                           << ": the accurate cast of this small view meets 33 ms, and s1p1w is exact";
    }
    EXPECT_EQ(secondSteps.count(cheapest), 0u);
}

}  // namespace
}  // namespace slabcast::testing
