// Named access in the session protocol, without a socket: a session's identity is its token's name;
// /metrics takes a bearer token; each connect (admitted or refused), open, open_failed and close is
// an audit line naming the identity, the peer and the volume id, never a token or a path; a log that
// cannot be written refuses new sessions and opens; a token file re-read with an error keeps the old
// tokens.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ScratchDir.hpp"
#include "access/AuditLog.hpp"
#include "access/TokenTable.hpp"
#include "net/SessionProtocol.hpp"
#include "session/Catalog.hpp"
#include "session/ServerMetrics.hpp"

namespace slabcast::net {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

constexpr const char* ALICE_TOKEN = "alice-Secret-41";
constexpr const char* BOB_TOKEN = "bob-Secret-42";

class AccessProtocolTest : public ::testing::Test {
  protected:
    void SetUp() override {
        mTokenFile = mDir / "tokens";
        writeTokens(std::string("alice:") + ALICE_TOKEN + "\nbob:" + BOB_TOKEN + "\n");
        // A listed volume whose source is a path: ids, never the path, go in audit lines.
        fs::create_directories(mDir / "catalog" / "SMITH_JOHN_1970");
        auto listed = session::Catalog::list({"phantom:32x32x8"}, (mDir / "catalog").string(),
                                             [](const std::string&) {});
        ASSERT_TRUE(listed.hasValue());
        mCatalog = listed.value();
        mConfig.tokenFile = mTokenFile.string();
        mConfig.tokens = access::TokenTable::readFile(mConfig.tokenFile).value();
        auto log = access::AuditLog::open((mDir / "audit.log").string());
        ASSERT_TRUE(log.hasValue());
        mAudit = std::move(log.value());
        mProtocol.emplace(
            mConfig, mCatalog, mMetrics, "fake",
            SessionProtocol::RenderHooks{
                [](uint64_t, const session::SessionRequest&, bool) {}, [] { return json::array(); }, {}});
        mProtocol->setAuditLog(mAudit.get());
    }

    void writeTokens(const std::string& text) {
        std::ofstream(mTokenFile) << text;
        fs::permissions(mTokenFile, fs::perms::owner_read | fs::perms::owner_write);
    }
    SessionProtocol::Handshake handshake(const std::string& token) const {
        SessionProtocol::Handshake h;
        h.subprotocol = "slabcast";
        h.path = "/stream";
        h.tokenArgument = token;
        h.socketPeer = "127.0.0.7";
        return h;
    }
    // Admitted and started, hello read.
    SessionState startSession(const std::string& token) {
        auto a = mProtocol->admitAs(handshake(token), 0, "");
        EXPECT_FALSE(a.refusal);
        SessionState s;
        mProtocol->start(s, 1, "", mNow, a);
        s.textOut.clear();
        return s;
    }
    void send(SessionState& s, const json& message) {
        mProtocol->receive(s, {message.dump(), false, false, message.dump().size()}, mNow);
    }
    std::vector<json> auditLines() const {
        std::vector<json> out;
        std::ifstream in(mDir / "audit.log");
        for (std::string line; std::getline(in, line);) {
            EXPECT_EQ(line.find(ALICE_TOKEN), std::string::npos) << "a token in the audit log";
            EXPECT_EQ(line.find(BOB_TOKEN), std::string::npos) << "a token in the audit log";
            EXPECT_EQ(line.find(mDir.string()), std::string::npos) << "a path in the audit log: " << line;
            out.push_back(json::parse(line));
        }
        return out;
    }
    std::string listedId() const { return mCatalog.entries().at(1).id; }

