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

// What each sub-command does per --backend: the renderer with `volume` resident (its id in
// `volumeId`). A label that names no backend or knob is bad input: `exitCode` 2, the message on
// stderr. A renderer that cannot be made here, or cannot hold the volume, is skipped with a "#"
// line on stdout: no value, exitCode 0.
struct ReadyRenderer {
    std::optional<BenchRenderer> made;
    int volumeId = 0;
    int exitCode = 0;
};
ReadyRenderer readyRenderer(const std::string& command, const std::string& label, const std::string& glApi,
                            const std::shared_ptr<const volume::Volume>& volume);

}  // namespace slabcast::bench
