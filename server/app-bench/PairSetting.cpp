#include "PairSetting.hpp"

#include <charconv>

namespace slabcast::bench {

namespace {

constexpr std::string_view JPEG = "jpeg";
constexpr std::string_view H264 = "h264-";

// All digits (from_chars takes no '+'), no sign or leading zero (names print 85, not 085), within
// lo .. hi.
std::optional<int> number(std::string_view digits, int lo, int hi) {
    int value = 0;
    const auto [end, failed] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (digits.empty() || failed != std::errc() || end != digits.data() + digits.size() || digits[0] == '0' ||
        value < lo || value > hi) {
        return std::nullopt;
    }
    return value;
}

}  // namespace

std::string PairSetting::name() const {
    std::string n = render::name(q);
    if (encoding == proto::Encoding::Jpeg) {
        n += "-jpeg" + std::to_string(jpegQuality);
    } else if (encoding == proto::Encoding::H264) {
        n += "-h264-" + std::to_string(videoKbps);
    }
    if (bits == 16) {
        n += "-16bit";
    }
    return n;
}

std::optional<PairSetting> parsePairSetting(std::string_view text) {
    PairSetting s;
    const std::size_t dash = text.find('-');
    const std::optional<render::QualitySetting> q = render::parseName(text.substr(0, dash));
    if (!q) {
        return std::nullopt;
    }
    s.q = *q;
    if (dash == std::string_view::npos) {
        return s;
    }
    const std::string_view suffix = text.substr(dash + 1);
    if (suffix == "16bit") {
        s.bits = 16;
        return s;
    }
    if (suffix.starts_with(H264)) {
        const std::optional<int> kbps =
            number(suffix.substr(H264.size()), PairSetting::VIDEO_KBPS_MIN, PairSetting::VIDEO_KBPS_MAX);
        if (!kbps) {
            return std::nullopt;
        }
        s.encoding = proto::Encoding::H264;
        s.videoKbps = *kbps;
        return s;
    }
    if (!suffix.starts_with(JPEG)) {
        return std::nullopt;
    }
    const std::optional<int> quality = number(suffix.substr(JPEG.size()), 1, 100);
    if (!quality) {
        return std::nullopt;
    }
    s.encoding = proto::Encoding::Jpeg;
    s.jpegQuality = *quality;
    return s;
}

}  // namespace slabcast::bench
