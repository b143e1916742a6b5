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
    // CharLS's estimate is about the raw size, which noise can exceed (uniform 8-bit noise of 256 x 256
    // did): then once more with room for the worst case, LIMIT = 32 bits a sample, 4 times 8 bits.
    for (const bool worstCase : {false, true}) {
        try {
            charls::jpegls_encoder encoder;
            encoder.frame_info(
                {static_cast<uint32_t>(image.width), static_cast<uint32_t>(image.height), image.bits, 1});
            std::vector<uint8_t> out(worstCase ? 4 * image.pixels.size() * (image.bits / 8) + 4096
                                               : encoder.estimated_destination_size());
            encoder.destination(out);
            out.resize(encoder.encode(source, sourceBytes));
            return out;
        } catch (const charls::jpegls_error& e) {
            if (worstCase || e.code() != charls::jpegls_errc::destination_buffer_too_small) {
                return makeError(ErrorCode::Internal, std::string("JPEG-LS encode: ") + e.what());
            }
        }
    }
    return makeError(ErrorCode::Internal, "JPEG-LS encode: unreachable");
}

proto::Result<GreyImage> decodeJpegLs(std::span<const uint8_t> bytes, std::optional<JpegLsShape> expected) {
    // A stream cut inside the scan of a noisy image costs CharLS 2.4 about 5 s before it says so (4.8 s
    // for 128 x 128 cut at half), one that still ends in its EOI marker a millisecond: so a payload
    // must end in EOI (FF D9), as every whole stream does, or it is refused unread.
    if (bytes.size() < 4 || bytes[bytes.size() - 2] != 0xFF || bytes[bytes.size() - 1] != 0xD9) {
        return makeError(ErrorCode::CorruptData,
                         "JPEG-LS: the stream does not end with its EOI marker (cut short?)");
    }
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
