// slabcast-bench quality: every quality knob's error against the float64 reference and its speed,
// measured in one run, per backend; the measured front; quality.{json,csv,png} and
// quality-bitrate.png.
//
// A setting is a renderer variant (BenchRenderers.hpp: the filter and texture precision fixed when a
// renderer is made) plus what a view or the settings message changes per pair: the interactive scale,
// the plane step, the output bits and the encoding (JPEG's quality, or the h264 stream's rate).
// Errors are measured on the image a client shows (decoded, upscaled) at the lung, mediastinum and
// bone windows, N = 9 and 45, straight and rotated; speed with every cache off, render and encode of
// both eyes, at each N, rotation and window (a plain cast costs the same at every window, but a
// refined one casts the pixels the window shows edges at: measured 0.15 to 0.36 of the rays from the
// bone window to the lung window). Bytes a pair are what the pair costs on the wire: raw, both eyes
// at the size sent; JPEG, as encoded. An h264 row needs a sequence of frames, so each of its cells is
// a short drag of the cell's view (VideoDrag.hpp), its error taken over the drag's frames against
// their float64 references and its bytes the mean over the frames, the first IDR included.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <optional>

#include <nlohmann/json.hpp>

#include "BenchClock.hpp"
#include "BenchCommands.hpp"
#include "BenchRenderers.hpp"
#include "BenchSteps.hpp"
#include "PairSetting.hpp"
#include "ParetoFront.hpp"
#include "QualityResults.hpp"
#include "VideoDrag.hpp"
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

