#include "volume/PhantomSpec.hpp"

#include <charconv>
#include <cstdint>
#include <string_view>

namespace slabcast::volume {

namespace {

constexpr std::string_view PREFIX = "phantom";
// 2^30 voxels is 2 GiB of int16: more than any renderer here can hold comfortably.
constexpr std::uint64_t MAX_PHANTOM_VOXELS = std::uint64_t{1} << 30;

template <class T>
bool parseWhole(std::string_view text, T& out) {
    if (text.empty() || text.front() == '+' || text.front() == '-') {
        return false;
    }
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
    return ec == std::errc() && end == text.data() + text.size();
}

proto::Error badSpec(const std::string& source, const std::string& why) {
    return proto::makeError(proto::ErrorCode::BadField,
                            "'" + source + "': " + why +
                                " (expected phantom, phantom:NXxNYxNZ, phantom:NXxNYxNZ:SEED or "
                                "phantom:NXxNYxNZ:SEED:NOISE with NOISE white, kernel or none, e.g. "
                                "phantom:256x256x64:7 or phantom:512x512x100:1:kernel)");
}

}  // namespace

bool isPhantomSource(const std::string& source) {
    return source == PREFIX || source.rfind(std::string(PREFIX) + ":", 0) == 0;
}

proto::Result<PhantomOptions> parsePhantomSpec(const std::string& source) {
    PhantomOptions options;
    if (source == PREFIX) {
        return options;
    }
    if (!isPhantomSource(source)) {
        return badSpec(source, "not a phantom spec");
    }
    std::string_view rest = std::string_view(source).substr(PREFIX.size() + 1);
    std::string_view dimsText = rest;
    if (const auto colon = rest.find(':'); colon != std::string_view::npos) {
        dimsText = rest.substr(0, colon);
        std::string_view seedText = rest.substr(colon + 1);
        if (const auto second = seedText.find(':'); second != std::string_view::npos) {
            const std::string_view noiseText = seedText.substr(second + 1);
            seedText = seedText.substr(0, second);
            if (noiseText == "white") {
                options.noise = PhantomNoise::White;
            } else if (noiseText == "kernel") {
                options.noise = PhantomNoise::Kernel;
            } else if (noiseText == "none") {
                options.noiseHu = 0;
            } else {
                return badSpec(source,
                               "the noise '" + std::string(noiseText) + "' is not white, kernel or none");
            }
        }
        if (!parseWhole(seedText, options.seed)) {
            return badSpec(source, "the seed '" + std::string(seedText) +
                                       "' is not a decimal number in [0, 4294967295]");
        }
    }
    std::uint64_t voxels = 1;
    for (int a = 0; a < 3; ++a) {
        const auto x = dimsText.find('x');
        const std::string_view part = a < 2 ? dimsText.substr(0, x) : dimsText;
        if ((a < 2 && x == std::string_view::npos) || (a == 2 && part.find('x') != std::string_view::npos)) {
            return badSpec(source, "the size must be three numbers joined by 'x'");
        }
        int n = 0;
        if (!parseWhole(part, n)) {
            return badSpec(source, "the size '" + std::string(part) + "' is not a whole number");
        }
        if (n < 1 || n > MAX_PHANTOM_DIM) {
            return proto::makeError(proto::ErrorCode::OutOfRange, "'" + source + "': size " +
                                                                      std::to_string(n) + " is outside [1, " +
                                                                      std::to_string(MAX_PHANTOM_DIM) + "]");
        }
        options.dims[a] = n;
        voxels *= static_cast<std::uint64_t>(n);
        if (a < 2) {
            dimsText.remove_prefix(x + 1);
        }
    }
    if (voxels > MAX_PHANTOM_VOXELS) {
        return proto::makeError(proto::ErrorCode::TooLarge, "'" + source + "': " + std::to_string(voxels) +
                                                                " voxels is over the limit of " +
                                                                std::to_string(MAX_PHANTOM_VOXELS));
    }
    // Other sizes show the same chest (the default box, 358.4 x 358.4 x 250 mm) on a coarser or finer
    // grid, so small test phantoms still hold every organ.
    const PhantomOptions defaults;
    options.spacingMm = defaults.spacingMm * glm::dvec3(defaults.dims) / glm::dvec3(options.dims);
    return options;
}

}  // namespace slabcast::volume
