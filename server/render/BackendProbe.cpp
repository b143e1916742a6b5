#include "render/BackendProbe.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <optional>

#include "render/ReferenceRenderer.hpp"
#include "volume/ChestPhantom.hpp"

namespace slabcast::render {

using proto::ErrorCode;
using proto::makeError;
using proto::ProjectionMode;
using proto::View;

namespace {

using Nanoseconds = std::chrono::nanoseconds;

// The conformance suite's tolerance (tests/render/RendererConformanceTest.cpp).
constexpr double MAX_SHARE_OVER_ONE_COUNT = 0.001;

std::string format(const char* fmt, double a) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, fmt, a);
    return buffer;
}

double milliseconds(Nanoseconds d) {
    return static_cast<double>(d.count()) * 1e-6;
}

double median(std::vector<double> values) {
    if (values.empty()) {
        return 0;
    }
    std::sort(values.begin(), values.end());
    const std::size_t n = values.size();
    return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

std::string eyeProblem(const GreyImage& a, const GreyImage& b, const char* eye) {
    if (a.width != b.width || a.height != b.height || a.bits != b.bits ||
        a.pixels.size() != b.pixels.size()) {
        return std::string(eye) + " eye: " + std::to_string(a.width) + "x" + std::to_string(a.height) +
               " at " + std::to_string(a.bits) + " bits, the reference " + std::to_string(b.width) + "x" +
               std::to_string(b.height) + " at " + std::to_string(b.bits) + " bits";
    }
    const int oneCount = a.bits == 16 ? 257 : 1;
    std::size_t over = 0;
    int worst = 0;
    for (std::size_t i = 0; i < a.pixels.size(); ++i) {
        const int diff = std::abs(int(a.pixels[i]) - int(b.pixels[i]));
        worst = std::max(worst, diff);
        over += diff > oneCount ? 1 : 0;
    }
    const double share = a.pixels.empty() ? 0.0 : double(over) / double(a.pixels.size());
    if (share <= MAX_SHARE_OVER_ONE_COUNT) {
        return "";
    }
    return std::string(eye) + " eye: " + format("%.2f", share * 100) +
           " % of pixels more than one count off (max " + std::to_string(worst) + ", allowed 0.1 %)";
}

std::string describe(const std::exception& e) {
    return std::string("exception: ") + e.what();
}

// Checks the renderer against the reference's pairs; empty when it passes.
std::string check(Renderer& renderer, const std::vector<ProbeView>& views,
                  const std::vector<StereoPair>& reference) {
    auto id = renderer.addVolume(probeCheckVolume());
    if (!id) {
        return "addVolume (check volume): " + id.error().message;
    }
    for (std::size_t i = 0; i < views.size(); ++i) {
        auto pair = renderer.render(*id, views[i].view, {.useProjectionCache = false});
        if (!pair) {
            return views[i].what + ": " + pair.error().message;
        }
        if (std::string p = compareWithReference(*pair, reference[i]); !p.empty()) {
            return "differs from the reference at " + views[i].what + ": " + p;
        }
    }
    return "";
}

// Times the probe views; false (with `problem` set) when a render fails.
bool time(Renderer& renderer, const ProbeConfig& config, const std::function<Nanoseconds()>& clock,
          ProbeOutcome& outcome) {
    auto id = renderer.addVolume(probeTimingVolume());
    if (!id) {
        outcome.problem = "addVolume (probe volume): " + id.error().message;
        return false;
    }
    const RenderOptions noCache{.useProjectionCache = false};
    const std::vector<ProbeView> views = probeTimingViews();
    for (std::size_t v = 0; v < views.size(); ++v) {
        for (int w = 0; w < config.warmupPairs; ++w) {
            if (auto pair = renderer.render(*id, views[v].view, noCache); !pair) {
                outcome.problem = views[v].what + ": " + pair.error().message;
                return false;
            }
        }
        std::vector<double> ms;
        const Nanoseconds viewStart = clock();
        for (int p = 0; p < std::max(1, config.timedPairs); ++p) {
            const Nanoseconds t0 = clock();
            if (auto pair = renderer.render(*id, views[v].view, noCache); !pair) {
                outcome.problem = views[v].what + ": " + pair.error().message;
                return false;
            }
            const Nanoseconds t1 = clock();
            ms.push_back(milliseconds(t1 - t0));
            if (milliseconds(t1 - viewStart) >= config.maxMsPerView) {
                break;
            }
        }
        (v == 0 ? outcome.straightMs : outcome.rotatedMs) = median(ms);
    }
    return true;
}

std::string outcomeText(const ProbeOutcome& o) {
    if (!o.started) {
        return o.backend + " cannot start: " + o.problem;
    }
    if (!o.correct) {
        return o.backend + " (" + o.renderer + ") rejected: " + o.problem;
    }
    if (!o.problem.empty()) {
        return o.backend + " (" + o.renderer + ") rejected: probe failed: " + o.problem;
    }
    return o.backend + " (" + o.renderer + ") " + format("%.2f", o.score()) + " ms a pair (straight " +
           format("%.2f", o.straightMs) + ", rotated " + format("%.2f", o.rotatedMs) + ")";
}

}  // namespace

