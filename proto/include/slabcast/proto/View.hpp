#pragma once
// The view state: everything a pair of images depends on. Field names, units, defaults and ranges are
// defined once in proto/messages.json ("view"); ViewCodec applies and checks JSON against that file.

#include <array>
#include <optional>
#include <string_view>

namespace slabcast::proto {

enum class ProjectionMode { Mip, MinIp, Mean };

std::string_view projectionModeName(ProjectionMode mode);

struct View {
    struct Window {
        double level = 0;
        double width = 0;
        bool operator==(const Window&) const = default;
    };
    struct Slab {
        double centerMm = 0;
        std::optional<double> thicknessMm;  // empty: one slice of the volume
        double samplesPerSlice = 0;
        bool operator==(const Slab&) const = default;
    };
    struct Rotation {
        double xDeg = 0;
        double yDeg = 0;
        bool operator==(const Rotation&) const = default;
    };
    struct Stereo {
        double parallaxDeg = 0;
        double distanceMm = 0;
        bool operator==(const Stereo&) const = default;
    };
    struct Image {
        int width = 0;
        int height = 0;
        int bits = 8;
        bool operator==(const Image&) const = default;
    };

    Window window;
    Slab slab;
    Rotation rotation;
    ProjectionMode mode = ProjectionMode::Mip;
    double depthFalloffPerMm = 0;
    Stereo stereo;
    double zoom = 0;
    std::array<double, 2> panMm{0, 0};
    Image image;

    // The defaults of proto/messages.json.
    static const View& defaults();

    bool operator==(const View&) const = default;
};

}  // namespace slabcast::proto
