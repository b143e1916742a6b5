#pragma once
// The binary pair frame (proto/messages.json "frame", PROTOCOL.md "Pair frames"): a little-endian
// header starting with "SLBC", then the left and the right payload, in one websocket message.
// Pure functions; any thread.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/Result.hpp"

namespace slabcast::proto {

inline constexpr std::size_t FRAME_HEADER_BYTES = 48;      // version 2; messages.json "frame.header_bytes"
inline constexpr std::size_t FRAME_MIN_HEADER_BYTES = 44;  // version 1's, still read ("min_header_bytes")
inline constexpr uint16_t FRAME_VERSION = 2;
inline constexpr uint8_t FRAME_SETTING_UNMEASURED = 255;   // a fixed interactive setting not on the ladder
inline constexpr uint16_t FRAME_ERROR_UNMEASURED = 65535;  // its error, then

enum FrameFlags : uint8_t {
    FRAME_FINAL = 1,              // full quality, losslessly encoded unless the client asked otherwise
    FRAME_MONO = 2,               // parallax 0: both payloads show the same image
    FRAME_CACHED_PROJECTION = 4,  // only the window/level pass ran
    FRAME_KEYFRAME = 8,           // h264: an IDR, where a decoder may start
};

struct FrameHeader {
    uint16_t version = FRAME_VERSION;
    uint16_t headerBytes = FRAME_HEADER_BYTES;
    uint32_t frameId = 0;
    uint32_t seq = 0;
    uint32_t width = 0;
    uint32_t height = 0;
    uint8_t bits = 8;
    Encoding encoding = Encoding::Raw;
    uint8_t flags = 0;
    uint8_t quality = 0;
    uint32_t leftBytes = 0;
    uint32_t rightBytes = 0;
    uint32_t renderUs = 0;
    uint32_t encodeUs = 0;
    // Version 2: the quality setting that made the pair (hello's quality_ladder index; 0 is the
    // accurate setting, which makes every final pair) and its measured mean error in 1/100 display
    // counts. 0 when a version-1 header is read.
    uint8_t setting = 0;
    uint16_t errorCentiCounts = 0;

    bool isFinal() const { return (flags & FRAME_FINAL) != 0; }
    bool operator==(const FrameHeader&) const = default;
};

// Writes the version-2 header (always FRAME_HEADER_BYTES, whatever headerBytes says).
std::array<uint8_t, FRAME_HEADER_BYTES> encodeFrameHeader(const FrameHeader& header);

// Header + left + right, in one buffer (tests and tools; the server assembles into lws's buffer).
std::vector<uint8_t> encodeFrame(FrameHeader header, std::span<const uint8_t> left,
                                 std::span<const uint8_t> right);

struct DecodedFrame {
    FrameHeader header;
    std::span<const uint8_t> left;
    std::span<const uint8_t> right;
};

// Checks everything the header promises: magic, a version and header length it can read, bits 8 or
// 16, a known encoding, payload sizes that add up to the message exactly, raw payloads of
// width x height x bits/8 bytes. A longer header of a later version is accepted (fields are only
// appended). The spans point into `message`.
Result<DecodedFrame> decodeFrame(std::span<const uint8_t> message);

}  // namespace slabcast::proto