std::shared_ptr<const volume::Volume> probeCheckVolume() {
    // Smooth structure (a bright ball in a graded background) plus noise, so every sample position
    // matters, as in CT; anisotropic spacing, as in CT.
    static const std::shared_ptr<const volume::Volume> volume = [] {
        auto v = std::make_shared<volume::Volume>();
        v->dims = {24, 20, 12};
        v->spacingMm = {0.9, 1.1, 2.5};
        v->name = "probe check";
        v->hu.resize(v->voxelCount());
        uint32_t s = 7;
        for (int k = 0; k < v->dims.z; ++k) {
            for (int j = 0; j < v->dims.y; ++j) {
                for (int i = 0; i < v->dims.x; ++i) {
                    s = s * 1664525u + 1013904223u;
                    const int noise = static_cast<int>((s >> 8) % 81u) - 40;
                    const double r = std::hypot(i - 11.5, j - 9.5, (k - 5.5) * 2.5);
                    const double structure = r < 6 ? 900 - 100 * r : -800 + 20 * r;
                    v->hu[v->index(i, j, k)] = static_cast<int16_t>(structure + noise);
                }
            }
        }
        return v;
    }();
    return volume;
}

std::vector<ProbeView> probeCheckViews() {
    View base = View::defaults();
    base.image = {64, 48, 8};
    base.window = {0, 1200};
    base.slab.thicknessMm = 20;
    base.slab.samplesPerSlice = 3;
    base.stereo.parallaxDeg = 4;
    std::vector<ProbeView> views;
    views.push_back({"mip straight", base});
    View v = base;
    v.rotation = {20, 30};
    v.image.bits = 16;
    views.push_back({"mip rotated (20, 30) 16 bits", v});
    v = base;
    v.mode = ProjectionMode::Mean;
    v.rotation = {-15, 40};
    v.depthFalloffPerMm = 0.08;
    v.zoom = 1.6;
    v.panMm = {3, -2};
    views.push_back({"mean rotated (-15, 40) with falloff, zoomed", v});
    v = base;
    v.mode = ProjectionMode::MinIp;
    v.rotation = {90, 0};
    v.slab.thicknessMm = 12;
    views.push_back({"minip rotated (90, 0)", v});
    return views;
}

std::shared_ptr<const volume::Volume> probeTimingVolume() {
    // The chest phantom's anatomy on a coarser grid: what a slab of a real chest holds, at a quarter
    // of the pixels; 16 slices are enough for the 15-plane slab (5 slices) and its rotation.
    static const std::shared_ptr<const volume::Volume> volume = [] {
        volume::PhantomOptions options;
        options.dims = {256, 256, 16};
        options.spacingMm = {1.4, 1.4, 2.5};
        auto v = std::make_shared<volume::Volume>(volume::makeChestPhantom(options));
        v->name = "probe";
        return v;
    }();
    return volume;
}

