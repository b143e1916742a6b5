// slabcast-bench video: the h264 stream's settings as rows (x264 preset, bitrate, the pair side by
// side in one stream or as two streams), and with --codecs vp9 VP9 rows beside them (libvpx realtime
// at each cpu-used, side by side, the same bitrates), on a rotation drag rendered at the accurate setting:
// bytes a pair, the bitrate at 30 pairs/s, encode and decode ms a pair, and the mean error of what a client
// decodes against the accurate render (every frame) and against the float64 reference (every
// --reference-every-th frame). The measurement behind SessionVideo's defaults (EncodeBench.md).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "BenchCommands.hpp"
#include "BenchRenderers.hpp"
#include "VideoDrag.hpp"
#include "render/ReferenceRenderer.hpp"
#include "render/RendererFactory.hpp"
#include "slabcast/proto/ViewCodec.hpp"
#include "volume/VolumeLoader.hpp"

namespace slabcast::bench {

namespace {

double meanAbs(const payload::GreyImage& a, const payload::GreyImage& b) {
    double sum = 0;
    for (std::size_t i = 0; i < a.pixels.size(); ++i) {
        sum += std::abs(static_cast<int>(a.pixels[i]) - static_cast<int>(b.pixels[i]));
    }
    return sum / static_cast<double>(a.pixels.size());
}

double squared(const payload::GreyImage& a, const payload::GreyImage& b) {
    double sum = 0;
    for (std::size_t i = 0; i < a.pixels.size(); ++i) {
        const double d = static_cast<double>(a.pixels[i]) - static_cast<double>(b.pixels[i]);
        sum += d * d;
    }
    return sum / static_cast<double>(a.pixels.size());
}

struct Measured {
    VideoStreamed streamed;
    double error = 0, referenceError = 0, mse = 0;
    int referenceFrames = 0;
};

proto::Result<Measured> measure(const VideoRow& row, const std::vector<payload::StereoPair>& frames,
                                const std::vector<std::optional<payload::StereoPair>>& references) {
    Measured m;
    auto streamed = streamDrag(row, frames, [&](std::size_t f, const payload::StereoPair& shown) {
        m.error += (meanAbs(shown.left, frames[f].left) + meanAbs(shown.right, frames[f].right)) / 2;
        m.mse += (squared(shown.left, frames[f].left) + squared(shown.right, frames[f].right)) / 2;
        if (references[f]) {
            m.referenceError +=
                (meanAbs(shown.left, references[f]->left) + meanAbs(shown.right, references[f]->right)) / 2;
            m.referenceFrames++;
        }
    });
    if (!streamed) {
        return streamed.error();
    }
    m.streamed = *streamed;
    const auto n = static_cast<double>(frames.size());
    m.error /= n;
    m.mse /= n;
    m.referenceError /= std::max(1, m.referenceFrames);
    return m;
}

}  // namespace

int runVideo(const VideoBenchOptions& options) {
    auto loaded = loadWithRenderer(options.volume, options.backend);
    if (!loaded) {
        return 1;
    }
    const auto& volume = loaded->volume;
    render::Renderer& renderer = *loaded->renderer;
    const int id = loaded->volumeId;
    render::ReferenceRenderer reference;
    const int referenceId = reference.addVolume(volume).value();
    proto::View view = proto::View::defaults();
    if (auto r = proto::applyViewPatchText(view, options.view); !r) {
        std::fprintf(stderr, "%s\n", r.error().message.c_str());
        return 2;
    }
    // The drag, rendered first so that the rows time the codec alone.
    std::vector<payload::StereoPair> frames;
    std::vector<std::optional<payload::StereoPair>> references;
    const std::vector<proto::View> drag = dragViews(view, options.frames, options.stepDeg);
    for (int f = 0; f < options.frames; ++f) {
        const proto::View& at = drag[static_cast<std::size_t>(f)];
        auto pair = renderer.render(id, at, render::RenderOptions{});
        if (!pair) {
            std::fprintf(stderr, "%s\n", pair.error().message.c_str());
            return 1;
        }
        frames.push_back(std::move(pair.value()));
        references.emplace_back();
        if (options.referenceEvery > 0 && f % options.referenceEvery == options.referenceEvery - 1) {
            auto exact = reference.render(referenceId, at, render::RenderOptions{});
            if (exact) {
                references.back() = std::move(exact.value());
            }
        }
    }
    const auto wants = [&](const char* codec) {
        return std::find(options.codecs.begin(), options.codecs.end(), codec) != options.codecs.end();
    };
    std::vector<VideoRow> rows;
    if (wants("h264")) {
        for (const std::string& preset : options.presets) {
            for (const int kbps : options.bitratesKbps) {
                rows.push_back({preset, kbps, false});
            }
        }
        // The layout's decision: one side-by-side stream against two streams of an eye each, at the
        // same total rate.
        for (const int kbps : options.bitratesKbps) {
            rows.push_back({options.presets.front(), kbps, true});
        }
    }
    if (wants("vp9")) {
        for (const int speed : options.vp9CpuUsed) {
            for (const int kbps : options.bitratesKbps) {
                rows.push_back({"cpu-used " + std::to_string(speed), kbps, false, payload::VideoCodec::Vp9,
                                speed, options.vp9AqMode});
            }
        }
    }
    std::printf("%-6s %-11s %-6s %-12s %10s %10s %10s %8s %8s %8s %8s %8s\n", "codec", "preset", "kbit/s",
                "layout", "bytes/pair", "max bytes", "kbit/s@30", "enc ms", "dec ms", "err", "err f64",
                "PSNR");
    nlohmann::json results = nlohmann::json::array();
    for (const VideoRow& row : rows) {
        auto m = measure(row, frames, references);
        if (!m) {
            std::fprintf(stderr, "%s %s: %s\n", payload::videoCodecName(row.codec), row.preset.c_str(),
                         m.error().message.c_str());
            return 1;
        }
        const double psnr = 10 * std::log10(255.0 * 255.0 / std::max(m->mse, 1e-9));
        const VideoStreamed& v = m->streamed;
        const double kbpsAt30 = v.bytes * 8 * 30 / 1000;
        const char* layout = row.twoStreams ? "two streams" : "side by side";
        const char* codec = payload::videoCodecName(row.codec);
        std::printf("%-6s %-11s %-6d %-12s %10.0f %10.0f %10.0f %8.2f %8.2f %8.2f %8.2f %8.1f\n", codec,
                    row.preset.c_str(), row.kbps, layout, v.bytes, v.maxBytes, kbpsAt30, v.encodeMs,
                    v.decodeMs, m->error, m->referenceError, psnr);
        results.push_back({{"codec", codec},
                           {"preset", row.preset},
                           {"target_kbps", row.kbps},
                           {"layout", layout},
                           {"bytes_per_pair", v.bytes},
                           {"max_bytes", v.maxBytes},
                           {"kbps_at_30", kbpsAt30},
                           {"encode_ms_per_pair", v.encodeMs},
                           {"decode_ms_per_pair", v.decodeMs},
                           {"mean_error_counts", m->error},
                           {"reference_error_counts", m->referenceError},
                           {"psnr_db", psnr}});
    }
    std::printf("%s\n", results.dump().c_str());
    return 0;
}

}  // namespace slabcast::bench
