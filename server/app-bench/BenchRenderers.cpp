#include "BenchRenderers.hpp"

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

}  // namespace slabcast::bench
