// The conformance vectors (proto/vectors) through the C++ codec; the JavaScript codec runs the same
// files in vectors.test.mjs, so the two must agree.

#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "slabcast/proto/FrameHeader.hpp"
#include "slabcast/proto/MessageCodec.hpp"
#include "slabcast/proto/ViewCodec.hpp"

namespace slabcast::proto {
namespace {

using nlohmann::json;

json loadVectors(const std::string& name) {
    std::ifstream in(std::string(SLABCAST_VECTORS_DIR) + "/" + name);
    EXPECT_TRUE(in.good()) << name;
    return json::parse(in);
}

std::vector<uint8_t> fromHex(const std::string& hex) {
    std::vector<uint8_t> out;
    for (std::size_t i = 0; i + 1 < hex.size(); i += 2) {
        out.push_back(static_cast<uint8_t>(std::stoi(hex.substr(i, 2), nullptr, 16)));
    }
    return out;
}

std::string toHex(std::span<const uint8_t> bytes) {
    static const char* digits = "0123456789abcdef";
    std::string out;
    for (uint8_t b : bytes) {
        out += digits[b >> 4];
        out += digits[b & 15];
    }
    return out;
}

TEST(ProtocolVectors, ClientMessages) {
    const json vectors = loadVectors("messages.json");
    ASSERT_GT(vectors.at("cases").size(), 20u);
    for (const auto& c : vectors.at("cases")) {
        SCOPED_TRACE(c.at("name").get<std::string>());
        std::optional<uint32_t> seq;
        auto parsed = parseClientMessage(c.at("text").get<std::string>(), seq);
        std::string code = "ok";
        View view = View::defaults();
        if (!parsed) {
            code = errorCodeName(parsed.error().code);
            EXPECT_FALSE(parsed.error().message.empty());
        } else if (parsed->type == "view" || parsed->type == "open") {
            if (auto r = applyViewCommand(view, parsed.value()); !r) {
                code = errorCodeName(r.error().code);
            }
        }
        EXPECT_EQ(code, c.at("expect").get<std::string>());
        if (c.contains("seq")) {
            ASSERT_TRUE(seq.has_value());
            EXPECT_EQ(*seq, c.at("seq").get<uint32_t>());
        }
        if (c.contains("view_after")) {
            const json full = viewToJson(view);
            for (const auto& [path, value] : c.at("view_after").items()) {
                std::string pointer = "/" + path;
                std::replace(pointer.begin(), pointer.end(), '.', '/');
                EXPECT_EQ(full.at(json::json_pointer(pointer)), value) << path;
            }
        }
    }
}

TEST(ProtocolVectors, Frames) {
    const json vectors = loadVectors("frames.json");
    ASSERT_GT(vectors.at("cases").size(), 10u);
    for (const auto& c : vectors.at("cases")) {
        SCOPED_TRACE(c.at("name").get<std::string>());
        const auto bytes = fromHex(c.at("hex"));
        auto frame = decodeFrame(bytes);
        if (c.at("expect") != "ok") {
            ASSERT_FALSE(frame.hasValue());
            EXPECT_EQ(errorCodeName(frame.error().code), c.at("expect").get<std::string>());
            continue;
        }
        ASSERT_TRUE(frame.hasValue()) << frame.error().message;
        const json& h = c.at("header");
        const FrameHeader& f = frame->header;
        EXPECT_EQ(f.version, h.at("version"));
        EXPECT_EQ(f.headerBytes, h.at("header_bytes"));
        EXPECT_EQ(f.frameId, h.at("frame_id"));
        EXPECT_EQ(f.seq, h.at("seq"));
        EXPECT_EQ(f.width, h.at("width"));
        EXPECT_EQ(f.height, h.at("height"));
        EXPECT_EQ(f.bits, h.at("bits"));
        EXPECT_EQ(static_cast<int>(f.encoding), h.at("encoding"));
        EXPECT_EQ(f.flags, h.at("flags"));
        EXPECT_EQ(f.quality, h.at("quality"));
        EXPECT_EQ(f.leftBytes, h.at("left_bytes"));
        EXPECT_EQ(f.rightBytes, h.at("right_bytes"));
        EXPECT_EQ(f.renderUs, h.at("render_us"));
        EXPECT_EQ(f.encodeUs, h.at("encode_us"));
        EXPECT_EQ(toHex(frame->left), c.at("left_hex"));
        EXPECT_EQ(toHex(frame->right), c.at("right_hex"));
        if (f.headerBytes == FRAME_HEADER_BYTES) {
            // Re-encoding gives the same bytes.
            EXPECT_EQ(encodeFrame(f, frame->left, frame->right), bytes);
        }
    }
}

// The C++ header layout is written out in FrameHeader.cpp; it must be the one messages.json documents.
TEST(ProtocolVectors, FrameLayoutMatchesTheDefinition) {
    std::ifstream in(std::string(SLABCAST_VECTORS_DIR) + "/../messages.json");
    const json def = json::parse(in);
    const json& frame = def.at("frame");
    EXPECT_EQ(frame.at("header_bytes"), FRAME_HEADER_BYTES);
    EXPECT_EQ(frame.at("version"), FRAME_VERSION);
    EXPECT_EQ(frame.at("flags").at("final"), FRAME_FINAL);
    EXPECT_EQ(frame.at("flags").at("mono"), FRAME_MONO);
    EXPECT_EQ(frame.at("flags").at("cached_projection"), FRAME_CACHED_PROJECTION);
    // Write a header with distinct values in every field and read each back at the documented offset.
    FrameHeader h;
    h.frameId = 0x01020304;
    h.seq = 0x05060708;
    h.width = 0x090a0b0c;
    h.height = 0x0d0e0f10;
    h.bits = 16;
    h.encoding = Encoding::Png;
    h.flags = 5;
    h.quality = 77;
    h.leftBytes = 0x11121314;
    h.rightBytes = 0x15161718;
    h.renderUs = 0x191a1b1c;
    h.encodeUs = 0x1d1e1f20;
    h.setting = 3;
    h.errorCentiCounts = 0x2122;
    const auto b = encodeFrameHeader(h);
    const std::map<std::string, uint64_t> want = {{"version", 2},
                                                  {"header_bytes", 48},
                                                  {"frame_id", h.frameId},
                                                  {"seq", h.seq},
                                                  {"width", h.width},
                                                  {"height", h.height},
                                                  {"bits", 16},
                                                  {"encoding", 3},
                                                  {"flags", 5},
                                                  {"quality", 77},
                                                  {"left_bytes", h.leftBytes},
                                                  {"right_bytes", h.rightBytes},
                                                  {"render_us", h.renderUs},
                                                  {"encode_us", h.encodeUs},
                                                  {"setting", 3},
                                                  {"reserved", 0},
                                                  {"error_centicounts", 0x2122}};
    for (const auto& field : frame.at("fields")) {
        const std::string name = field.at("name");
        const std::string type = field.at("type");
        const std::size_t offset = field.at("offset");
        if (type == "bytes4") {
            EXPECT_EQ(std::string(b.begin() + offset, b.begin() + offset + 4), frame.at("magic"));
            continue;
        }
        const std::size_t size = type == "u8" ? 1 : type == "u16" ? 2 : 4;
        ASSERT_LE(offset + size, b.size()) << name;
        uint64_t v = 0;
        for (std::size_t i = 0; i < size; ++i) {
            v |= uint64_t{b[offset + i]} << (8 * i);
        }
        ASSERT_TRUE(want.count(name)) << name;
        EXPECT_EQ(v, want.at(name)) << name;
    }
    EXPECT_EQ(frame.at("fields").size(), want.size() + 1);
}

// ErrorCode (Result.hpp) and the schema's error_codes are one list: the same names in the same order.
TEST(ProtocolVectors, ErrorCodesAreTheSchemasInOrder) {
    std::ifstream in(std::string(SLABCAST_VECTORS_DIR) + "/../messages.json");
    const json codes = json::parse(in).at("error_codes");
    ASSERT_EQ(codes.size(), static_cast<std::size_t>(ErrorCode::Internal) + 1);
    for (std::size_t i = 0; i < codes.size(); ++i) {
        EXPECT_EQ(std::string(errorCodeName(static_cast<ErrorCode>(i))), codes[i].get<std::string>()) << i;
    }
}

// The CLIs' --encoding choices and the message depth limit come from the schema.
TEST(ProtocolVectors, EncodingNamesAndTheDepthLimitComeFromTheSchema) {
    std::ifstream in(std::string(SLABCAST_VECTORS_DIR) + "/../messages.json");
    const json def = json::parse(in);
    std::vector<std::string> names;
    for (const auto& e : def.at("encodings")) {
        names.push_back(e.at("name"));
    }
    EXPECT_EQ(encodingNames(), names);
    EXPECT_EQ(maxJsonDepth(), def.at("messages").at("max_json_depth").get<int>());
}

}  // namespace
}  // namespace slabcast::proto
