#include "BenchRenderers.hpp"

#include <cstdio>

#include "render/Backends.hpp"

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

ReadyRenderer readyRenderer(const std::string& command, const std::string& label, const std::string& glApi,
                            const std::shared_ptr<const volume::Volume>& volume) {
    ReadyRenderer out;
    auto made =
        makeBenchRenderer(label, glApi, [](const std::string& s) { std::printf("# %s\n", s.c_str()); });
    if (!made && made.error().code == proto::ErrorCode::OutOfRange) {
        std::fprintf(stderr, "slabcast-bench %s: %s\n", command.c_str(), made.error().message.c_str());
        out.exitCode = 2;  // a misspelt --backend
        return out;
    }
    if (!made) {
        std::printf("# %s: skipped: %s\n", label.c_str(), made.error().message.c_str());
        return out;
    }
    auto id = made->renderer->addVolume(volume);
    if (!id) {
        std::printf("# %s: skipped: %s\n", label.c_str(), id.error().message.c_str());
        return out;
    }
    out.volumeId = *id;
    out.made = std::move(*made);
    return out;
}

}  // namespace slabcast::bench
