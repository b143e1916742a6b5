#pragma once
// The renderers slabcast-bench compares: a backend with one of its construction-time quality knobs
// (render/RendererFactory.hpp RendererTuning: the volume filter and the texture precision), by one
// label such as "gl", "gl/nearest", "gl/half", "gl/u8_windowed", "cpu". The label's first part is the
// backend; the rest are tuning values.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "render/RendererFactory.hpp"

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

}  // namespace slabcast::bench