    slabcast::testing::ScratchDir mScratch{"access"};
    const fs::path mDir = mScratch.path();
    fs::path mTokenFile;
    ServerConfig mConfig;
    session::Catalog mCatalog;
    session::ServerMetrics mMetrics;
    std::unique_ptr<access::AuditLog> mAudit;
    std::optional<SessionProtocol> mProtocol;
    SessionProtocol::Clock::time_point mNow = SessionProtocol::Clock::time_point{} + 1000s;
};

TEST_F(AccessProtocolTest, ASessionsIdentityIsItsTokensName) {
    EXPECT_EQ(mProtocol->admitAs(handshake(ALICE_TOKEN), 0, "").identity, "alice");
    EXPECT_EQ(mProtocol->admitAs(handshake(BOB_TOKEN), 0, "").identity, "bob");
    auto bearer = handshake("");
    bearer.authorization = std::string("Bearer ") + BOB_TOKEN;
    EXPECT_EQ(mProtocol->admitAs(bearer, 0, "").identity, "bob") << "Authorization: Bearer on the handshake";
    auto wrong = mProtocol->admitAs(handshake("alice-Secret-4"), 0, "");
    ASSERT_TRUE(wrong.refusal);
    EXPECT_EQ(wrong.refusal->httpStatus, 401);
    EXPECT_EQ(wrong.identity, "");
}

TEST_F(AccessProtocolTest, MetricsNeedABearerTokenWhenTheServerHasTokens) {
    EXPECT_FALSE(mProtocol->metricsAuthorized(""));
    EXPECT_FALSE(mProtocol->metricsAuthorized("Bearer nope"));
    EXPECT_FALSE(mProtocol->metricsAuthorized(std::string("Basic ") + ALICE_TOKEN));
    EXPECT_TRUE(mProtocol->metricsAuthorized(std::string("Bearer ") + ALICE_TOKEN));
    EXPECT_TRUE(mProtocol->metricsAuthorized(std::string("bearer  ") + BOB_TOKEN));
    mProtocol->setTokens({});
    EXPECT_TRUE(mProtocol->metricsAuthorized("")) << "a server without tokens (loopback) shows them to all";
}

TEST_F(AccessProtocolTest, ConnectOpenOpenFailedAndCloseAreAuditLinesWithIdentityPeerAndVolumeId) {
    (void)mProtocol->admitAs(handshake("wrong"), 0, "");
    SessionState s = startSession(ALICE_TOKEN);
    send(s, {{"type", "open"}, {"volume", "/etc/passwd"}});
    send(s, {{"type", "open"}, {"volume", listedId()}});
    s.stats.pairsFinal = 2;
    mProtocol->closed(s, mNow + 1500ms);
    const auto lines = auditLines();
    ASSERT_EQ(lines.size(), 5u);
    EXPECT_EQ(lines[0].at("event"), "connect");
    EXPECT_EQ(lines[0].at("status"), 401);
    EXPECT_EQ(lines[0].at("reason"), "wrong token");
    EXPECT_TRUE(lines[0].at("identity").is_null());
    EXPECT_EQ(lines[0].at("peer"), "127.0.0.7");
    EXPECT_EQ(lines[1].at("event"), "connect");
    EXPECT_EQ(lines[1].at("status"), 101);
    EXPECT_EQ(lines[1].at("identity"), "alice");
    const std::string session = lines[1].at("session");
    EXPECT_FALSE(session.empty());
    EXPECT_EQ(lines[2].at("event"), "open_failed");
    EXPECT_FALSE(lines[2].contains("volume")) << "what a client sent that is no id is not logged";
    EXPECT_EQ(lines[3].at("event"), "open");
    EXPECT_EQ(lines[3].at("volume"), listedId());
    EXPECT_EQ(lines[4].at("event"), "close");
    EXPECT_EQ(lines[4].at("volume"), listedId());
    EXPECT_EQ(lines[4].at("pairs_sent"), 2);
    EXPECT_DOUBLE_EQ(lines[4].at("duration_s").get<double>(), 1.5);
    for (std::size_t i = 1; i < lines.size(); ++i) {
        EXPECT_EQ(lines[i].at("session"), session);
        EXPECT_EQ(lines[i].at("identity"), "alice");
        EXPECT_EQ(lines[i].at("seq"), lines[i - 1].at("seq").get<int>() + 1);
    }
}

TEST_F(AccessProtocolTest, TheForwardedHopIsThePeerOnlyBehindATrustedProxy) {
    auto h = handshake(ALICE_TOKEN);
    h.forwardedFor = "203.0.113.9, 10.0.0.1";
    EXPECT_EQ(mProtocol->admitAs(h, 0, "").peer, "127.0.0.7");
    mConfig.trustProxy = true;
    SessionProtocol trusting(mConfig, mCatalog, mMetrics, "fake", {});
    EXPECT_EQ(trusting.admitAs(h, 0, "").peer, "203.0.113.9");
    h.forwardedFor = "\"><script>";
    EXPECT_EQ(trusting.admitAs(h, 0, "").peer, "127.0.0.7") << "a forged header is not logged";
}

TEST_F(AccessProtocolTest, ALogThatCannotBeWrittenRefusesNewSessionsAndOpens) {
    SessionState s = startSession(ALICE_TOKEN);
    fs::remove(mDir / "audit.log");
    fs::create_symlink("/dev/full", mDir / "audit.log");
    ASSERT_TRUE(mAudit->reopen().hasValue());
    auto refused = mProtocol->admitAs(handshake(ALICE_TOKEN), 0, "");
    ASSERT_TRUE(refused.refusal);
    EXPECT_EQ(refused.refusal->httpStatus, 503);
    EXPECT_EQ(refused.refusal->reason, "audit log unavailable");
    EXPECT_NE(mProtocol->auditUnavailableReason().find("No space left"), std::string::npos);
    send(s, {{"type", "open"}, {"volume", "phantom-32x32x8"}});
    ASSERT_EQ(s.textOut.size(), 1u);
    const json reply = json::parse(s.textOut.front());
    EXPECT_EQ(reply.at("type"), "error");
    EXPECT_NE(reply.at("message").get<std::string>().find("audit log unavailable"), std::string::npos);
    EXPECT_FALSE(s.opened);
}

TEST_F(AccessProtocolTest, ATokenFileReReadWithAnErrorKeepsTheOldTokens) {
    writeTokens(std::string("carol:carol-Secret\nalice:") + ALICE_TOKEN + "\n");
    auto names = mProtocol->reloadTokens();
    ASSERT_TRUE(names.hasValue());
    EXPECT_EQ(names.value(), 2u);
    EXPECT_EQ(mProtocol->admitAs(handshake("carol-Secret"), 0, "").identity, "carol");
    EXPECT_TRUE(mProtocol->admitAs(handshake(BOB_TOKEN), 0, "").refusal) << "bob's token was taken away";

    writeTokens("carol:carol-Secret\ncarol:other\n");
    auto bad = mProtocol->reloadTokens();
    ASSERT_FALSE(bad.hasValue());
    EXPECT_NE(bad.error().message.find("line 2"), std::string::npos) << bad.error().message;
    EXPECT_EQ(mProtocol->admitAs(handshake("carol-Secret"), 0, "").identity, "carol") << "the old ones stay";
    fs::permissions(mTokenFile, fs::perms::others_read, fs::perm_options::add);
    EXPECT_FALSE(mProtocol->reloadTokens().hasValue());
    EXPECT_EQ(mProtocol->admitAs(handshake(ALICE_TOKEN), 0, "").identity, "alice");

    std::vector<json> reloads;
    for (const auto& line : auditLines()) {
        if (line.at("event") == "token_reload") {
            reloads.push_back(line);
        }
    }
    ASSERT_EQ(reloads.size(), 3u);
    EXPECT_EQ(reloads[0].at("result"), "ok");
    EXPECT_EQ(reloads[1].at("result"), "refused");
    EXPECT_NE(reloads[1].at("reason").get<std::string>().find("line 2"), std::string::npos);
}

TEST_F(AccessProtocolTest, IdentitiesHaveTheirOwnCounters) {
    SessionState a = startSession(ALICE_TOKEN);
    SessionState b = startSession(BOB_TOKEN);
    send(a, {{"type", "open"}, {"volume", "phantom-32x32x8"}});
    mProtocol->closed(b, mNow);
    const std::string text = mProtocol->identityMetricsText();
    EXPECT_NE(text.find("slabcast_identity_sessions{identity=\"alice\"} 1"), std::string::npos) << text;
    EXPECT_NE(text.find("slabcast_identity_sessions{identity=\"bob\"} 0"), std::string::npos) << text;
    EXPECT_NE(text.find("slabcast_identity_sessions_total{identity=\"bob\"} 1"), std::string::npos) << text;
    EXPECT_NE(text.find("slabcast_identity_opens_total{identity=\"alice\"} 1"), std::string::npos) << text;
    EXPECT_NE(text.find("slabcast_audit_available 1"), std::string::npos) << text;
}

}  // namespace
}  // namespace slabcast::net
