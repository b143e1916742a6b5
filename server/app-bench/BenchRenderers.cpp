#include "BenchRenderers.hpp"

#include <cstdio>

#include "render/Backends.hpp"
#include "volume/VolumeLoader.hpp"

namespace slabcast::bench {

std::vector<std::string> defaultQualityLabels() {
    return {"cpu", "gl", "gl/exact", "gl/nearest", "gl/half", "gl/u8_windowed"};
}

std::vector<std::string> defaultBackendLabels() {
    return {"cpu", "gl"};
}

proto::Result<BenchRenderer> makeBenchRenderer(const std::string& label, const std::string& glApi,
                                               const std::function<void(const std::string&)>& log) {
    BenchRenderer out;
    out.label = label;
    std::size_t slash = label.find('/');
    out.backend = label.substr(0, slash);
    // Each part after the backend is a filter or a precision name.
    while (slash != std::string::npos) {
        const std::size_t next = label.find('/', slash + 1);
        const std::string part =
            label.substr(slash + 1, next == std::string::npos ? std::string::npos : next - slash - 1);
        if (render::hasSpec(render::FILTERS, part)) {
            out.tuning.filter = part;
        } else if (render::hasSpec(render::PRECISIONS, part)) {
            out.tuning.precision = part;
        } else {
            return proto::makeError(proto::ErrorCode::OutOfRange,
                                    "'" + part + "' in '" + label + "' is neither a filter (" +
                                        render::specList(render::FILTERS) + ") nor a precision (" +
                                        render::specList(render::PRECISIONS) + ")");
        }
        slash = next;
    }
    auto made = render::makeRenderer(out.backend, glApi, log, out.tuning);
    if (!made) {
        return made.error();
    }
    out.renderer = std::move(*made);
    return out;
}

int forEachReadyRenderer(const std::string& command, const std::vector<std::string>& labels,
                         const std::string& glApi, const std::shared_ptr<const volume::Volume>& volume,
                         const EachRenderer& each) {
    int ran = 0;
    for (const std::string& label : labels) {
        auto made =
            makeBenchRenderer(label, glApi, [](const std::string& s) { std::printf("# %s\n", s.c_str()); });
        if (!made && made.error().code == proto::ErrorCode::OutOfRange) {
            std::fprintf(stderr, "slabcast-bench %s: %s\n", command.c_str(), made.error().message.c_str());
            return 2;  // a misspelt --backend
        }
        if (!made) {
            std::printf("# %s: skipped: %s\n", label.c_str(), made.error().message.c_str());
            continue;
        }
        auto id = made->renderer->addVolume(volume);
        if (!id) {
            std::printf("# %s: skipped: %s\n", label.c_str(), id.error().message.c_str());
            continue;
        }
        if (const int failed = each(label, *made, *id); failed != 0) {
            return failed;
        }
        ++ran;
    }
    if (ran == 0) {
        std::fprintf(stderr, "slabcast-bench %s: no renderer could be made\n", command.c_str());
        return 1;
    }
    return 0;
}

std::optional<LoadedRenderer> loadWithRenderer(const std::string& source, const std::string& backend) {
    auto volume = volume::loadVolume(source);
    if (!volume) {
        std::fprintf(stderr, "%s\n", volume.error().message.c_str());
        return std::nullopt;
    }
    auto renderer = render::makeRenderer(backend, "auto");
    if (!renderer) {
        std::fprintf(stderr, "%s\n", renderer.error().message.c_str());
        return std::nullopt;
    }
    auto id = (*renderer)->addVolume(*volume);
    if (!id) {
        std::fprintf(stderr, "%s\n", id.error().message.c_str());
        return std::nullopt;
    }
    return LoadedRenderer{std::move(*volume), std::move(*renderer), *id};
}

}  // namespace slabcast::bench
