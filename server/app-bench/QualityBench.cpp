// slabcast-bench quality: every quality knob's error against the float64 reference and its speed,
// measured in one run, per backend; the measured front; quality.{json,csv,png}.
//
// A setting is a renderer variant (BenchRenderers.hpp: the filter and texture precision fixed when a
// renderer is made) plus what a view or the settings message changes per pair: the interactive scale,
// the plane step, the output bits and the encoding (JPEG's quality). Errors are measured on the
// image a client shows (decoded, upscaled) at the lung, mediastinum and bone windows, N = 9 and 45,
// straight and rotated; speed with every cache off, render and encode of both eyes, at each N,
// rotation and window (a plain cast costs the same at every window, but a refined one casts the
// pixels the window shows edges at: measured 0.15 to 0.36 of the rays from the bone window to the
// lung window).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <string_view>

#include <nlohmann/json.hpp>

#include "BenchClock.hpp"
#include "BenchCommands.hpp"
#include "BenchRenderers.hpp"
#include "BenchSteps.hpp"
#include "Gnuplot.hpp"
#include "ParetoFront.hpp"
#include "app-render/Benchmark.hpp"
#include "render/ImageError.hpp"
#include "render/QualitySetting.hpp"
#include "render/ReferenceRenderer.hpp"
#include "slabcast/payload/ImageDecoder.hpp"
#include "slabcast/payload/ImageEncoder.hpp"
#include "slabcast/proto/ViewCodec.hpp"
#include "volume/VolumeLoader.hpp"

namespace slabcast::bench {

using quality::combine;
using quality::compareToReference;
using quality::ImageError;
using quality::reportedPsnr;

namespace {

struct PairSetting {
    render::QualitySetting q;
    proto::Encoding encoding = proto::Encoding::Raw;
    int jpegQuality = 0;
    int bits = 8;

