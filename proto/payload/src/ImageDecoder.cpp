#include "slabcast/payload/ImageDecoder.hpp"

#include <string>
#include <vector>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <zstd.h>

#include "OiioWarmUp.hpp"
#include "slabcast/payload/JpegLsCodec.hpp"

namespace slabcast::payload {

using proto::Encoding;
using proto::ErrorCode;
using proto::makeError;

namespace {

proto::Result<GreyImage> fromRaw(std::span<const uint8_t> raw, int width, int height, int bits, bool delta) {
    const std::size_t n = static_cast<std::size_t>(width) * height;
    const std::size_t bytesPer = bits == 16 ? 2 : 1;
    if (raw.size() != n * bytesPer) {
        return makeError(ErrorCode::CorruptData, "payload of " + std::to_string(raw.size()) +
                                                     " bytes, expected " + std::to_string(n * bytesPer));
    }
    GreyImage image{width, height, bits, std::vector<uint16_t>(n)};
    for (std::size_t row = 0; row < static_cast<std::size_t>(height); ++row) {
        uint16_t previous = 0;
        for (std::size_t col = 0; col < static_cast<std::size_t>(width); ++col) {
            const std::size_t i = row * width + col;
            uint16_t v = bytesPer == 2 ? static_cast<uint16_t>(raw[2 * i] | (raw[2 * i + 1] << 8)) : raw[i];
            if (delta) {
                v = static_cast<uint16_t>(v + previous);
                if (bits == 8) {
                    v &= 0xff;
                }
                previous = v;
            }
            image.pixels[i] = v;
        }
    }
    return image;
}

}  // namespace

proto::Result<GreyImage> ImageDecoder::decode(std::span<const uint8_t> payload, Encoding encoding, int width,
                                              int height, int bits) {
    if (width <= 0 || height <= 0 || (bits != 8 && bits != 16)) {
        return makeError(ErrorCode::CorruptData, "bad image shape");
    }
    switch (encoding) {
        case Encoding::H264:
            // A stream: a frame decodes only after the ones before it (payload/VideoDecoder.hpp).
            return makeError(ErrorCode::Unsupported, "ImageDecoder: h264 is decoded by a VideoDecoder");
        case Encoding::Raw:
            return fromRaw(payload, width, height, bits, false);
        case Encoding::JpegLs:
            return decodeJpegLs(payload, JpegLsShape{width, height, bits});
        case Encoding::Zstd:
        case Encoding::ZstdDelta: {
            const std::size_t expected = static_cast<std::size_t>(width) * height * (bits / 8);
            std::vector<uint8_t> raw(expected);
            const std::size_t n = ZSTD_decompress(raw.data(), raw.size(), payload.data(), payload.size());
            if (ZSTD_isError(n)) {
                return makeError(ErrorCode::CorruptData,
                                 std::string("ZSTD_decompress: ") + ZSTD_getErrorName(n));
            }
            raw.resize(n);
            return fromRaw(raw, width, height, bits, encoding == Encoding::ZstdDelta);
        }
        case Encoding::Png:
        case Encoding::Jpeg: {
            warmUpOiio();
            std::vector<unsigned char> copy(payload.begin(), payload.end());
            OIIO::Filesystem::IOMemReader proxy(copy.data(), copy.size());
            const char* name = encoding == Encoding::Png ? "pair.png" : "pair.jpg";
            auto in = OIIO::ImageInput::open(name, nullptr, &proxy);
            if (!in) {
                return makeError(ErrorCode::CorruptData,
                                 std::string("OIIO open(") + name + "): " + OIIO::geterror());
            }
            const OIIO::ImageSpec& spec = in->spec();
            if (spec.width != width || spec.height != height || spec.nchannels != 1) {
                return makeError(ErrorCode::CorruptData,
                                 std::string(name) + " of " + std::to_string(spec.width) + "x" +
                                     std::to_string(spec.height) + "x" + std::to_string(spec.nchannels) +
                                     ", header says " + std::to_string(width) + "x" + std::to_string(height));
            }
            GreyImage image{width, height, bits,
                            std::vector<uint16_t>(static_cast<std::size_t>(width) * height)};
            bool ok = false;
            if (bits == 16) {
                ok = in->read_image(0, 0, 0, 1, OIIO::TypeDesc::UINT16, image.pixels.data());
            } else {
                std::vector<uint8_t> narrow(image.pixels.size());
                ok = in->read_image(0, 0, 0, 1, OIIO::TypeDesc::UINT8, narrow.data());
                for (std::size_t i = 0; i < narrow.size(); ++i) {
                    image.pixels[i] = narrow[i];
                }
            }
            if (!ok) {
                return makeError(ErrorCode::CorruptData, std::string(name) + ": " + in->geterror());
            }
            return image;
        }
    }
    return makeError(ErrorCode::CorruptData, "unknown encoding");
}

}  // namespace slabcast::payload
