// slabcast-accuracy-bench: a renderer (GL: R16 texture, hardware trilinear, float32 geometry; or the
// CPU renderer: int16 voxels, float32 trilinear and geometry) against the float64 ReferenceRenderer, on
// CT-like volumes: the phantom and the real DICOM test files (when tests/data has them). For lung
// (-600/1500), bone (400/1800) and a narrow window (40/80), N = 9 and 45 planes, with and without rotation (x
// 20, y 30 deg), mip, minip and mean, 8 bits: the largest difference in counts and the share of pixels off by
// more than one count, both eyes. The bar: >= 99.9% of pixels within one count at the lung and bone windows.
//
// Usage: slabcast-accuracy-bench [--backend gl|cpu] [--gl auto|egl|osmesa] [--size 512] [--volume SOURCE]...
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <vector>

#include "BenchCommon.hpp"
#include "render/ReferenceRenderer.hpp"
#include "render/RendererFactory.hpp"
#include "volume/VolumeLoader.hpp"

using namespace slabcast;
using proto::ProjectionMode;

int main(int argc, char** argv) {
    const std::string api = bench::argValue(argc, argv, "--gl", "auto");
    const std::string backend = bench::argValue(argc, argv, "--backend", "gl");
    const int size = std::max(1, std::atoi(bench::argValue(argc, argv, "--size", "512")));
    std::vector<std::string> sources;
    for (int i = 1; i + 1 < argc; ++i) {
        if (std::string(argv[i]) == "--volume") {
            sources.emplace_back(argv[i + 1]);
        }
    }
    if (sources.empty()) {
        sources.emplace_back("phantom");
        const std::string data = SLABCAST_TEST_DATA_DIR "/pydicom/test_files";
        for (const char* rel : {"/dicomdirtests/98892001/CT5N", "/CT_small.dcm"}) {
            if (std::filesystem::exists(data + rel)) {
                sources.push_back(data + rel);
            } else {
                std::printf("# %s%s not there (run tests/support/fetch-test-data.sh tests/data)\n",
                            data.c_str(), rel);
            }
        }
    }
    auto gl =
        render::makeRenderer(backend, api, [](const std::string& s) { std::printf("# %s\n", s.c_str()); });
    if (!gl) {
        std::fprintf(stderr, "slabcast-accuracy-bench: %s\n", gl.error().message.c_str());
        return 2;
    }
    render::ReferenceRenderer ref;
    std::printf("# %s vs reference; %dx%d per eye, stereo, 8 bits\n", (*gl)->name().c_str(), size, size);
    std::printf("%-12s %-7s %4s %-4s %-5s %9s %12s\n", "volume", "window", "N", "rot", "mode", "max",
                "share>1");

    struct Window {
        const char* name;
        double level, width;
    };
    const Window windows[] = {{"lung", -600, 1500}, {"bone", 400, 1800}, {"narrow", 40, 80}};
    for (const std::string& source : sources) {
        auto vol = volume::loadVolume(source);
        if (!vol) {
            std::printf("# %s: %s\n", source.c_str(), vol.error().message.c_str());
            continue;
        }
        auto idGl = (*gl)->addVolume(*vol);
        auto idRef = ref.addVolume(*vol);
        if (!idGl || !idRef) {
            std::printf("# %s: %s\n", source.c_str(), (!idGl ? idGl.error() : idRef.error()).message.c_str());
            continue;
        }
        const volume::Volume& v = **vol;
        const std::string label = std::filesystem::path(source).filename().string();
        std::printf("# %s: %dx%dx%d, %.3fx%.3fx%.3f mm\n", label.c_str(), v.dims.x, v.dims.y, v.dims.z,
                    v.spacingMm.x, v.spacingMm.y, v.spacingMm.z);
        for (const Window& w : windows) {
            for (int n : {9, 45}) {
                for (bool rotated : {false, true}) {
                    for (ProjectionMode mode :
                         {ProjectionMode::Mip, ProjectionMode::MinIp, ProjectionMode::Mean}) {
                        proto::View view = bench::slabView(v, n, rotated, mode);
                        view.image.width = view.image.height = size;
                        view.window = {w.level, w.width};
                        auto a = (*gl)->render(*idGl, view, {.useProjectionCache = false});
                        auto b = ref.render(*idRef, view, {});
                        if (!a || !b) {
                            std::printf("# render: %s\n", (!a ? a.error() : b.error()).message.c_str());
                            return 1;
                        }
                        int worst = 0;
                        std::size_t over = 0, total = 0;
                        for (int e = 0; e < 2; ++e) {
                            const auto& pa = e == 0 ? a->left.pixels : a->right.pixels;
                            const auto& pb = e == 0 ? b->left.pixels : b->right.pixels;
                            for (std::size_t i = 0; i < pa.size(); ++i) {
                                const int d = std::abs(int(pa[i]) - int(pb[i]));
                                worst = std::max(worst, d);
                                over += d > 1 ? 1 : 0;
                            }
                            total += pa.size();
                        }
                        std::printf("%-12s %-7s %4d %-4s %-5s %9d %11.4f%%\n", label.substr(0, 12).c_str(),
                                    w.name, n, rotated ? "yes" : "no",
                                    std::string(proto::projectionModeName(mode)).c_str(), worst,
                                    100.0 * double(over) / double(total));
                        std::fflush(stdout);
                    }
                }
            }
        }
    }
    return 0;
}
