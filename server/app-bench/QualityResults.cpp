#include "QualityResults.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>

#include "Gnuplot.hpp"
#include "VideoDrag.hpp"

namespace slabcast::bench {

using quality::ImageError;
using quality::reportedPsnr;

namespace {

nlohmann::json errorJson(const ImageError& e) {
    return {{"max_counts", e.maxCounts},
            {"mean_abs_counts", e.meanAbsCounts},
            {"rmse_counts", e.rmseCounts},
            {"psnr_db", reportedPsnr(e.psnrDb)},
            {"ssim", e.ssim},
            {"share_over_1_count", e.shareOver1}};
}

// A log axis has no zero: an exact setting's error is drawn at 0.001 counts.
double plotted(double meanAbsCounts) {
    return std::max(meanAbsCounts, 1e-3);
}

std::string label(const SettingResult& r) {
    return r.variant + " " + r.setting.name();
}

}  // namespace

void printQualityTable(const std::vector<SettingResult>& results) {
    std::printf(
        "| %-16s | %-16s | %8s | %8s | %7s | %7s | %5s | %6s | %6s | %6s | %6s | %7s | %10s | %9s | %6s | "
        "%6s | %5s |\n",
        "variant", "setting", "N=9 p/s", "N=45 p/s", "speedup", "cpu ms", "max", "mean", "rmse", "psnr",
        "ssim", ">1 ct", "bytes/pair", "kbit/s@30", "enc ms", "dec ms", "front");
    std::printf(
        "|------------------|------------------|----------|----------|---------|---------|-------|--------|"
        "--------|--------|--------|---------|------------|-----------|--------|--------|-------|\n");
    for (const SettingResult& r : results) {
        std::printf(
            "| %-16s | %-16s | %8.1f | %8.1f | %6.2fx | %7.1f | %5.0f | %6.3f | %6.3f | %6.1f | %6.4f | "
            "%6.3f%% | %10.0f | %9.0f | %6.2f | %6.2f | %5s |\n",
            r.variant.c_str(), r.setting.name().c_str(), r.pairsPerS9, r.pairsPerS45, r.speedup, r.cpuMs45,
            r.error.maxCounts, r.error.meanAbsCounts, r.error.rmseCounts, reportedPsnr(r.error.psnrDb),
            r.error.ssim, 100 * r.error.shareOver1, r.bytesPerPair, kbpsAt30(r.bytesPerPair), r.encodeMs,
            r.decodeMs, r.onFront ? "*" : "");
    }
}

nlohmann::json qualityJsonRows(const std::vector<SettingResult>& results, const DragSpec& drag) {
    nlohmann::json rows = nlohmann::json::array();
    for (const SettingResult& r : results) {
        nlohmann::json cells = nlohmann::json::array();
        for (const CellResult& c : r.cells) {
            cells.push_back({{"window", c.window},
                             {"planes", c.planes},
                             {"rotated", c.rotated},
                             {"error", errorJson(c.error)},
                             {"bytes_per_pair", c.bytesPerPair},
                             {"encode_ms_per_pair", c.encodeMs},
                             {"decode_ms_per_pair", c.decodeMs}});
        }
        nlohmann::json speeds = nlohmann::json::array();
        for (const SpeedResult& s : r.speeds) {
            speeds.push_back({{"planes", s.planes},
                              {"rotated", s.rotated},
                              {"pairs_per_s", s.pairsPerS()},
                              {"ms_per_pair", s.msPerPair},
                              {"cpu_ms_per_pair", s.cpuMsPerPair}});
        }
        nlohmann::json row = {{"variant", r.variant},
                              {"setting", r.setting.name()},
                              {"scale", r.setting.q.scale},
                              {"plane_step", r.setting.q.planeStep},
                              {"refine_counts", r.setting.q.refineCounts},
                              {"slice_knots", r.setting.q.slicePlanes},
                              {"window_cull", r.setting.q.windowCulled},
                              {"encoding", proto::encodingName(r.setting.encoding)},
                              {"jpeg_quality", r.setting.jpegQuality},
                              {"video_kbps", r.setting.videoKbps},
                              {"bits", r.setting.bits},
                              {"accurate", r.setting.accurate() && r.variant.find('/') == std::string::npos},
                              {"speedup", r.speedup},
                              {"pairs_per_s_n9", r.pairsPerS9},
                              {"pairs_per_s_n45", r.pairsPerS45},
                              {"cpu_ms_per_pair_n45", r.cpuMs45},
                              {"bytes_per_pair", r.bytesPerPair},
                              {"max_bytes_per_pair", r.maxBytes},
                              {"kbps_at_30", kbpsAt30(r.bytesPerPair)},
                              {"encode_ms_per_pair", r.encodeMs},
                              {"decode_ms_per_pair", r.decodeMs},
                              {"error", errorJson(r.error)},
                              {"on_front", r.onFront},
                              {"cells", cells},
                              {"speeds", speeds}};
        if (r.setting.video()) {
            row["drag"] = {{"frames", drag.frames},
                           {"step_deg", drag.stepDeg},
                           {"reference_every", drag.referenceEvery},
                           {"preset", VideoRow{}.preset}};
        }
        rows.push_back(std::move(row));
    }
    return rows;
}

void writeQualityCsv(const std::filesystem::path& path, const std::vector<SettingResult>& results) {
    std::ofstream csv(path);
    csv << "variant,setting,scale,plane_step,encoding,jpeg_quality,bits,window,planes,rotated,max_counts,"
           "mean_abs_counts,rmse_counts,psnr_db,ssim,share_over_1_count,pairs_per_s,cpu_ms_per_pair,on_"
           "front,refine_counts,slice_knots,window_cull,video_kbps,bytes_per_pair,kbps_at_30,encode_ms_per_"
           "pair,decode_ms_per_pair\n";
    for (const SettingResult& r : results) {
        for (const CellResult& c : r.cells) {
            double pps = 0, cpuMs = 0;
            for (const SpeedResult& s : r.speeds) {
                if (s.planes == c.planes && s.rotated == c.rotated) {
                    pps = s.pairsPerS();
                    cpuMs = s.cpuMsPerPair;
                }
            }
            csv << r.variant << "," << r.setting.name() << "," << r.setting.q.scale << ","
                << r.setting.q.planeStep << "," << proto::encodingName(r.setting.encoding) << ","
                << r.setting.jpegQuality << "," << r.setting.bits << "," << c.window << "," << c.planes << ","
                << (c.rotated ? 1 : 0) << "," << c.error.maxCounts << "," << c.error.meanAbsCounts << ","
                << c.error.rmseCounts << "," << reportedPsnr(c.error.psnrDb) << "," << c.error.ssim << ","
                << c.error.shareOver1 << "," << pps << "," << cpuMs << "," << (r.onFront ? 1 : 0) << ","
                << r.setting.q.refineCounts << "," << (r.setting.q.slicePlanes ? 1 : 0) << ","
                << (r.setting.q.windowCulled ? 1 : 0) << "," << r.setting.videoKbps << "," << c.bytesPerPair
                << "," << kbpsAt30(c.bytesPerPair) << "," << c.encodeMs << "," << c.decodeMs << "\n";
        }
    }
}

proto::Result<void> plotQuality(const std::filesystem::path& dir, const std::vector<SettingResult>& results,
                                const std::string& mode, int size) {
    std::map<std::string, std::vector<const SettingResult*>> byBackend;
    for (const SettingResult& r : results) {
        byBackend[r.variant.substr(0, r.variant.find('/'))].push_back(&r);
    }
    const std::size_t views = results.empty() ? 0 : results.front().cells.size();
    std::string plots;
    int index = 0;
    for (const auto& [backend, rows] : byBackend) {
        const std::filesystem::path all = dir / ("quality-" + backend + ".dat");
        const std::filesystem::path front = dir / ("quality-" + backend + "-front.dat");
        std::ofstream a(all), f(front);
        for (const SettingResult* r : rows) {
            a << r->speedup << " " << plotted(r->error.meanAbsCounts) << " \"" << label(*r) << "\"\n";
            if (r->onFront) {
                f << r->speedup << " " << plotted(r->error.meanAbsCounts) << "\n";
            }
        }
        // The front is on three axes (speed, error, bytes a pair), so its points are circled rather
        // than joined: a line in the speed-error plane would zigzag through the bytes.
        ++index;
        plots += std::string(plots.empty() ? "" : ", ") + "'" + all.string() +
                 "' using 1:2 with points pt 7 ps 1.3 lc " + std::to_string(index) + " title '" + backend +
                 "', '" + all.string() + "' using 1:2:3 with labels font ',7' offset 0,0.8 notitle, '" +
                 front.string() + "' using 1:2 with points pt 6 ps 2.6 lw 2 lc " + std::to_string(index) +
                 " title '" + backend + " front (speed, error, bytes a pair)'";
    }
    const std::string script =
        "set title 'slabcast " + mode + ", " + std::to_string(size) + "x" + std::to_string(size) +
        " stereo: error against the float64 reference (all " + std::to_string(views) +
        " views) vs speed'\n"
        "set xlabel 'speedup over the accurate setting (geometric mean over N = 9, 45, straight, rotated; "
        "caches off)'\nset ylabel 'mean absolute error (8-bit counts)'\n"
        "set logscale xy\nset grid\nset key top left\n"
        // Issue 9's bar: 3x the accurate setting's speed at a mean error of at most 2 counts (and
        // 40 dB, which the table says).
        "set arrow from 3, graph 0 to 3, graph 1 nohead dt 2 lc rgb 'grey40'\n"
        "set arrow from graph 0, first 2 to graph 1, first 2 nohead dt 2 lc rgb 'grey40'\n"
        "set label 'bar: 3x, 2 counts' at 3.1, 2.3 font ',8' tc rgb 'grey40'\n"
        "plot " +
        plots + "\n";
    return plotWithGnuplot(dir / "quality.png", script);
}

proto::Result<void> plotQualityBitrate(const std::filesystem::path& dir,
                                       const std::vector<SettingResult>& results, const std::string& mode,
                                       int size) {
    struct Series {
        proto::Encoding encoding;
        const char* title;
        int pointType;
    };
    constexpr Series SERIES[] = {{proto::Encoding::Raw, "raw", 7},
                                 {proto::Encoding::Jpeg, "jpeg", 5},
                                 {proto::Encoding::H264, "h264 (superfast, a drag of each view)", 9}};
    std::string plots;
    int index = 0;
    for (const Series& s : SERIES) {
        const std::filesystem::path dat =
            dir / ("quality-bitrate-" + std::string(proto::encodingName(s.encoding)) + ".dat");
        std::ofstream out(dat);
        int n = 0;
        for (const SettingResult& r : results) {
            if (r.setting.encoding == s.encoding) {
                out << kbpsAt30(r.bytesPerPair) << " " << plotted(r.error.meanAbsCounts) << " \"" << label(r)
                    << "\"\n";
                ++n;
            }
        }
        ++index;
        if (n == 0) {
            continue;
        }
        plots += std::string(plots.empty() ? "" : ", ") + "'" + dat.string() + "' using 1:2 with points pt " +
                 std::to_string(s.pointType) + " ps 1.4 lc " + std::to_string(index) + " title '" + s.title +
                 "', '" + dat.string() + "' using 1:2:3 with labels font ',7' offset 0,0.8 tc lt " +
                 std::to_string(index) + " notitle";
    }
    const std::string script =
        "set title 'slabcast " + mode + ", " + std::to_string(size) + "x" + std::to_string(size) +
        " stereo: error against the float64 reference vs the rate a drag at 30 pairs/s needs'\n"
        "set xlabel 'kbit/s at 30 pairs/s (bytes a pair, both eyes, x 8 x 30)'\n"
        "set ylabel 'mean absolute error (8-bit counts; an exact row at 0.001)'\n"
        "set logscale xy\nset grid\nset key top right\n"
        "set arrow from 2000, graph 0 to 2000, graph 1 nohead dt 2 lc rgb 'grey40'\n"
        "set arrow from graph 0, first 2 to graph 1, first 2 nohead dt 2 lc rgb 'grey40'\n"
        "set label '2 Mbit/s, 2 counts' at 2100, 2.3 font ',8' tc rgb 'grey40'\n"
        "plot " +
        plots + "\n";
    return plotWithGnuplot(dir / "quality-bitrate.png", script);
}

}  // namespace slabcast::bench
