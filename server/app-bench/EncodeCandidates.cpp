#include "EncodeCandidates.hpp"

#include <memory>
#include <string>

#include <zstd.h>

#include "slabcast/payload/ImageDecoder.hpp"
#include "slabcast/payload/ImageEncoder.hpp"
#include "slabcast/payload/JpegLsCodec.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::bench {

namespace {

using payload::GreyImage;
using proto::Encoding;

auto protocolDecoder(Encoding encoding) {
    return [encoding](std::span<const uint8_t> bytes, const GreyImage& like) {
        return payload::ImageDecoder::decode(bytes, encoding, like.width, like.height,
                                             encoding == Encoding::Jpeg ? 8 : like.bits);
    };
}

// The server's own encoder, so that these rows are what a session pays.
EncodeCandidate protocolCandidate(Encoding encoding, int quality) {
    auto encoder = std::make_shared<payload::ImageEncoder>();
    EncodeCandidate c;
    c.encoding = std::string(proto::encodingName(encoding));
    c.level = encoding == Encoding::ZstdDelta ? payload::ImageEncoder::ZSTD_DELTA_LEVEL
              : encoding == Encoding::Zstd    ? 1
                                              : quality;
    c.lossless = encoding != Encoding::Jpeg;
    c.encode = [encoder, encoding, quality](const GreyImage& image) -> proto::Result<std::vector<uint8_t>> {
        auto e = encoder->encode(image, encoding, quality);
        if (!e) {
            return e.error();
        }
        return std::move(e->bytes);
    };
    c.decode = protocolDecoder(encoding);
    return c;
}

// zstd at another level over the same filtered bytes as ImageEncoder's: the payload any client's
// decoder already reads, only the encoder's effort differs.
EncodeCandidate zstdAtLevel(Encoding encoding, int level) {
    struct State {
        ZSTD_CCtx* cctx = ZSTD_createCCtx();
        std::vector<uint8_t> filtered;
        ~State() { ZSTD_freeCCtx(cctx); }
    };
    auto state = std::make_shared<State>();
    EncodeCandidate c;
    c.encoding = std::string(proto::encodingName(encoding));
    c.level = level;
    c.encode = [state, encoding, level](const GreyImage& image) -> proto::Result<std::vector<uint8_t>> {
        if (encoding == Encoding::ZstdDelta) {
            payload::ImageEncoder::rowDelta(image, state->filtered);
        } else {
            payload::ImageEncoder::rawBytes(image, state->filtered);
        }
        std::vector<uint8_t> out(ZSTD_compressBound(state->filtered.size()));
        const std::size_t n = ZSTD_compressCCtx(state->cctx, out.data(), out.size(), state->filtered.data(),
                                                state->filtered.size(), level);
        if (ZSTD_isError(n)) {
            return proto::makeError(proto::ErrorCode::Internal,
                                    std::string("ZSTD_compressCCtx: ") + ZSTD_getErrorName(n));
        }
        out.resize(n);
        return out;
    };
    c.decode = protocolDecoder(encoding);
    return c;
}

EncodeCandidate jpegLsCandidate() {
    EncodeCandidate c;
    c.encoding = "jpeg_ls";
    c.encode = payload::encodeJpegLs;
    c.decode = [](std::span<const uint8_t> bytes, const GreyImage&) { return payload::decodeJpegLs(bytes); };
    return c;
}

}  // namespace

std::vector<EncodeCandidate> encodeCandidates(const std::vector<int>& zstdLevels,
                                              const std::vector<int>& jpegQualities) {
    std::vector<EncodeCandidate> all;
    all.push_back(protocolCandidate(Encoding::Raw, 0));
    for (Encoding e : {Encoding::Zstd, Encoding::ZstdDelta}) {
        // zstd_delta's own row has its level and faster match search (ImageEncoder.cpp); level 1,
        // which it replaced, is measured beside it like the other levels.
        if (e == Encoding::ZstdDelta) {
            all.push_back(protocolCandidate(e, 0));
        }
        for (int level : zstdLevels) {
            all.push_back(level == 1 && e == Encoding::Zstd ? protocolCandidate(e, 0)
                                                            : zstdAtLevel(e, level));
        }
    }
    all.push_back(protocolCandidate(Encoding::Png, 0));
    all.push_back(jpegLsCandidate());
    for (int q : jpegQualities) {
        all.push_back(protocolCandidate(Encoding::Jpeg, q));
    }
    return all;
}

}  // namespace slabcast::bench
