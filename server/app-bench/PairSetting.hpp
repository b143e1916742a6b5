#pragma once
// One row of slabcast-bench quality: a quality setting (render/QualitySetting.hpp) plus how the pair
// goes to the client: raw 8- or 16-bit, JPEG at a quality, or the h264 stream at a target rate (the
// server's interactive video, payload/VideoEncoder.hpp). Its name is the table's and --settings':
// "s4r16", "s1p1-jpeg85", "s1p1-16bit", "s1p1-h264-1000". Plain data.

#include <optional>
#include <string>
#include <string_view>

#include "render/QualitySetting.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::bench {

struct PairSetting {
    render::QualitySetting q;
    proto::Encoding encoding = proto::Encoding::Raw;
    int jpegQuality = 0;  // 1 .. 100 with Jpeg
    int videoKbps = 0;    // with H264: the stream's target at 30 pairs/s, VIDEO_KBPS_MIN .. MAX
    int bits = 8;

    static constexpr int VIDEO_KBPS_MIN = 50;  // slabcast-bench video's --kbps range
    static constexpr int VIDEO_KBPS_MAX = 100000;

    std::string name() const;
    bool video() const { return encoding == proto::Encoding::H264; }
    // The accurate setting: the exact cast, sent losslessly at 8 bits (the speedups' base).
    bool accurate() const { return q.accurate() && encoding == proto::Encoding::Raw && bits == 8; }
};

// A name as PairSetting::name() writes it; nullopt otherwise.
std::optional<PairSetting> parsePairSetting(std::string_view text);

}  // namespace slabcast::bench