std::vector<ProbeView> probeTimingViews() {
    View v = View::defaults();
    v.image = {256, 256, 8};
    v.mode = ProjectionMode::Mip;
    v.window = {-600, 1500};
    v.slab.samplesPerSlice = 3;
    v.slab.thicknessMm = 15 * 2.5 / 3;  // 15 planes
    v.stereo.parallaxDeg = 1;
    std::vector<ProbeView> views;
    views.push_back({"straight", v});
    v.rotation = {20, 30};
    views.push_back({"rotated", v});
    return views;
}

std::string compareWithReference(const StereoPair& pair, const StereoPair& reference) {
    std::string left = eyeProblem(pair.left, reference.left, "left");
    std::string right = eyeProblem(pair.right, reference.right, "right");
    return left.empty() ? right : right.empty() ? left : left + "; " + right;
}

proto::Result<ProbeChoice> probeBackends(const std::vector<ProbeCandidate>& candidates,
                                         const ProbeConfig& config) {
    const std::function<Nanoseconds()> clock = config.clock ? config.clock : [] {
        return std::chrono::duration_cast<Nanoseconds>(std::chrono::steady_clock::now().time_since_epoch());
    };
    const Nanoseconds start = clock();

    // The reference's pairs, once for every candidate.
    const std::vector<ProbeView> checkViews = probeCheckViews();
    std::vector<StereoPair> reference;
    {
        ReferenceRenderer oracle;
        auto id = oracle.addVolume(probeCheckVolume());
        if (!id) {
            return makeError(ErrorCode::Internal, "probe: reference: " + id.error().message);
        }
        for (const ProbeView& v : checkViews) {
            auto pair = oracle.render(*id, v.view, {});
            if (!pair) {
                return makeError(ErrorCode::Internal,
                                 "probe: reference at " + v.what + ": " + pair.error().message);
            }
            reference.push_back(std::move(*pair));
        }
    }

    ProbeChoice choice;
    std::optional<std::size_t> best;
    for (const ProbeCandidate& candidate : candidates) {
        ProbeOutcome outcome;
        outcome.backend = candidate.backend;
        std::unique_ptr<Renderer> renderer;
        try {
            auto made =
                candidate.make
                    ? candidate.make()
                    : proto::Result<std::unique_ptr<Renderer>>(makeError(ErrorCode::Internal, "no factory"));
            if (!made) {
                outcome.problem = made.error().message;
            } else {
                renderer = std::move(*made);
                outcome.started = true;
                outcome.renderer = renderer->name();
                outcome.problem = check(*renderer, checkViews, reference);
                outcome.correct = outcome.problem.empty();
                if (outcome.correct && !time(*renderer, config, clock, outcome)) {
                    renderer.reset();
                }
            }
        } catch (const std::exception& e) {
            outcome.problem = describe(e);
            outcome.correct = false;
        }
        const bool usable = renderer && outcome.correct && outcome.problem.empty();
        if (usable && (!best || outcome.score() < choice.outcomes[*best].score())) {
            best = choice.outcomes.size();
            choice.renderer = std::move(renderer);  // the previous best, if any, is destroyed here
            choice.backend = candidate.backend;
        }
        choice.outcomes.push_back(std::move(outcome));
    }

    std::string each;
    for (const ProbeOutcome& o : choice.outcomes) {
        each += (each.empty() ? "" : "; ") + outcomeText(o);
    }
    if (!best) {
        return makeError(ErrorCode::BackendError,
                         "auto: no backend passed" +
                             std::string(candidates.empty() ? " (none to probe)" : "") +
                             (each.empty() ? "" : ": " + each));
    }
    // A copy: a reference into the temporary vector dangled (ASan: heap-use-after-free).
    const std::vector<ProbeView> timingViews = probeTimingViews();
    const ProbeView& timed = timingViews.front();
    choice.summary = "auto: chose " + choice.backend + " (" + choice.outcomes[*best].renderer + "); " + each +
                     "; probe: " + std::to_string(timed.view.image.width) + "x" +
                     std::to_string(timed.view.image.height) + " stereo mip, " +
                     std::to_string(proto::slabPlanes(timed.view, probeTimingVolume()->shape()).count) +
                     " planes, median of up to " + std::to_string(std::max(1, config.timedPairs)) +
                     ", took " + format("%.2f", milliseconds(clock() - start) * 1e-3) + " s";
    return choice;
}

}  // namespace slabcast::render
