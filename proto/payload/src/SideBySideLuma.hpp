#pragma once
// The video streams' picture: a pair's 8-bit eyes side by side (left eye left; mono: the left eye
// alone) as one luma plane, padded to width x height by repeating the last column and row. Shared by
// the h264 encoder (VideoEncoder.cpp) and the bench's VP9 encoder (Vp9Encoder.cpp). Any thread.

#include <cstdint>

#include "slabcast/payload/StereoPair.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::payload::detail {

struct PictureSize {
    int width = 0, height = 0;
};
// The picture a pair makes: the eyes side by side (mono: the left alone), each side rounded up to
// even (4:2:0); an error naming `codec` for a pair that is not 8-bit or whose eyes differ in size.
proto::Result<PictureSize> sideBySidePicture(const StereoPair& pair, bool mono, const char* codec);

// width and height: the padded picture's, at least the eyes' (side by side) and at most one more.
void fillSideBySideLuma(const StereoPair& pair, bool mono, uint8_t* luma, int stride, int width, int height);

}  // namespace slabcast::payload::detail
