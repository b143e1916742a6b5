#include "slabcast/payload/JpegLsCodec.hpp"

#include <charls/charls.h>

#include <string>

namespace slabcast::payload {

using proto::ErrorCode;
using proto::makeError;

proto::Result<std::vector<uint8_t>> encodeJpegLs(const GreyImage& image) {
    if (image.bits != 8 && image.bits != 16) {
        return makeError(ErrorCode::Internal, "JPEG-LS: " + std::to_string(image.bits) + "-bit image");
    }
    // CharLS reads 8-bit samples as bytes and wider ones as host-order uint16: narrow the 8-bit image
    // (GreyImage holds every depth in uint16) and hand a 16-bit one over as it is.
    std::vector<uint8_t> narrow;
    const void* source = image.pixels.data();
    std::size_t sourceBytes = image.pixels.size() * sizeof(uint16_t);
    if (image.bits == 8) {
        narrow.assign(image.pixels.begin(), image.pixels.end());
        source = narrow.data();
        sourceBytes = narrow.size();
    }
    try {
        charls::jpegls_encoder encoder;
        encoder.frame_info(
            {static_cast<uint32_t>(image.width), static_cast<uint32_t>(image.height), image.bits, 1});
        std::vector<uint8_t> out(encoder.estimated_destination_size());
        encoder.destination(out);
        out.resize(encoder.encode(source, sourceBytes));
        return out;
    } catch (const charls::jpegls_error& e) {
        return makeError(ErrorCode::Internal, std::string("JPEG-LS encode: ") + e.what());
    }
}

proto::Result<GreyImage> decodeJpegLs(std::span<const uint8_t> bytes, std::optional<JpegLsShape> expected) {
    try {
        charls::jpegls_decoder decoder(bytes.data(), bytes.size());
        const charls::frame_info info = decoder.frame_info();
        if (info.component_count != 1 || (info.bits_per_sample != 8 && info.bits_per_sample != 16)) {
            return makeError(ErrorCode::CorruptData,
                             "JPEG-LS: " + std::to_string(info.component_count) + " components of " +
                                 std::to_string(info.bits_per_sample) + " bits, not one grey of 8 or 16");
        }
        if (expected && (static_cast<int64_t>(info.width) != expected->width ||
                         static_cast<int64_t>(info.height) != expected->height ||
                         info.bits_per_sample != expected->bits)) {
            return makeError(ErrorCode::CorruptData,
                             "JPEG-LS frame of " + std::to_string(info.width) + "x" +
                                 std::to_string(info.height) + "x" + std::to_string(info.bits_per_sample) +
                                 " bits, header says " + std::to_string(expected->width) + "x" +
                                 std::to_string(expected->height) + "x" + std::to_string(expected->bits));
        }
        GreyImage image;
        image.width = static_cast<int>(info.width);
        image.height = static_cast<int>(info.height);
        image.bits = info.bits_per_sample;
        const std::size_t n = static_cast<std::size_t>(info.width) * info.height;
        if (image.bits == 16) {
            image.pixels.resize(n);
            decoder.decode(image.pixels.data(), n * sizeof(uint16_t));
        } else {
            std::vector<uint8_t> narrow(n);
            decoder.decode(narrow);
            image.pixels.assign(narrow.begin(), narrow.end());
        }
        return image;
    } catch (const charls::jpegls_error& e) {
        return makeError(ErrorCode::CorruptData, std::string("JPEG-LS decode: ") + e.what());
    }
}

}  // namespace slabcast::payload