namespace {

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
    out.push_back({render::QualitySetting{1, 1}, proto::Encoding::Raw, 0, 0, 16});
    // The h264 stream the server sends for interactive pairs, at the accurate render and at half
    // size, at rates about a link's (SessionVideo::bitrateKbps: 1.5 Mbit/s by default).
    for (int kbps : {500, 1000, 2000}) {
        out.push_back({render::QualitySetting{1, 1}, proto::Encoding::H264, 0, kbps});
    }
    out.push_back({render::QualitySetting{2, 1}, proto::Encoding::H264, 0, 1000});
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

struct Shown {
    payload::StereoPair pair;
    double bytes = 0;  // both eyes as sent
    double encodeMs = 0, decodeMs = 0;
};

// Both eyes through the encoder and back, as the client gets them (raw and JPEG; h264 rows stream
// a drag instead, measureVideoRows).
proto::Result<Shown> throughEncoding(payload::ImageEncoder& encoder, payload::StereoPair pair,
                                     const PairSetting& s) {
    Shown out;
    if (s.encoding == proto::Encoding::Raw) {
        const double bytesPerPixel = s.bits == 16 ? 2 : 1;
        out.bytes = bytesPerPixel * static_cast<double>(pair.left.pixels.size() + pair.right.pixels.size());
        out.pair = std::move(pair);
        return out;
    }
    for (int eye = 0; eye < 2; ++eye) {
        const payload::GreyImage& img = eye == 0 ? pair.left : pair.right;
        const double t0 = nowSeconds();
        auto bytes = encoder.encode(img, s.encoding, s.jpegQuality);
        const double t1 = nowSeconds();
        if (!bytes) {
            return bytes.error();
        }
        auto back =
            payload::ImageDecoder::decode(bytes->bytes, s.encoding, img.width, img.height, bytes->bits);
        out.encodeMs += 1000 * (t1 - t0);
        out.decodeMs += 1000 * (nowSeconds() - t1);
        if (!back) {
            return back.error();
        }
        out.bytes += static_cast<double>(bytes->bytes.size());
        (eye == 0 ? out.pair.left : out.pair.right) = std::move(*back);
    }
    return out;
}

// Both eyes of `shown` against the reference's, as one error.
proto::Result<ImageError> pairError(const payload::StereoPair& shown, const payload::StereoPair& reference) {
    std::vector<ImageError> eyes;
    for (int eye = 0; eye < 2; ++eye) {
        auto e = compareToReference(eye == 0 ? shown.left : shown.right,
                                    eye == 0 ? reference.left : reference.right);
        if (!e) {
            return e.error();
        }
        eyes.push_back(*e);
    }
    return combine(eyes);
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
            // An h264 row's encode is timed on its drag (a P-frame's cost depends on the motion) and
            // added by the caller.
            if (settings[k].encoding != proto::Encoding::Raw && !settings[k].video()) {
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

using ReferenceOf = std::function<proto::Result<const payload::StereoPair*>(const proto::View&)>;

// One cell of the table: a window at a geometry.
struct Cell {
    Window window;
    Geometry geometry;
};

// The h264 rows of one variant, a cell each per cell: the cell's view dragged, rendered at the row's
// setting and streamed at its rate through the server's encoder and a client's decoder; the error of
// every drag.referenceEvery-th frame (the last of each referenceEvery) against its float64 reference.
// A quality setting's frames are rendered once per cell for all its rates.
proto::Result<void> measureVideoRows(render::Renderer& renderer, int id, const std::vector<Cell>& cells,
                                     const std::function<proto::View(const Cell&)>& viewOf,
                                     const ReferenceOf& referenceOf, const std::vector<SettingResult*>& rows,
                                     const DragSpec& drag) {
    for (const Cell& cell : cells) {
        const std::vector<proto::View> views = dragViews(viewOf(cell), drag.frames, drag.stepDeg);
        std::vector<const payload::StereoPair*> references(views.size(), nullptr);
        const auto every = static_cast<std::size_t>(drag.referenceEvery);
        for (std::size_t f = every - 1; f < views.size(); f += every) {
            auto ref = referenceOf(views[f]);
            if (!ref) {
                return ref.error();
            }
            references[f] = *ref;
        }
        std::map<std::string, std::vector<payload::StereoPair>> rendered;  // by quality setting
        for (SettingResult* row : rows) {
            const render::QualitySetting& q = row->setting.q;
            std::vector<payload::StereoPair>& frames = rendered[render::name(q)];
            for (std::size_t f = frames.size(); f < views.size(); ++f) {
                auto pair = renderer.render(id, render::applySetting(views[f], q),
                                            render::renderOptions(q, {.useProjectionCache = false}));
                if (!pair) {
                    return pair.error();
                }
                frames.push_back(std::move(*pair));
            }
            std::vector<ImageError> errors;
            std::optional<proto::Error> failed;
            auto streamed = streamDrag(VideoRow{.kbps = row->setting.videoKbps}, frames,
                                       [&](std::size_t f, const payload::StereoPair& shown) {
                                           if (references[f] == nullptr || failed) {
                                               return;
                                           }
                                           auto e = pairError(shown, *references[f]);
                                           if (!e) {
                                               failed = e.error();
                                               return;
                                           }
                                           errors.push_back(*e);
                                       });
            if (!streamed) {
                return streamed.error();
            }
            if (failed) {
                return *failed;
            }
            row->cells.push_back({cell.window.name, cell.geometry.planes, cell.geometry.rotated,
                                  combine(errors), streamed->bytes, streamed->encodeMs, streamed->decodeMs});
            row->maxBytes = std::max(row->maxBytes, streamed->maxBytes);
        }
    }
    return {};
}

// Each backend's speedups against its accurate setting and its front: no other setting of the
// backend at least as fast, as right and as small, better in one.
void markFronts(std::vector<SettingResult>& results) {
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
        std::vector<std::vector<double>> costs;
        for (std::size_t i : indices) {
            SettingResult& r = results[i];
            double logSum = 0;
            for (std::size_t k = 0; accurate && k < r.speeds.size(); ++k) {
                logSum += std::log(accurate->speeds[k].msPerPair / r.speeds[k].msPerPair);
            }
            r.speedup = accurate ? std::exp(logSum / static_cast<double>(r.speeds.size())) : 0;
            costs.push_back({-r.speedup, r.error.meanAbsCounts, r.bytesPerPair});
        }
        const std::vector<bool> front = paretoFrontOfCosts(costs);
        for (std::size_t k = 0; k < indices.size(); ++k) {
            results[indices[k]].onFront = front[k];
        }
    }
}

// A row's means over its cells: the error combined, bytes and codec ms.
void summarise(SettingResult& r) {
    std::vector<ImageError> all;
    for (const CellResult& c : r.cells) {
        all.push_back(c.error);
        r.bytesPerPair += c.bytesPerPair / static_cast<double>(r.cells.size());
        r.encodeMs += c.encodeMs / static_cast<double>(r.cells.size());
        r.decodeMs += c.decodeMs / static_cast<double>(r.cells.size());
        if (!r.setting.video()) {
            r.maxBytes = std::max(r.maxBytes, c.bytesPerPair);
        }
    }
    r.error = combine(all);
}

}  // namespace

int runQuality(CommonOptions o) {
    if (o.quick) {
        quickSizes(o, "phantom:64x64x20", 48);
    }
    const int maxPairs = o.quick ? 2 : 30;
    // The h264 rows' drags: 30 frames at 2 degrees (LinkTest's drag, a second at 30 pairs/s), the
    // error on every fifth frame's reference (frames 4, 9, .. 29: P-frames, as slabcast-bench video
    // takes them; a float64 reference pair of 512 x 512 costs seconds).
    const DragSpec drag = o.quick ? DragSpec{6, 2, 3} : DragSpec{30, 2, 5};
    std::vector<PairSetting> wanted;
    for (const std::string& text : o.settings) {
        const std::optional<PairSetting> parsed = parsePairSetting(text);
        if (!parsed) {
            std::fprintf(
                stderr,
                "slabcast-bench quality: '%s' is no setting: s{1,2,4}p{1..8}, s{2,4}r{1..255} (p{2..8}), "
                "either with k for slice knots and w for window culling, then -jpeg{1..100}, -h264-{%d..%d} "
                "(kbit/s at 30 pairs/s) or -16bit (e.g. s4r16, s1p1k-jpeg90, s1p1-h264-1000, s1p1w)\n",
                text.c_str(), PairSetting::VIDEO_KBPS_MIN, PairSetting::VIDEO_KBPS_MAX);
            return 2;
        }
        wanted.push_back(*parsed);
    }
    // --view: patched onto every cell's view; a window in it replaces the three CT windows.
    proto::View base = proto::View::defaults();
    std::vector<Window> windows(std::begin(WINDOWS), std::end(WINDOWS));
    if (auto patched = proto::applyViewPatchText(base, o.view); !patched) {
        std::fprintf(stderr, "slabcast-bench quality: --view: %s\n", patched.error().message.c_str());
        return 2;
    }
    if (const nlohmann::json patch = nlohmann::json::parse(o.view, nullptr, false);
        patch.is_object() && patch.contains("window")) {
        windows = {{"view", base.window.level, base.window.width}};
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
    const std::vector<Geometry> geometries = {{9, false}, {9, true}, {45, false}, {45, true}};
    std::vector<Cell> cells;
    for (const Geometry& g : geometries) {
        for (const Window& w : windows) {
            cells.push_back({w, g});
        }
    }
    const proto::ProjectionMode mode = o.mode == "mean"    ? proto::ProjectionMode::Mean
                                       : o.mode == "minip" ? proto::ProjectionMode::MinIp
                                                           : proto::ProjectionMode::Mip;
    auto viewAt = [&](const Window& w, const Geometry& g, int bits) {
        proto::View v = app::paperSlabView(base, vol.spacingMm.z, g.planes, g.rotated, mode);
        v.image.width = v.image.height = o.size;
        v.image.bits = bits;
        v.window = {w.level, w.width};
        return v;
    };
    // The reference of each view, rendered once.
    std::map<std::string, payload::StereoPair> references;
    const ReferenceOf referenceOf = [&](const proto::View& v) -> proto::Result<const payload::StereoPair*> {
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
            auto fail = [&](const proto::Error& e) {
                std::fprintf(stderr, "slabcast-bench quality: %s: %s\n", label.c_str(), e.message.c_str());
                return 1;
            };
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
            std::vector<SettingResult*> videoRows;
            for (const PairSetting& s : settings) {
                SettingResult r;
                r.variant = label;
                r.setting = s;
                results.push_back(std::move(r));
            }
            for (std::size_t k = 0; k < settings.size(); ++k) {
                SettingResult& r = results[firstResult + k];
                const PairSetting& s = settings[k];
                if (s.video()) {
                    videoRows.push_back(&r);
                    continue;
                }
                for (const Cell& cell : cells) {
                    const proto::View exact = viewAt(cell.window, cell.geometry, s.bits);
                    auto ref = referenceOf(exact);
                    auto pair =
                        made.renderer->render(id, render::applySetting(exact, s.q),
                                              render::renderOptions(s.q, {.useProjectionCache = false}));
                    if (!ref || !pair) {
                        return fail(!ref ? ref.error() : pair.error());
                    }
                    auto shown = throughEncoding(encoder, std::move(*pair), s);
                    if (!shown) {
                        return fail(shown.error());
                    }
                    auto e = pairError(shown->pair, **ref);
                    if (!e) {
                        return fail(e.error());
                    }
                    r.cells.push_back({cell.window.name, cell.geometry.planes, cell.geometry.rotated, *e,
                                       shown->bytes, shown->encodeMs, shown->decodeMs});
                }
            }
            if (auto v = measureVideoRows(
                    *made.renderer, id, cells, [&](const Cell& c) { return viewAt(c.window, c.geometry, 8); },
                    referenceOf, videoRows, drag);
                !v) {
                return fail(v.error());
            }
            for (std::size_t k = 0; k < settings.size(); ++k) {
                summarise(results[firstResult + k]);
            }
            // Speeds, every setting of this variant interleaved, per geometry and window; a geometry's
            // time is the geometric mean of its windows' medians (a refined cast's cost follows the
            // window's edges), plus an h264 row's mean encode on its drags.
            for (const Geometry& g : geometries) {
                std::vector<double> logMs(settings.size(), 0), cpuMs(settings.size(), 0);
                const auto perWindow = static_cast<double>(windows.size());
                for (const Window& w : windows) {
                    std::vector<proto::View> views;
                    for (const PairSetting& s : settings) {
                        views.push_back(render::applySetting(viewAt(w, g, s.bits), s.q));
                    }
                    auto speeds = timeSettings(*made.renderer, id, views, settings,
                                               o.secondsPerCell / perWindow, maxPairs);
                    if (!speeds) {
                        return fail(speeds.error());
                    }
                    for (std::size_t k = 0; k < settings.size(); ++k) {
                        logMs[k] += std::log(std::max((*speeds)[k].msPerPair, 1e-6)) / perWindow;
                        cpuMs[k] += (*speeds)[k].cpuMsPerPair / perWindow;
                    }
                }
                for (std::size_t k = 0; k < settings.size(); ++k) {
                    SettingResult& r = results[firstResult + k];
                    SpeedResult sp;
                    sp.msPerPair = std::exp(logMs[k]);
                    sp.cpuMsPerPair = cpuMs[k];
                    if (settings[k].video()) {
                        for (const CellResult& c : r.cells) {
                            if (c.planes == g.planes && c.rotated == g.rotated) {
                                sp.msPerPair += c.encodeMs / perWindow;
                                sp.cpuMsPerPair += c.encodeMs / perWindow;
                            }
                        }
                    }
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
    markFronts(results);
    printQualityTable(results);

    const std::filesystem::path dir = o.out;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    const nlohmann::json doc = {{"bench", "quality"},
                                {"mode", o.mode},
                                {"volume", o.volume},
                                {"view", o.view},
                                {"dims", {vol.dims.x, vol.dims.y, vol.dims.z}},
                                {"image", {o.size, o.size}},
                                {"quick", o.quick},
                                {"renderers", renderers},
                                {"settings", qualityJsonRows(results, drag)}};
    std::ofstream(dir / "quality.json") << doc.dump(2) << "\n";
    writeQualityCsv(dir / "quality.csv", results);
    const proto::Result<void> speedPlot = plotQuality(dir, results, o.mode, o.size);
    return reportWritten("quality", dir, "quality.png, quality-bitrate.png",
                         speedPlot ? plotQualityBitrate(dir, results, o.mode, o.size) : speedPlot);
}

}  // namespace slabcast::bench
