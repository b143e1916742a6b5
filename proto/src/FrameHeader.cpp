#include "slabcast/proto/FrameHeader.hpp"

#include <cstring>
#include <string>

namespace slabcast::proto {

namespace {

void put16(uint8_t* p, uint16_t v) {
    p[0] = static_cast<uint8_t>(v);
    p[1] = static_cast<uint8_t>(v >> 8);
}

void put32(uint8_t* p, uint32_t v) {
    for (int i = 0; i < 4; ++i) {
        p[i] = static_cast<uint8_t>(v >> (8 * i));
    }
}

uint16_t get16(const uint8_t* p) {
    return static_cast<uint16_t>(p[0] | (p[1] << 8));
}

uint32_t get32(const uint8_t* p) {
    return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
           (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}

Error frameError(std::string what) {
    return makeError(ErrorCode::CorruptData, "pair frame: " + std::move(what));
}

}  // namespace

std::array<uint8_t, FRAME_HEADER_BYTES> encodeFrameHeader(const FrameHeader& h) {
    std::array<uint8_t, FRAME_HEADER_BYTES> b{};
    std::memcpy(b.data(), "SLBC", 4);
    put16(&b[4], h.version);
    put16(&b[6], static_cast<uint16_t>(FRAME_HEADER_BYTES));
    put32(&b[8], h.frameId);
    put32(&b[12], h.seq);
    put32(&b[16], h.width);
    put32(&b[20], h.height);
    b[24] = h.bits;
    b[25] = static_cast<uint8_t>(h.encoding);
    b[26] = h.flags;
    b[27] = h.quality;
    put32(&b[28], h.leftBytes);
    put32(&b[32], h.rightBytes);
    put32(&b[36], h.renderUs);
    put32(&b[40], h.encodeUs);
    b[44] = h.setting;
    put16(&b[46], h.errorCentiCounts);
    return b;
}

std::vector<uint8_t> encodeFrame(FrameHeader header, std::span<const uint8_t> left,
                                 std::span<const uint8_t> right) {
    header.leftBytes = static_cast<uint32_t>(left.size());
    header.rightBytes = static_cast<uint32_t>(right.size());
    const auto head = encodeFrameHeader(header);
    // memcpy rather than vector::insert: GCC 12 warns falsely (stringop-overflow) on the inserts.
    std::vector<uint8_t> out(head.size() + left.size() + right.size());
    std::memcpy(out.data(), head.data(), head.size());
    if (!left.empty()) {
        std::memcpy(out.data() + head.size(), left.data(), left.size());
    }
    if (!right.empty()) {
        std::memcpy(out.data() + head.size() + left.size(), right.data(), right.size());
    }
    return out;
}

Result<DecodedFrame> decodeFrame(std::span<const uint8_t> m) {
    if (m.size() < 8) {
        return frameError("message of " + std::to_string(m.size()) +
                          " bytes is shorter than the 8-byte preamble");
    }
    if (std::memcmp(m.data(), "SLBC", 4) != 0) {
        return frameError("magic must be SLBC");
    }
    DecodedFrame f;
    FrameHeader& h = f.header;
    h.version = get16(&m[4]);
    h.headerBytes = get16(&m[6]);
    if (h.version < 1) {
        return frameError("version must be at least 1, got " + std::to_string(h.version));
    }
    if (h.headerBytes < FRAME_MIN_HEADER_BYTES) {
        return frameError("header_bytes must be at least " + std::to_string(FRAME_MIN_HEADER_BYTES) +
                          ", got " + std::to_string(h.headerBytes));
    }
    if (h.headerBytes > m.size()) {
        return frameError("header_bytes " + std::to_string(h.headerBytes) + " exceeds the message's " +
                          std::to_string(m.size()) + " bytes");
    }
    h.frameId = get32(&m[8]);
    h.seq = get32(&m[12]);
    h.width = get32(&m[16]);
    h.height = get32(&m[20]);
    h.bits = m[24];
    const auto encoding = encodingFromId(m[25]);
    h.flags = m[26];
    h.quality = m[27];
    h.leftBytes = get32(&m[28]);
    h.rightBytes = get32(&m[32]);
    h.renderUs = get32(&m[36]);
    h.encodeUs = get32(&m[40]);
    if (h.headerBytes >= 48) {
        h.setting = m[44];
        h.errorCentiCounts = get16(&m[46]);
    }
    if (h.bits != 8 && h.bits != 16) {
        return frameError("bits must be 8 or 16, got " + std::to_string(h.bits));
    }
    if (!encoding) {
        return frameError("encoding must be an id of messages.json \"encodings\", got " +
                          std::to_string(m[25]));
    }
    h.encoding = *encoding;
    if (h.width == 0 || h.height == 0) {
        return frameError("width and height must be positive, got " + std::to_string(h.width) + "x" +
                          std::to_string(h.height));
    }
    const uint64_t total = uint64_t{h.headerBytes} + h.leftBytes + h.rightBytes;
    if (total != m.size()) {
        return frameError("header_bytes + left_bytes + right_bytes = " + std::to_string(total) +
                          " but the message has " + std::to_string(m.size()) + " bytes");
    }
    if (h.encoding == Encoding::Raw) {
        const uint64_t expected = uint64_t{h.width} * h.height * (h.bits / 8);
        if (h.leftBytes != expected || h.rightBytes != expected) {
            return frameError("raw payloads must be width x height x bits/8 = " + std::to_string(expected) +
                              " bytes, got " + std::to_string(h.leftBytes) + " and " +
                              std::to_string(h.rightBytes));
        }
    }
    f.left = m.subspan(h.headerBytes, h.leftBytes);
    f.right = m.subspan(h.headerBytes + std::size_t{h.leftBytes}, h.rightBytes);
    return f;
}

}  // namespace slabcast::proto