    std::string name() const {
        std::string n = render::name(q);
        if (encoding == proto::Encoding::Jpeg) {
            n += "-jpeg" + std::to_string(jpegQuality);
        }
        if (bits == 16) {
            n += "-16bit";
        }
        return n;
    }
    bool accurate() const { return q.accurate() && encoding != proto::Encoding::Jpeg && bits == 8; }
};

// A name as PairSetting::name() writes it ("s4r16", "s1p1-jpeg85", "s1p1-16bit"); nullopt otherwise.
std::optional<PairSetting> parsePairSetting(std::string_view text) {
    PairSetting s;
    const std::size_t dash = text.find('-');
    const std::optional<render::QualitySetting> q = render::parseName(text.substr(0, dash));
    if (!q) {
        return std::nullopt;
    }
    s.q = *q;
    if (dash == std::string_view::npos) {
        return s;
    }
    const std::string_view suffix = text.substr(dash + 1);
    if (suffix == "16bit") {
        s.bits = 16;
        return s;
    }
    constexpr std::string_view JPEG = "jpeg";
    if (!suffix.starts_with(JPEG)) {
        return std::nullopt;
    }
    const std::string_view digits = suffix.substr(JPEG.size());
    int quality = 0;
    const auto [end, failed] = std::from_chars(digits.data(), digits.data() + digits.size(), quality);
    // All digits (from_chars takes no '+'), no sign or leading zero (names print 85, not 085), within JPEG's
    // 1 .. 100.
    if (failed != std::errc() || end != digits.data() + digits.size() || digits[0] == '0' || quality < 1 ||
        quality > 100) {
        return std::nullopt;
    }
    s.encoding = proto::Encoding::Jpeg;
    s.jpegQuality = quality;
    return s;
}

struct Window {
    const char* name;
    double level, width;
};
constexpr Window WINDOWS[] = {{"lung", -600, 1500}, {"mediastinum", 40, 400}, {"bone", 400, 1800}};

struct Geometry {
    int planes;
    bool rotated;
};

// The settings measured on a renderer variant. The primary variant of a backend (its accurate
// renderer) gets the whole grid of scale and plane step, each encoding knob and 16-bit output; a
// knob variant gets the points where it matters most: accurate, and the cheap end. The cpu backend
// adds its adaptive refinement (full-size images: a coarse grid, exact casts where the grid's display
// values spread over the threshold), which the others do not have.
std::vector<PairSetting> settingsFor(bool primary, bool refines) {
    std::vector<PairSetting> out;
    if (!primary) {
        for (render::QualitySetting q : {render::QualitySetting{1, 1}, {2, 1}, {2, 2}}) {
            out.push_back({q});
        }
        return out;
    }
    for (int scale : {1, 2, 4}) {
        for (int step : {1, 2, 3, 4}) {
            out.push_back({render::QualitySetting{scale, step}});
        }
    }
    for (int quality : {75, 85, 95}) {
        out.push_back({render::QualitySetting{1, 1}, proto::Encoding::Jpeg, quality});
        out.push_back({render::QualitySetting{2, 1}, proto::Encoding::Jpeg, quality});
    }
    out.push_back({render::QualitySetting{1, 1}, proto::Encoding::Raw, 0, 16});
    if (refines) {
        // Scale 4 refined from 4 to 48 counts: the mip front between the exact steps and the knots'
        // (s4r16 .. s4r48 made s1p2, s2r8p2 and s1p1k off the front: as fast or faster, at 36 to 42 dB
        // against 33 to 35).
        for (render::QualitySetting q : {render::QualitySetting{2, 1, 4},
                                         {2, 1, 8},
                                         {2, 1, 16},
                                         {4, 1, 4},
                                         {4, 1, 8},
                                         {4, 1, 16},
                                         {4, 1, 24},
                                         {4, 1, 32},
                                         {4, 1, 48},
                                         {2, 2, 8}}) {
            out.push_back({q});
        }
        // Slice knots, alone and with refinement and scale (knots where the rays drift at most 1.3
        // voxels between slices, so planes in the rotated views: s4r12k .. s4r24k are the mip front
        // around 40 dB).
        for (render::QualitySetting q : {render::QualitySetting{1, 1, 0, true},
                                         {2, 1, 8, true},
                                         {4, 1, 8, true},
                                         {4, 1, 12, true},
                                         {4, 1, 14, true},
                                         {4, 1, 16, true},
                                         {4, 1, 24, true},
                                         {2, 1, 0, true}}) {
            out.push_back({q});
        }
        // Window culling (mip and minip; in mean mode it casts as the plain setting does).
        for (render::QualitySetting q :
             {render::QualitySetting{1, 1, 0, false, true}, {2, 1, 0, false, true}}) {
            out.push_back({q});
        }
    }
    return out;
}

struct CellResult {
    std::string window;
    int planes = 0;
    bool rotated = false;
    ImageError error;
};

struct SpeedResult {
    int planes = 0;
    bool rotated = false;
    double msPerPair = 0;  // median render + encode of both eyes
    double cpuMsPerPair = 0;
    double pairsPerS() const { return msPerPair > 0 ? 1000.0 / msPerPair : 0; }
};

struct SettingResult {
    std::string variant;
    PairSetting setting;
    std::vector<CellResult> cells;
    std::vector<SpeedResult> speeds;
    ImageError error;        // combined over the cells
    double speedup = 0;      // geometric mean over the speed cells of accurate ms / this ms
    double pairsPerS45 = 0;  // N = 45, straight
    double pairsPerS9 = 0;
    double cpuMs45 = 0;
    bool onFront = false;
};

nlohmann::json errorJson(const ImageError& e) {
    return {{"max_counts", e.maxCounts},
            {"mean_abs_counts", e.meanAbsCounts},
            {"rmse_counts", e.rmseCounts},
            {"psnr_db", reportedPsnr(e.psnrDb)},
            {"ssim", e.ssim},
            {"share_over_1_count", e.shareOver1}};
}

// Both eyes through the encoder and back, as the client gets them.
proto::Result<payload::StereoPair> throughEncoding(payload::ImageEncoder& encoder,
                                                   const payload::StereoPair& pair, const PairSetting& s) {
    if (s.encoding == proto::Encoding::Raw) {
        return pair;
    }
    payload::StereoPair out;
    for (int eye = 0; eye < 2; ++eye) {
        const payload::GreyImage& img = eye == 0 ? pair.left : pair.right;
        auto bytes = encoder.encode(img, s.encoding, s.jpegQuality);
        if (!bytes) {
            return bytes.error();
        }
        auto back =
            payload::ImageDecoder::decode(bytes->bytes, s.encoding, img.width, img.height, bytes->bits);
        if (!back) {
            return back.error();
        }
        (eye == 0 ? out.left : out.right) = std::move(*back);
    }
    return out;
}

double medianOf(std::vector<double> v) {
    if (v.empty()) {
        return 0;
    }
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

// Median ms of render + encode (both eyes) with every cache off, and process CPU ms a pair, of each
// setting's view. The settings are timed in interleaved rounds (one pair of each, then again), so
// that a busy spell of a shared machine slows every setting alike instead of one: their ratios are
// what the table is for.
proto::Result<std::vector<SpeedResult>> timeSettings(render::Renderer& renderer, int volumeId,
                                                     const std::vector<proto::View>& views,
                                                     const std::vector<PairSetting>& settings, double seconds,
                                                     int maxRounds) {
    payload::ImageEncoder encoder;
    std::vector<std::vector<double>> ms(settings.size());
    std::vector<double> cpu(settings.size(), 0);
    const double start = nowSeconds();
    for (int round = -1; round < maxRounds; ++round) {  // round -1: warm-up
        for (std::size_t k = 0; k < settings.size(); ++k) {
            const double c0 = cpuSeconds(), t0 = nowSeconds();
            auto pair = renderer.render(volumeId, views[k],
                                        render::renderOptions(settings[k].q, {.useProjectionCache = false}));
            if (!pair) {
                return pair.error();
            }
            if (settings[k].encoding != proto::Encoding::Raw) {
                for (const payload::GreyImage* img : {&pair->left, &pair->right}) {
                    auto bytes = encoder.encode(*img, settings[k].encoding, settings[k].jpegQuality);
                    if (!bytes) {
                        return bytes.error();
                    }
                }
            }
            const double t1 = nowSeconds(), c1 = cpuSeconds();
            if (round >= 0) {
                ms[k].push_back(1000 * (t1 - t0));
                cpu[k] += 1000 * (c1 - c0);
            }
        }
        if (round >= 2 && nowSeconds() - start > seconds * static_cast<double>(settings.size())) {
            break;
        }
    }
    std::vector<SpeedResult> out(settings.size());
    for (std::size_t k = 0; k < settings.size(); ++k) {
        out[k].msPerPair = medianOf(ms[k]);
        out[k].cpuMsPerPair = ms[k].empty() ? 0 : cpu[k] / static_cast<double>(ms[k].size());
    }
    return out;
}

void writeCsv(const std::filesystem::path& path, const std::vector<SettingResult>& results) {
    std::ofstream csv(path);
    csv << "variant,setting,scale,plane_step,encoding,jpeg_quality,bits,window,planes,rotated,max_counts,"
           "mean_abs_counts,rmse_counts,psnr_db,ssim,share_over_1_count,pairs_per_s,cpu_ms_per_pair,on_"
           "front,refine_counts,slice_knots,window_cull\n";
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
                << (r.setting.q.windowCulled ? 1 : 0) << "\n";
        }
    }
}

// quality.png: mean error against the speedup over the accurate setting (the two axes the front is
// found on), one series per backend, its front as a line.
proto::Result<void> plotQuality(const std::filesystem::path& dir, const std::vector<SettingResult>& results,
                                const std::string& mode, int size) {
    std::map<std::string, std::vector<const SettingResult*>> byBackend;
    for (const SettingResult& r : results) {
        byBackend[r.variant.substr(0, r.variant.find('/'))].push_back(&r);
    }
    std::string plots;
    int index = 0;
    for (const auto& [backend, rows] : byBackend) {
        const std::filesystem::path all = dir / ("quality-" + backend + ".dat");
        const std::filesystem::path front = dir / ("quality-" + backend + "-front.dat");
        std::ofstream a(all), f(front);
        std::vector<const SettingResult*> onFront;
        for (const SettingResult* r : rows) {
            a << r->speedup << " " << std::max(r->error.meanAbsCounts, 1e-3) << " \"" << r->variant << " "
              << r->setting.name() << "\"\n";
            if (r->onFront) {
                onFront.push_back(r);
            }
        }
        std::sort(onFront.begin(), onFront.end(),
                  [](const SettingResult* x, const SettingResult* y) { return x->speedup < y->speedup; });
        for (const SettingResult* r : onFront) {
            f << r->speedup << " " << std::max(r->error.meanAbsCounts, 1e-3) << "\n";
        }
        ++index;
        plots += std::string(plots.empty() ? "" : ", ") + "'" + all.string() +
                 "' using 1:2 with points pt 7 ps 1.3 lc " + std::to_string(index) + " title '" + backend +
                 "', '" + all.string() + "' using 1:2:3 with labels font ',7' offset 0,0.8 notitle, '" +
                 front.string() + "' using 1:2 with lines lw 2 lc " + std::to_string(index) + " title '" +
                 backend + " front'";
    }
    const std::string script =
        "set title 'slabcast " + mode + ", " + std::to_string(size) + "x" + std::to_string(size) +
        " stereo: error against the float64 reference (all 12 views) vs speed'\n"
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

}  // namespace

int runQuality(CommonOptions o) {
    if (o.quick) {
        quickSizes(o, "phantom:64x64x20", 48);
    }
    const int maxPairs = o.quick ? 2 : 30;
    std::vector<PairSetting> wanted;
    for (const std::string& text : o.settings) {
        const std::optional<PairSetting> parsed = parsePairSetting(text);
        if (!parsed) {
            std::fprintf(
                stderr,
                "slabcast-bench quality: '%s' is no setting: s{1,2,4}p{1..8}, s{2,4}r{1..255} (p{2..8}), "
                "either with k for slice knots and w for window culling, then -jpeg{1..100} or -16bit (e.g. "
                "s4r16, s1p1k-jpeg90, s1p1w)\n",
                text.c_str());
            return 2;
        }
        wanted.push_back(*parsed);
    }
    const std::shared_ptr<const volume::Volume> loaded = loadBenchVolume("quality", o.volume);
    if (!loaded) {
        return 2;
    }
    const volume::Volume& vol = *loaded;
    const std::vector<std::string> labels = o.backends.empty() ? defaultQualityLabels() : o.backends;

    render::ReferenceRenderer reference;
    auto refId = reference.addVolume(loaded);
    if (!refId) {
        std::fprintf(stderr, "slabcast-bench quality: %s\n", refId.error().message.c_str());
        return 1;
    }
    std::vector<Geometry> geometries = {{9, false}, {9, true}, {45, false}, {45, true}};
    const proto::ProjectionMode mode = o.mode == "mean"    ? proto::ProjectionMode::Mean
                                       : o.mode == "minip" ? proto::ProjectionMode::MinIp
                                                           : proto::ProjectionMode::Mip;
    auto viewAt = [&](const Window& w, const Geometry& g, int bits) {
        proto::View v =
            app::paperSlabView(proto::View::defaults(), vol.spacingMm.z, g.planes, g.rotated, mode);
        v.image.width = v.image.height = o.size;
        v.image.bits = bits;
        v.window = {w.level, w.width};
        return v;
    };
    // The reference of each (window, geometry, bits), rendered once.
    std::map<std::string, payload::StereoPair> references;
    auto referenceOf = [&](const proto::View& v) -> proto::Result<const payload::StereoPair*> {
        const std::string key = proto::viewToJson(v).dump();
        auto it = references.find(key);
        if (it == references.end()) {
            auto pair = reference.render(*refId, v, {});
            if (!pair) {
                return pair.error();
            }
            it = references.emplace(key, std::move(*pair)).first;
        }
        return &it->second;
    };

    std::printf("# slabcast-bench quality: %s (%dx%dx%d, %.2fx%.2fx%.2f mm), %dx%d per eye, stereo, %s\n",
                o.volume.c_str(), vol.dims.x, vol.dims.y, vol.dims.z, vol.spacingMm.x, vol.spacingMm.y,
                vol.spacingMm.z, o.size, o.size, o.mode.c_str());
    std::vector<SettingResult> results;
    nlohmann::json renderers = nlohmann::json::array();
    const int failed = forEachReadyRenderer(
        "quality", labels, o.glApi, loaded,
        [&](const std::string& label, BenchRenderer& made, int id) -> int {
            renderers.push_back({{"variant", label}, {"renderer", made.renderer->name()}});
            std::printf("# %s: %s\n", label.c_str(), made.renderer->name().c_str());
            std::fflush(stdout);
            payload::ImageEncoder encoder;
            const bool primary = label.find('/') == std::string::npos;
            std::vector<PairSetting> settings = settingsFor(primary, label == "cpu");
            if (!wanted.empty()) {
                // The accurate setting first (the speedups' base), then the named ones this variant has.
                settings = {PairSetting{}};
                for (const PairSetting& s : wanted) {
                    if (!s.accurate() &&
                        (label == "cpu" || (!s.q.refines() && !s.q.slicePlanes && !s.q.windowCulled))) {
                        settings.push_back(s);
                    }
                }
            }
            const std::size_t firstResult = results.size();
            for (const PairSetting& s : settings) {
                SettingResult r;
                r.variant = label;
                r.setting = s;
                for (const Geometry& g : geometries) {
                    for (const Window& w : WINDOWS) {
                        const proto::View exact = viewAt(w, g, s.bits);
                        auto ref = referenceOf(exact);
                        auto pair =
                            made.renderer->render(id, render::applySetting(exact, s.q),
                                                  render::renderOptions(s.q, {.useProjectionCache = false}));
                        if (!ref || !pair) {
                            std::fprintf(stderr, "slabcast-bench quality: %s\n",
                                         (!ref ? ref.error() : pair.error()).message.c_str());
                            return 1;
                        }
                        auto shown = throughEncoding(encoder, *pair, s);
                        if (!shown) {
                            std::fprintf(stderr, "slabcast-bench quality: %s\n",
                                         shown.error().message.c_str());
                            return 1;
                        }
                        std::vector<ImageError> eyes;
                        for (int eye = 0; eye < 2; ++eye) {
                            auto e = compareToReference(eye == 0 ? shown->left : shown->right,
                                                        eye == 0 ? (*ref)->left : (*ref)->right);
                            if (!e) {
                                std::fprintf(stderr, "slabcast-bench quality: %s\n",
                                             e.error().message.c_str());
                                return 1;
                            }
                            eyes.push_back(*e);
                        }
                        r.cells.push_back({w.name, g.planes, g.rotated, combine(eyes)});
                    }
                }
                std::vector<ImageError> all;
                for (const CellResult& c : r.cells) {
                    all.push_back(c.error);
                }
                r.error = combine(all);
                results.push_back(std::move(r));
            }
            // Speeds, every setting of this variant interleaved, per geometry and window; a geometry's
            // time is the geometric mean of its windows' medians (a refined cast's cost follows the
            // window's edges).
            for (const Geometry& g : geometries) {
                std::vector<double> logMs(settings.size(), 0), cpuMs(settings.size(), 0);
                for (const Window& w : WINDOWS) {
                    std::vector<proto::View> views;
                    for (const PairSetting& s : settings) {
                        views.push_back(render::applySetting(viewAt(w, g, s.bits), s.q));
                    }
                    auto speeds = timeSettings(*made.renderer, id, views, settings,
                                               o.secondsPerCell / std::size(WINDOWS), maxPairs);
                    if (!speeds) {
                        std::fprintf(stderr, "slabcast-bench quality: %s: %s\n", label.c_str(),
                                     speeds.error().message.c_str());
                        return 1;
                    }
                    for (std::size_t k = 0; k < settings.size(); ++k) {
                        logMs[k] += std::log(std::max((*speeds)[k].msPerPair, 1e-6)) / std::size(WINDOWS);
                        cpuMs[k] += (*speeds)[k].cpuMsPerPair / std::size(WINDOWS);
                    }
                }
                for (std::size_t k = 0; k < settings.size(); ++k) {
                    SettingResult& r = results[firstResult + k];
                    SpeedResult sp;
                    sp.msPerPair = std::exp(logMs[k]);
                    sp.cpuMsPerPair = cpuMs[k];
                    sp.planes = g.planes;
                    sp.rotated = g.rotated;
                    r.speeds.push_back(sp);
                    if (!sp.rotated && sp.planes == 45) {
                        r.pairsPerS45 = sp.pairsPerS();
                        r.cpuMs45 = sp.cpuMsPerPair;
                    } else if (!sp.rotated && sp.planes == 9) {
                        r.pairsPerS9 = sp.pairsPerS();
                    }
                }
            }
            return 0;
        });
    if (failed != 0) {
        return failed;
    }
    // Speedups against each backend's accurate setting, and each backend's front (speedup, mean error).
    std::map<std::string, std::vector<std::size_t>> byBackend;
    for (std::size_t i = 0; i < results.size(); ++i) {
        byBackend[results[i].variant.substr(0, results[i].variant.find('/'))].push_back(i);
    }
    for (const auto& [backend, indices] : byBackend) {
        const SettingResult* accurate = nullptr;
        for (std::size_t i : indices) {
            if (results[i].variant == backend && results[i].setting.accurate()) {
                accurate = &results[i];
            }
        }
        std::vector<TradePoint> points;
        for (std::size_t i : indices) {
            SettingResult& r = results[i];
            double logSum = 0;
            for (std::size_t k = 0; accurate && k < r.speeds.size(); ++k) {
                logSum += std::log(accurate->speeds[k].msPerPair / r.speeds[k].msPerPair);
            }
            r.speedup = accurate ? std::exp(logSum / static_cast<double>(r.speeds.size())) : 0;
            points.push_back({r.speedup, r.error.meanAbsCounts});
        }
        const std::vector<bool> front = paretoFront(points);
        for (std::size_t k = 0; k < indices.size(); ++k) {
            results[indices[k]].onFront = front[k];
        }
    }

    std::printf("| %-16s | %-16s | %8s | %8s | %7s | %7s | %5s | %6s | %6s | %6s | %6s | %7s | %5s |\n",
                "variant", "setting", "N=9 p/s", "N=45 p/s", "speedup", "cpu ms", "max", "mean", "rmse",
                "psnr", "ssim", ">1 ct", "front");
    std::printf(
        "|------------------|------------------|----------|----------|---------|---------|-------|--------|"
        "--------|--------|--------|---------|-------|\n");
    nlohmann::json rows = nlohmann::json::array();
    for (const SettingResult& r : results) {
        std::printf(
            "| %-16s | %-16s | %8.1f | %8.1f | %6.2fx | %7.1f | %5.0f | %6.3f | %6.3f | %6.1f | %6.4f | "
            "%6.3f%% | %5s |\n",
            r.variant.c_str(), r.setting.name().c_str(), r.pairsPerS9, r.pairsPerS45, r.speedup, r.cpuMs45,
            r.error.maxCounts, r.error.meanAbsCounts, r.error.rmseCounts, reportedPsnr(r.error.psnrDb),
            r.error.ssim, 100 * r.error.shareOver1, r.onFront ? "*" : "");
        nlohmann::json cells = nlohmann::json::array();
        for (const CellResult& c : r.cells) {
            cells.push_back({{"window", c.window},
                             {"planes", c.planes},
                             {"rotated", c.rotated},
                             {"error", errorJson(c.error)}});
        }
        nlohmann::json speeds = nlohmann::json::array();
        for (const SpeedResult& s : r.speeds) {
            speeds.push_back({{"planes", s.planes},
                              {"rotated", s.rotated},
                              {"pairs_per_s", s.pairsPerS()},
                              {"ms_per_pair", s.msPerPair},
                              {"cpu_ms_per_pair", s.cpuMsPerPair}});
        }
        rows.push_back({{"variant", r.variant},
                        {"setting", r.setting.name()},
                        {"scale", r.setting.q.scale},
                        {"plane_step", r.setting.q.planeStep},
                        {"refine_counts", r.setting.q.refineCounts},
                        {"slice_knots", r.setting.q.slicePlanes},
                        {"window_cull", r.setting.q.windowCulled},
                        {"encoding", proto::encodingName(r.setting.encoding)},
                        {"jpeg_quality", r.setting.jpegQuality},
                        {"bits", r.setting.bits},
                        {"accurate", r.setting.accurate() && r.variant.find('/') == std::string::npos},
                        {"speedup", r.speedup},
                        {"pairs_per_s_n9", r.pairsPerS9},
                        {"pairs_per_s_n45", r.pairsPerS45},
                        {"cpu_ms_per_pair_n45", r.cpuMs45},
                        {"error", errorJson(r.error)},
                        {"on_front", r.onFront},
                        {"cells", cells},
                        {"speeds", speeds}});
    }
    const std::filesystem::path dir = o.out;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    const nlohmann::json doc = {{"bench", "quality"},        {"mode", o.mode},
                                {"volume", o.volume},        {"dims", {vol.dims.x, vol.dims.y, vol.dims.z}},
                                {"image", {o.size, o.size}}, {"quick", o.quick},
                                {"renderers", renderers},    {"settings", rows}};
    std::ofstream(dir / "quality.json") << doc.dump(2) << "\n";
    writeCsv(dir / "quality.csv", results);
    return reportWritten("quality", dir, "quality.png", plotQuality(dir, results, o.mode, o.size));
}

}  // namespace slabcast::bench
