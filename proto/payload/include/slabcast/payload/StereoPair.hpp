#pragma once
// A rendered stereo pair: two grey images of the same view state, 8 bits (one byte a pixel) or 16 bits
// (one uint16 a pixel, host order), rows from the top.

#include <cstdint>
#include <vector>

namespace slabcast::payload {

struct GreyImage {
    int width = 0;
    int height = 0;
    int bits = 8;
    std::vector<uint16_t> pixels;  // width * height values in [0, 2^bits - 1]

    uint16_t at(int u, int v) const { return pixels[static_cast<std::size_t>(v) * width + u]; }
};

struct StereoPair {
    GreyImage left;
    GreyImage right;
};

}  // namespace slabcast::payload
