#include "slabcast/payload/ImageEncoder.hpp"

#include <bit>
#include <cstring>
#include <string>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <zstd.h>

#include "OiioWarmUp.hpp"

namespace slabcast::payload {

using proto::Encoding;
using proto::ErrorCode;
using proto::makeError;

struct ImageEncoder::Contexts {
    ZSTD_CCtx* zstd = ZSTD_createCCtx();
    ~Contexts() { ZSTD_freeCCtx(zstd); }
};

// OpenImageIO's first use is made here (OiioWarmUp.hpp), when an encode thread starts, so that the
// first JPEG or PNG pair does not pay for it.
ImageEncoder::ImageEncoder() : mContexts(std::make_unique<Contexts>()) {
    warmUpOiio();
}

ImageEncoder::~ImageEncoder() = default;

namespace {

// Restrict parameters: a uint8_t store may alias anything, and without them GCC will not vectorize
// (CMakeLists.txt asks for the dynamic cost model for this file, as -O2's declines the loop).
void narrowTo8(const uint16_t* __restrict in, uint8_t* __restrict out, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
        out[i] = static_cast<uint8_t>(in[i]);
    }
}

}  // namespace

void ImageEncoder::rawBytes(const GreyImage& image, std::vector<uint8_t>& out) {
    const std::size_t n = image.pixels.size();
    const uint16_t* in = image.pixels.data();
    if (image.bits == 8) {
        out.resize(n);
        narrowTo8(in, out.data(), n);
        return;
    }
    out.resize(2 * n);
    if constexpr (std::endian::native == std::endian::little) {
        std::memcpy(out.data(), in, 2 * n);  // the wire's little-endian order already
        return;
    }
    uint8_t* __restrict o = out.data();
    for (std::size_t i = 0; i < n; ++i) {
        o[2 * i] = static_cast<uint8_t>(in[i]);
        o[2 * i + 1] = static_cast<uint8_t>(in[i] >> 8);
    }
}

void ImageEncoder::rowDelta(const GreyImage& image, std::vector<uint8_t>& out) {
    const std::size_t w = static_cast<std::size_t>(image.width);
    const bool wide = image.bits == 16;
    out.resize(image.pixels.size() * (wide ? 2 : 1));
    for (std::size_t row = 0; row < static_cast<std::size_t>(image.height); ++row) {
        uint16_t previous = 0;
        for (std::size_t col = 0; col < w; ++col) {
            const std::size_t i = row * w + col;
            const uint16_t v = image.pixels[i];
            const auto d = static_cast<uint16_t>(v - previous);
            previous = v;
            if (wide) {
                out[2 * i] = static_cast<uint8_t>(d);
                out[2 * i + 1] = static_cast<uint8_t>(d >> 8);
            } else {
                out[i] = static_cast<uint8_t>(d);
            }
        }
    }
}

namespace {

proto::Result<EncodedImage> writeWithOiio(const GreyImage& image, const char* fileName, int bits,
                                          int jpegQuality) {
    EncodedImage result;
    result.bits = bits;
    OIIO::Filesystem::IOVecOutput proxy(result.bytes);
    auto out = OIIO::ImageOutput::create(fileName, &proxy);
    if (!out) {
        return makeError(ErrorCode::Internal,
                         std::string("OIIO ImageOutput::create(") + fileName + "): " + OIIO::geterror());
    }
    OIIO::ImageSpec spec(image.width, image.height, 1,
                         bits == 16 ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::UINT8);
    if (std::strcmp(fileName, "pair.jpg") == 0) {
        spec.attribute("CompressionQuality", jpegQuality);
        spec.attribute("Compression", "jpeg:" + std::to_string(jpegQuality));
    } else {
        // Fastest zlib level: frames are sent once, so encode time matters more than a few bytes.
        spec.attribute("png:compressionLevel", 1);
    }
    if (!out->open(fileName, spec)) {
        return makeError(ErrorCode::Internal, std::string("OIIO open(") + fileName + "): " + out->geterror());
    }
    bool ok = false;
    if (bits == 16) {
        ok = out->write_image(OIIO::TypeDesc::UINT16, image.pixels.data());
    } else {
        std::vector<uint8_t> narrow(image.pixels.size());
        for (std::size_t i = 0; i < narrow.size(); ++i) {
            // A 16-bit image sent as JPEG is reduced with rounding; an 8-bit one is copied.
            narrow[i] =
                static_cast<uint8_t>(image.bits == 16 ? (image.pixels[i] + 128u) / 257u : image.pixels[i]);
        }
        ok = out->write_image(OIIO::TypeDesc::UINT8, narrow.data());
    }
    if (!ok || !out->close()) {
        return makeError(ErrorCode::Internal,
                         std::string("OIIO write_image(") + fileName + "): " + out->geterror());
    }
    return result;
}

}  // namespace

proto::Result<EncodedImage> ImageEncoder::encode(const GreyImage& image, Encoding encoding, int jpegQuality) {
    if (image.width <= 0 || image.height <= 0 ||
        image.pixels.size() != static_cast<std::size_t>(image.width) * image.height) {
        return makeError(ErrorCode::Internal, "ImageEncoder: image of " + std::to_string(image.width) + "x" +
                                                  std::to_string(image.height) + " with " +
                                                  std::to_string(image.pixels.size()) + " pixels");
    }
    switch (encoding) {
        case Encoding::Raw: {
            EncodedImage result;
            result.bits = image.bits;
            rawBytes(image, result.bytes);
            return result;
        }
        case Encoding::Zstd:
        case Encoding::ZstdDelta: {
            if (encoding == Encoding::Zstd) {
                rawBytes(image, mScratch);
            } else {
                rowDelta(image, mScratch);
            }
            EncodedImage result;
            result.bits = image.bits;
            result.bytes.resize(ZSTD_compressBound(mScratch.size()));
            const std::size_t n = ZSTD_compressCCtx(mContexts->zstd, result.bytes.data(), result.bytes.size(),
                                                    mScratch.data(), mScratch.size(), 1);
            if (ZSTD_isError(n)) {
                return makeError(ErrorCode::Internal,
                                 std::string("ZSTD_compressCCtx: ") + ZSTD_getErrorName(n));
            }
            result.bytes.resize(n);
            return result;
        }
        case Encoding::Png:
            return writeWithOiio(image, "pair.png", image.bits, jpegQuality);
        case Encoding::Jpeg:
            return writeWithOiio(image, "pair.jpg", 8, jpegQuality);
        case Encoding::H264:
            // A stream, not an image: each frame needs the ones before it (payload/VideoEncoder.hpp).
            return makeError(ErrorCode::Unsupported, "ImageEncoder: h264 is encoded by a VideoEncoder");
    }
    return makeError(ErrorCode::Internal, "ImageEncoder: unknown encoding");
}

}  // namespace slabcast::payload
