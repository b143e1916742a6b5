// slabcast-bench encode: each pair encoding's size and speed on a rendered pair (8 and 16 bits, JPEG at
// three qualities), the measurement behind slabcast-server's default encodings (EncodeBench.md).

#include <chrono>
#include <cstdio>
#include <vector>

#include <nlohmann/json.hpp>

#include "BenchCommands.hpp"
#include "render/Backends.hpp"
#include "render/RendererFactory.hpp"
#include "slabcast/payload/ImageDecoder.hpp"
#include "slabcast/payload/ImageEncoder.hpp"
#include "slabcast/proto/ViewCodec.hpp"
#include "volume/VolumeLoader.hpp"

namespace slabcast::bench {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0, int repeat) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / repeat;
}

// One encoding at one quality of one rendered pair: a table row and its JSON.
nlohmann::json measureEncoding(const render::StereoPair& pair, proto::Encoding encoding, int quality,
                               int bits, int repeat) {
    payload::ImageEncoder encoder;
    const double rawBytes = static_cast<double>(pair.left.pixels.size()) * (bits / 8);
    std::size_t size = 0;
    const auto t0 = Clock::now();
    for (int i = 0; i < repeat; ++i) {
        auto l = encoder.encode(pair.left, encoding, quality);
        auto r = encoder.encode(pair.right, encoding, quality);
        size = l->bytes.size();
    }
    const double encMs = msSince(t0, repeat);
    auto once = encoder.encode(pair.left, encoding, quality);
    const auto t1 = Clock::now();
    for (int i = 0; i < repeat; ++i) {
        auto d = payload::ImageDecoder::decode(once->bytes, encoding, pair.left.width, pair.left.height,
                                               once->bits);
    }
    const double decMs = msSince(t1, repeat);
    const std::string name(proto::encodingName(encoding));
    std::printf("%-6d %-4d %-11s %10zu %8.2f %10.2f %10.2f\n", bits, quality, name.c_str(), size,
                rawBytes / static_cast<double>(size), encMs, decMs);
    return {{"bits", bits},
            {"encoding", name},
            {"quality", quality},
            {"bytes_per_eye", size},
            {"ratio", rawBytes / static_cast<double>(size)},
            {"encode_ms_per_pair", encMs},
            {"decode_ms_per_eye", decMs}};
}

}  // namespace

int runEncode(const EncodeOptions& options) {
    auto volume = volume::loadVolume(options.volume);
    if (!volume) {
        std::fprintf(stderr, "%s\n", volume.error().message.c_str());
        return 1;
    }
    auto renderer = render::makeRenderer(options.backend, "auto");
    if (!renderer) {
        std::fprintf(stderr, "%s\n", renderer.error().message.c_str());
        return 1;
    }
    const int id = renderer.value()->addVolume(volume.value()).value();
    nlohmann::json results = nlohmann::json::array();
    std::printf("%-6s %-4s %-11s %10s %8s %10s %10s\n", "bits", "q", "encoding", "bytes/eye", "ratio",
                "enc ms/pair", "dec ms/eye");
    for (int bits : {8, 16}) {
        proto::View view = proto::View::defaults();
        if (auto r = proto::applyViewPatchText(view, options.view); !r) {
            std::fprintf(stderr, "%s\n", r.error().message.c_str());
            return 2;
        }
        view.image.bits = bits;
        auto pair = renderer.value()->render(id, view, render::RenderOptions{});
        if (!pair) {
            std::fprintf(stderr, "%s\n", pair.error().message.c_str());
            return 1;
        }
        for (int e = 0; e < proto::ENCODING_COUNT; ++e) {
            const auto encoding = static_cast<proto::Encoding>(e);
            for (int quality :
                 encoding == proto::Encoding::Jpeg ? std::vector<int>{70, 85, 95} : std::vector<int>{0}) {
                results.push_back(measureEncoding(pair.value(), encoding, quality, bits, options.repeat));
            }
        }
    }
    std::printf("%s\n", results.dump().c_str());
    return 0;
}

}  // namespace slabcast::bench
