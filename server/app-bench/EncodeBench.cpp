// slabcast-bench encode: each pair encoding's size and speed on rendered pairs (8 and 16 bits, a
// straight and a rotated view), the protocol's encodings beside lossless candidates for the final
// pair (zstd at other levels, JPEG-LS); the measurement behind slabcast-server's default encodings
// (EncodeBench.md). Every lossless row is decoded and compared with the render: a row that does not
// give back every pixel fails the run.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "BenchCommands.hpp"
#include "BenchRenderers.hpp"
#include "EncodeCandidates.hpp"
#include "render/Backends.hpp"
#include "render/RendererFactory.hpp"
#include "slabcast/proto/ViewCodec.hpp"
#include "volume/VolumeLoader.hpp"

namespace slabcast::bench {

namespace {

using Clock = std::chrono::steady_clock;

// Slow settings (zstd 19 takes a good part of a second an eye) stop repeating after this much time.
constexpr double ROW_BUDGET_MS = 1500;

// The median over up to `repeat` runs of fn, in ms: the median, because this machine's other work
// adds long outliers.
template <class Fn>
double medianMs(int repeat, Fn&& fn) {
    std::vector<double> times;
    double total = 0;
    for (int i = 0; i < repeat && (i == 0 || total < ROW_BUDGET_MS); ++i) {
        const auto t0 = Clock::now();
        fn();
        times.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        total += times.back();
    }
    std::nth_element(times.begin(), times.begin() + static_cast<std::ptrdiff_t>(times.size() / 2),
                     times.end());
    return times[times.size() / 2];
}

struct Case {
    std::string view;  // "straight" or "rotated"
    int bits = 8;
    const payload::StereoPair* pair = nullptr;
};

// One candidate on one rendered pair: a table row and its JSON, or an error when a lossless
// candidate does not round-trip (or any candidate fails to encode or decode).
proto::Result<nlohmann::json> measure(EncodeCandidate& candidate, const Case& c, int repeat) {
    const payload::GreyImage& left = c.pair->left;
    const payload::GreyImage& right = c.pair->right;
    auto l = candidate.encode(left);
    auto r = candidate.encode(right);
    if (!l || !r) {
        return (l ? r.error() : l.error());
    }
    bool exact = true;
    for (const auto* eye : {&l, &r}) {
        const payload::GreyImage& source = eye == &l ? left : right;
        auto back = candidate.decode(**eye, source);
        if (!back) {
            return back.error();
        }
        exact = exact && back->width == source.width && back->height == source.height &&
                back->pixels == source.pixels;
    }
    const std::string label =
        candidate.encoding + (candidate.level ? " " + std::to_string(candidate.level) : "");
    if (candidate.lossless && !exact) {
        return proto::makeError(proto::ErrorCode::Internal, label + " at " + std::to_string(c.bits) +
                                                                " bits (" + c.view +
                                                                ") did not give back the rendered image");
    }
    const double encMs = medianMs(repeat, [&] {
        auto a = candidate.encode(left);
        auto b = candidate.encode(right);
    });
    const double decMs = medianMs(repeat, [&] { auto d = candidate.decode(*l, left); });
    const double bytes = static_cast<double>(l->size() + r->size()) / 2;
    const double rawBytes = static_cast<double>(left.pixels.size()) * (c.bits / 8);
    std::printf("%-8s %-4d %-14s %10.0f %7.2f %8.2f %8.2f %s\n", c.view.c_str(), c.bits, label.c_str(), bytes,
                rawBytes / bytes, encMs, decMs, exact ? "yes" : "no");
    return nlohmann::json{{"view", c.view},
                          {"bits", c.bits},
                          {"encoding", candidate.encoding},
                          {"level", candidate.level},
                          {"bytes_per_eye", bytes},
                          {"ratio", rawBytes / bytes},
                          {"encode_ms_per_pair", encMs},
                          {"decode_ms_per_eye", decMs},
                          {"lossless", exact}};
}

}  // namespace

int runEncode(const EncodeOptions& options) {
    auto loaded = loadWithRenderer(options.volume, options.backend);
    if (!loaded) {
        return 1;
    }
    render::Renderer& renderer = *loaded->renderer;
    const int id = loaded->volumeId;
    // Render every case first, so that the rows time the encoders alone.
    std::vector<payload::StereoPair> pairs;
    std::vector<Case> cases;
    for (const char* name : {"straight", "rotated"}) {
        for (int bits : {8, 16}) {
            proto::View view = proto::View::defaults();
            for (const std::string* patch : {&options.view, name[0] == 'r' ? &options.rotated : nullptr}) {
                if (patch == nullptr) {
                    continue;
                }
                if (auto r = proto::applyViewPatchText(view, *patch); !r) {
                    std::fprintf(stderr, "%s\n", r.error().message.c_str());
                    return 2;
                }
            }
            view.image.bits = bits;
            auto pair = renderer.render(id, view, render::RenderOptions{});
            if (!pair) {
                std::fprintf(stderr, "%s\n", pair.error().message.c_str());
                return 1;
            }
            pairs.push_back(std::move(pair.value()));
            cases.push_back({name, bits, nullptr});
        }
    }
    for (std::size_t i = 0; i < cases.size(); ++i) {
        cases[i].pair = &pairs[i];
    }
    std::vector<EncodeCandidate> candidates = encodeCandidates(options.zstdLevels, {70, 85, 95});
    nlohmann::json results = nlohmann::json::array();
    std::printf("%-8s %-4s %-14s %10s %7s %8s %8s %s\n", "view", "bits", "encoding", "bytes/eye", "ratio",
                "enc ms", "dec ms", "lossless");
    for (const Case& c : cases) {
        for (EncodeCandidate& candidate : candidates) {
            auto row = measure(candidate, c, options.repeat);
            if (!row) {
                std::fprintf(stderr, "%s\n", row.error().message.c_str());
                return 1;
            }
            results.push_back(std::move(row.value()));
        }
    }
    std::printf("%s\n", results.dump().c_str());
    return 0;
}

}  // namespace slabcast::bench
