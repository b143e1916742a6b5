// Every kind of text reply the real server sends (hello, settings, opened, error, pong, stats) is
// checked against messages.json "messages.server": each field declared, typed and in range, and none
// missing. The checker is shown to fail on a reply that gains an undeclared field, at any depth, or
// loses one, or carries one out of range.

#include <gtest/gtest.h>

#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "IntegrationSupport.hpp"
#include "ServerProcess.hpp"
#include "TestClient.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"
#include "slabcast/proto/ServerMessageSchema.hpp"

namespace slabcast::testing {
namespace {

using nlohmann::json;

// One of each reply kind from a real server, by type.
std::map<std::string, json> captureReplies() {
    std::map<std::string, json> replies;
    ServerProcess server({"--volume", SMALL_PHANTOM, "--volume", "phantom:32x32x8", "--backend", "cpu"});
    EXPECT_GT(server.port(), 0);
    auto client = TestClient::connect(server.port());
    EXPECT_TRUE(client);
    if (!client) {
        return replies;
    }
    auto keep = [&](const std::optional<json>& m) {
        EXPECT_TRUE(m.has_value());
        if (m) {
            replies[m->value("type", "?")] = *m;
        }
    };
    keep(client->nextJson());  // hello
    client->sendJson({{"type", "settings"}, {"interactive_target_ms", 20}, {"encoding", "png"}});
    keep(client->nextJson());
    client->sendJson({{"type", "open"}, {"volume", SMALL_PHANTOM_ID}, {"seq", 1}});
    keep(client->nextJson());  // opened
    client->sendJson({{"type", "view"}, {"seq", 2}, {"view", {{"zoom", -1}}}});
    keep(client->nextJson());  // error, with a seq
    client->sendText("not json");
    auto noSeq = client->nextJson();  // error without a seq
    EXPECT_TRUE(noSeq && noSeq->value("type", "") == "error");
    if (noSeq) {
        replies["error_without_seq"] = *noSeq;
    }
    client->sendJson({{"type", "ping"}, {"id", 9}});
    keep(client->nextJson());
    EXPECT_TRUE(waitFinal(*client, 1));
    client->sendJson({{"type", "stats"}});
    keep(client->nextJson());
    return replies;
}

const std::map<std::string, json>& replies() {
    static const std::map<std::string, json> captured = captureReplies();
    return captured;
}

TEST(ServerRepliesMatchSchema, EveryKindOfReplyTheServerSendsIsDeclared) {
    for (const char* type : {"hello", "settings", "opened", "error", "error_without_seq", "pong", "stats"}) {
        ASSERT_TRUE(replies().count(type)) << "no " << type << " reply was captured";
        const json& reply = replies().at(type);
        auto checked = proto::checkServerMessage(reply);
        EXPECT_TRUE(checked.hasValue()) << type << ": " << (checked ? "" : checked.error().message) << "\n"
                                        << reply.dump();
    }
    // Every type messages.json declares was captured (so a new reply kind needs a case here).
    for (const auto& [type, spec] : proto::protocolDefinition().at("messages").at("server").items()) {
        if (type != "doc") {
            EXPECT_TRUE(replies().count(type)) << type << " is declared but was not captured";
        }
    }
}

TEST(ServerRepliesMatchSchema, AReplyWithAnUndeclaredFieldFails) {
    ASSERT_TRUE(replies().count("hello"));
    json hello = replies().at("hello");
    hello["surprise"] = 1;
    auto top = proto::checkServerMessage(hello);
    ASSERT_FALSE(top.hasValue());
    EXPECT_EQ(top.error().message, "hello.surprise: is not declared in messages.json");

    hello = replies().at("hello");
    hello["volumes"][0]["path"] = "/data/ct/x";
    auto nested = proto::checkServerMessage(hello);
    ASSERT_FALSE(nested.hasValue());
    EXPECT_EQ(nested.error().message, "hello.volumes[0].path: is not declared in messages.json");

    json stats = replies().at("stats");
    stats["view_seconds"] = 3;
    EXPECT_FALSE(proto::checkServerMessage(stats).hasValue());
    json opened = replies().at("opened");
    opened["view"]["window"]["gamma"] = 1;
    EXPECT_FALSE(proto::checkServerMessage(opened).hasValue()) << "a view field the schema lacks";
}

TEST(ServerRepliesMatchSchema, AReplyMissingAFieldOrOutOfRangeFails) {
    ASSERT_TRUE(replies().count("settings"));
    json settings = replies().at("settings");
    settings.erase("jpeg_quality");
    auto missing = proto::checkServerMessage(settings);
    ASSERT_FALSE(missing.hasValue());
    EXPECT_EQ(missing.error().message, "settings.jpeg_quality: missing");
    settings = replies().at("settings");
    settings["interactive_scale"] = 3;
    EXPECT_FALSE(proto::checkServerMessage(settings).hasValue());
    json error = replies().at("error");
    error["code"] = "oops";
    EXPECT_FALSE(proto::checkServerMessage(error).hasValue()) << "a code not in error_codes";
    json hello = replies().at("hello");
    hello["view"]["slab"].erase("center_mm");
    EXPECT_FALSE(proto::checkServerMessage(hello).hasValue()) << "a view must be whole";
    EXPECT_FALSE(proto::checkServerMessage(json{{"type", "welcome"}}).hasValue()) << "an undeclared type";
}

}  // namespace
}  // namespace slabcast::testing
