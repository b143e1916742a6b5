#pragma once
// The renderer backends by name: the one list that the factory (RendererFactory.hpp), its error
// messages, the CLIs' --backend choices and help, and the auto probe (BackendProbe.hpp) all read. A
// new backend adds a line here (and its branch in the factory, which refuses a listed name it cannot
// make). The same for the GL context APIs that --gl takes. Constants only; any thread may read them.

#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace slabcast::render {

struct BackendSpec {
    std::string_view name;
    std::string_view description;  // one line, for --help
    bool probed;                   // a candidate of "auto"
};

inline constexpr std::string_view AUTO_BACKEND = "auto";

inline constexpr std::array<BackendSpec, 4> BACKENDS = {{
    {AUTO_BACKEND, "the fastest of the probed backends that passes a check against the reference at start-up",
     false},
    {"gl", "OpenGL on a GPU or Mesa's llvmpipe: EGL, else OSMesa (--gl)", true},
    {"cpu", "SIMD ray casting on the host's cores (Highway, oneTBB), for servers without a GPU", true},
    {"reference", "the float64 oracle the others are tested against: exact and slow", false},
}};

inline constexpr std::array<BackendSpec, 3> GL_APIS = {{
    {"auto", "EGL, then OSMesa when EGL fails", false},
    {"egl", "EGL: the device platform (a GPU), then surfaceless", false},
    {"osmesa", "Mesa's off-screen GL (llvmpipe)", false},
}};

// A renderer's construction-time quality knobs (RendererFactory.hpp RendererTuning; messages.json
// "renderer_options" names the same values). Fixed per renderer, not per pair: each value is its own
// resident copy of the volume or its own shader variant.
// The choices are messages.json "renderer_options" (BackendsMatchSchemaTest holds them to it); this
// table adds each one's help line.
inline constexpr std::array<BackendSpec, 4> FILTERS = {{
    {"auto", "gl: hardware on Mesa's software rasterizers, exact on GPUs; cpu: exact", false},
    {"hardware", "gl: the texture unit's trilinear filter (GPUs quantise its weights to 8 bits)", false},
    {"exact", "trilinear with float32 weights, as the reference (gl: 8 texel fetches in the shader)", false},
    {"nearest", "gl: the nearest voxel, no interpolation", false},
}};

inline constexpr std::array<BackendSpec, 3> PRECISIONS = {{
    {"unorm16", "16-bit: every CT value exact (gl: GL_R16 unorm; cpu: the int16 voxels in place)", false},
    {"half", "gl: GL_R16F half floats of HU (11 significant bits)", false},
    {"u8_windowed", "gl: GL_R8 of the windowed display value; a window change re-windows the volume", false},
}};

template <std::size_t N>
std::vector<std::string> specNames(const std::array<BackendSpec, N>& specs) {
    std::vector<std::string> names;
    for (const BackendSpec& s : specs) {
        names.emplace_back(s.name);
    }
    return names;
}

template <std::size_t N>
bool hasSpec(const std::array<BackendSpec, N>& specs, std::string_view name) {
    for (const BackendSpec& s : specs) {
        if (s.name == name) {
            return true;
        }
    }
    return false;
}

// "a, b, c or d": the names, for error messages.
template <std::size_t N>
std::string specList(const std::array<BackendSpec, N>& specs, std::string_view separator = ", ",
                     std::string_view last = " or ") {
    std::string out;
    for (std::size_t i = 0; i < N; ++i) {
        out += i == 0 ? "" : i + 1 == N ? last : separator;
        out += specs[i].name;
    }
    return out;
}

// One line a spec, "  name: description", for --help.
template <std::size_t N>
std::string specHelp(const std::array<BackendSpec, N>& specs) {
    std::string out;
    for (const BackendSpec& s : specs) {
        out += "\n  ";
        out += s.name;
        out += ": ";
        out += s.description;
    }
    return out;
}

inline std::vector<std::string> backendNames() {
    return specNames(BACKENDS);
}
inline bool isBackend(std::string_view name) {
    return hasSpec(BACKENDS, name);
}
inline std::vector<std::string> glApiNames() {
    return specNames(GL_APIS);
}

}  // namespace slabcast::render
