#include "slabcast/payload/ImageEncoder.hpp"

#include <bit>
#include <cstring>
#include <string>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
// For ZSTD_c_literalCompressionMode (in zstd.h's experimental part since 1.4.5; the setter is the
// stable ZSTD_CCtx_setParameter, so it links against the shared library).
#define ZSTD_STATIC_LINKING_ONLY
#include <zstd.h>

#include "OiioWarmUp.hpp"
#include "slabcast/payload/JpegLsCodec.hpp"

namespace slabcast::payload {

using proto::Encoding;
using proto::ErrorCode;
using proto::makeError;

namespace {

// zstd_delta's parameters. A row delta of a rendered slab is mostly literals (noise leaves few
// matches), so level 1 spent half its time looking for matches that are not there. Measured on
// 512 x 512 phantom MIPs (straight, rotated, soft-tissue window, noise-free, 16 bits;
// server/app-server/README.md), these take 0.4 to 0.9 times level 1's time (the least gain at 16
// bits) at sizes from 1.5 % smaller to 0.05 % larger: a faster match search (acceleration 2, a 4 KiB
// hash table, matches of 7 bytes or more, a 128 KiB window) with Huffman-coded literals kept on
// (negative levels turn them off by default, which makes a delta image 40 % larger). Level -5 is
// a tenth faster again but 4 % larger on the noise-free view. Any zstd decoder reads the result.
void setDeltaParameters(ZSTD_CCtx* c) {
    (void)ZSTD_CCtx_setParameter(c, ZSTD_c_compressionLevel, ImageEncoder::ZSTD_DELTA_LEVEL);
    (void)ZSTD_CCtx_setParameter(c, ZSTD_c_literalCompressionMode, ZSTD_ps_enable);
    (void)ZSTD_CCtx_setParameter(c, ZSTD_c_hashLog, 12);
    (void)ZSTD_CCtx_setParameter(c, ZSTD_c_minMatch, 7);
    (void)ZSTD_CCtx_setParameter(c, ZSTD_c_windowLog, 17);
}

}  // namespace

struct ImageEncoder::Contexts {
    ZSTD_CCtx* zstd = ZSTD_createCCtx();       // plain zstd: level 1
    ZSTD_CCtx* zstdDelta = ZSTD_createCCtx();  // zstd_delta: setDeltaParameters
    Contexts() {
        (void)ZSTD_CCtx_setParameter(zstd, ZSTD_c_compressionLevel, 1);
        setDeltaParameters(zstdDelta);
    }
    ~Contexts() {
        ZSTD_freeCCtx(zstd);
        ZSTD_freeCCtx(zstdDelta);
    }
    Contexts(const Contexts&) = delete;
    Contexts& operator=(const Contexts&) = delete;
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

namespace {

// Row by row, each value minus its left neighbour; restrict pointers and no branch inside the loop,
// so that GCC vectorizes it (the per-pixel loop it replaced was a third of a zstd_delta encode).
void delta8(const uint16_t* __restrict in, uint8_t* __restrict out, std::size_t w) {
    out[0] = static_cast<uint8_t>(in[0]);
    for (std::size_t col = 1; col < w; ++col) {
        out[col] = static_cast<uint8_t>(in[col] - in[col - 1]);
    }
}

void delta16(const uint16_t* __restrict in, uint16_t* __restrict out, std::size_t w) {
    out[0] = in[0];
    for (std::size_t col = 1; col < w; ++col) {
        out[col] = static_cast<uint16_t>(in[col] - in[col - 1]);
    }
}

}  // namespace

void ImageEncoder::rowDelta(const GreyImage& image, std::vector<uint8_t>& out) {
    const std::size_t w = static_cast<std::size_t>(image.width);
    const std::size_t h = static_cast<std::size_t>(image.height);
    const bool wide = image.bits == 16;
    out.resize(image.pixels.size() * (wide ? 2 : 1));
    const uint16_t* in = image.pixels.data();
    if (!wide) {
        for (std::size_t row = 0; row < h; ++row) {
            delta8(in + row * w, out.data() + row * w, w);
        }
        return;
    }
    if constexpr (std::endian::native == std::endian::little) {
        // The wire's little-endian order already: the deltas go straight into the payload.
        std::vector<uint16_t> d(w);
        for (std::size_t row = 0; row < h; ++row) {
            delta16(in + row * w, d.data(), w);
            std::memcpy(out.data() + 2 * row * w, d.data(), 2 * w);
        }
        return;
    }
    for (std::size_t row = 0; row < h; ++row) {
        uint16_t previous = 0;
        for (std::size_t col = 0; col < w; ++col) {
            const uint16_t v = in[row * w + col];
            const auto d = static_cast<uint16_t>(v - previous);
            previous = v;
            out[2 * (row * w + col)] = static_cast<uint8_t>(d);
            out[2 * (row * w + col) + 1] = static_cast<uint8_t>(d >> 8);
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
            ZSTD_CCtx* c = encoding == Encoding::Zstd ? mContexts->zstd : mContexts->zstdDelta;
            const std::size_t n =
                ZSTD_compress2(c, result.bytes.data(), result.bytes.size(), mScratch.data(), mScratch.size());
            if (ZSTD_isError(n)) {
                return makeError(ErrorCode::Internal, std::string("ZSTD_compress2: ") + ZSTD_getErrorName(n));
            }
            result.bytes.resize(n);
            return result;
        }
        case Encoding::Png:
            return writeWithOiio(image, "pair.png", image.bits, jpegQuality);
        case Encoding::Jpeg:
            return writeWithOiio(image, "pair.jpg", 8, jpegQuality);
        case Encoding::JpegLs: {
            auto bytes = encodeJpegLs(image);
            if (!bytes) {
                return bytes.error();
            }
            return EncodedImage{std::move(*bytes), image.bits};
        }
        case Encoding::H264:
            // A stream, not an image: each frame needs the ones before it (payload/VideoEncoder.hpp).
            return makeError(ErrorCode::Unsupported, "ImageEncoder: h264 is encoded by a VideoEncoder");
    }
    return makeError(ErrorCode::Internal, "ImageEncoder: unknown encoding");
}

}  // namespace slabcast::payload
