// slabcast-encode-bench: measures each pair encoding on a rendered pair of the phantom (size and time),
// which is how slabcast-server's default encodings were chosen (server/encode/README.md).
// Usage: slabcast-encode-bench [--volume phantom] [--backend NAME (render/Backends.hpp)] [--view JSON]
//        [--repeat 20]

#include <chrono>
#include <cstdio>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "render/Backends.hpp"
#include "render/RendererFactory.hpp"
#include "slabcast/payload/ImageDecoder.hpp"
#include "slabcast/payload/ImageEncoder.hpp"
#include "slabcast/proto/ViewCodec.hpp"
#include "volume/VolumeLoader.hpp"

int main(int argc, char** argv) {
    using namespace slabcast;
    CLI::App app{"slabcast-encode-bench: size and speed of each pair encoding"};
    std::string volumeSource = "phantom", backend{render::AUTO_BACKEND}, viewText = "{}";
    int repeat = 20;
    app.add_option("--volume", volumeSource, "Volume");
    app.add_option("--backend", backend, "Renderer:" + render::specHelp(render::BACKENDS))
        ->check(CLI::IsMember(render::backendNames()))
        ->capture_default_str();
    app.add_option("--view", viewText, "Partial view JSON");
    app.add_option("--repeat", repeat, "Encodings timed per case")->check(CLI::Range(1, 10000));
    CLI11_PARSE(app, argc, argv);
    auto volume = volume::loadVolume(volumeSource);
    if (!volume) {
        std::fprintf(stderr, "%s\n", volume.error().message.c_str());
        return 1;
    }
    auto renderer = render::makeRenderer(backend, "auto");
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
        if (auto r = proto::applyViewPatchText(view, viewText); !r) {
            std::fprintf(stderr, "%s\n", r.error().message.c_str());
            return 2;
        }
        view.image.bits = bits;
        auto pair = renderer.value()->render(id, view, render::RenderOptions{});
        if (!pair) {
            std::fprintf(stderr, "%s\n", pair.error().message.c_str());
            return 1;
        }
        payload::ImageEncoder encoder;
        const double rawBytes = static_cast<double>(pair->left.pixels.size()) * (bits / 8);
        for (int e = 0; e < proto::ENCODING_COUNT; ++e) {
            const auto encoding = static_cast<proto::Encoding>(e);
            for (int quality :
                 encoding == proto::Encoding::Jpeg ? std::vector<int>{70, 85, 95} : std::vector<int>{0}) {
                std::size_t size = 0;
                const auto t0 = std::chrono::steady_clock::now();
                for (int i = 0; i < repeat; ++i) {
                    auto l = encoder.encode(pair->left, encoding, quality);
                    auto r = encoder.encode(pair->right, encoding, quality);
                    size = l->bytes.size();
                }
                const double encMs =
                    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() /
                    repeat;
                auto once = encoder.encode(pair->left, encoding, quality);
                const auto t1 = std::chrono::steady_clock::now();
                for (int i = 0; i < repeat; ++i) {
                    auto d = payload::ImageDecoder::decode(once->bytes, encoding, pair->left.width,
                                                           pair->left.height, once->bits);
                }
                const double decMs =
                    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count() /
                    repeat;
                std::printf("%-6d %-4d %-11s %10zu %8.2f %10.2f %10.2f\n", bits, quality,
                            std::string(proto::encodingName(encoding)).c_str(), size,
                            rawBytes / static_cast<double>(size), encMs, decMs);
                results.push_back({{"bits", bits},
                                   {"encoding", proto::encodingName(encoding)},
                                   {"quality", quality},
                                   {"bytes_per_eye", size},
                                   {"ratio", rawBytes / static_cast<double>(size)},
                                   {"encode_ms_per_pair", encMs},
                                   {"decode_ms_per_eye", decMs}});
            }
        }
    }
    std::printf("%s\n", results.dump().c_str());
    return 0;
}
