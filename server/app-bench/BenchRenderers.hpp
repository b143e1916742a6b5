#pragma once
// The renderers slabcast-bench compares: a backend with one of its construction-time quality knobs
// (render/RendererFactory.hpp RendererTuning: the volume filter and the texture precision), by one
// label such as "gl", "gl/nearest", "gl/half", "gl/u8_windowed", "cpu". The label's first part is the
// backend; the rest are tuning values.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/RendererFactory.hpp"
#include "volume/Volume.hpp"

namespace slabcast::bench {

struct BenchRenderer {
    std::string label;    // as asked, e.g. "gl/nearest"
    std::string backend;  // "gl", "cpu"
    render::RendererTuning tuning;
    std::unique_ptr<render::Renderer> renderer;
};

// Every label the quality bench measures by default: each backend's accurate renderer and its knob
// variants.
std::vector<std::string> defaultQualityLabels();
// The backends alone ("gl", "cpu"), for the paper and scale benches.
std::vector<std::string> defaultBackendLabels();

proto::Result<BenchRenderer> makeBenchRenderer(const std::string& label, const std::string& glApi,
                                               const std::function<void(const std::string&)>& log);

// The loop each sub-command runs over its --backend labels: `each` gets every label's renderer in
// turn, with `volume` resident (its id in `volumeId`). A label that names no backend or knob is bad
// input: the message on stderr and exit code 2. A renderer that cannot be made here, or cannot hold
// the volume, is skipped with a "#" line on stdout; when every label is skipped that is exit code 1.
// The first non-zero exit code, that 2 or one that `each` returns, ends the loop and is returned.
using EachRenderer = std::function<int(const std::string& label, BenchRenderer& made, int volumeId)>;
int forEachReadyRenderer(const std::string& command, const std::vector<std::string>& labels,
                         const std::string& glApi, const std::shared_ptr<const volume::Volume>& volume,
                         const EachRenderer& each);

// For the sub-commands that take one volume and one backend (encode, video): the volume loaded and a
// renderer of `backend` holding it, as volumeId; nothing, with the reason on stderr, where either
// fails.
struct LoadedRenderer {
    std::shared_ptr<const volume::Volume> volume;
    std::unique_ptr<render::Renderer> renderer;
    int volumeId = -1;
};
std::optional<LoadedRenderer> loadWithRenderer(const std::string& source, const std::string& backend);

}  // namespace slabcast::bench
