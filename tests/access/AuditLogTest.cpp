// The audit log: whole JSON lines with time and seq; nothing lost when a write fails (kept, written
// in order once the file takes writes again), when the file is moved and reopened (SIGHUP), or when
// logrotate's copytruncate truncates it between two lines.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ScratchDir.hpp"
#include "access/AuditLog.hpp"

namespace slabcast::access {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::vector<json> readLines(const fs::path& path) {
    std::vector<json> out;
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) {
        out.push_back(json::parse(line));  // throws (fails the test) on a torn line
    }
    return out;
}

std::string readAll(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

class AuditLogTest : public ::testing::Test {
  protected:
    void SetUp() override { mPath = mDir / "audit.log"; }

    std::unique_ptr<AuditLog> openLog() {
        auto log = AuditLog::open(mPath.string());
        EXPECT_TRUE(log.hasValue()) << (log ? "" : log.error().message);
        return log ? std::move(log.value()) : nullptr;
    }
    static void record(AuditLog& log, int n) {
        ASSERT_TRUE(log.record({{"event", "open"}, {"n", n}}).hasValue());
    }
    // Every seq of 1..count in the files together (duplicates allowed, gaps not).
    static void expectEverySeq(const std::vector<fs::path>& files, uint64_t count) {
        std::set<uint64_t> seqs;
        for (const auto& f : files) {
            for (const auto& line : readLines(f)) {
                seqs.insert(line.at("seq").get<uint64_t>());
            }
        }
        ASSERT_EQ(seqs.size(), count);
        EXPECT_EQ(*seqs.begin(), 1u);
        EXPECT_EQ(*seqs.rbegin(), count);
    }

    slabcast::testing::ScratchDir mScratch{"audit"};
    const fs::path mDir = mScratch.path();
    fs::path mPath;
};

TEST(AuditTime, IsRfc3339UtcWithMilliseconds) {
    const auto t = std::chrono::system_clock::time_point{} + std::chrono::milliseconds(1798064103123);
    EXPECT_EQ(rfc3339Utc(t), "2026-12-23T22:15:03.123Z");
}

TEST_F(AuditLogTest, WritesOneWholeJsonLineAnEventWithTimeAndSeq) {
    auto log = openLog();
    ASSERT_TRUE(log);
    ASSERT_TRUE(log->record({{"event", "connect"}, {"identity", "alice"}, {"status", 101}}).hasValue());
    ASSERT_TRUE(log->record({{"event", "close"}, {"pairs_sent", 3}}).hasValue());
    const auto lines = readLines(mPath);
    ASSERT_EQ(lines.size(), 2u);
    EXPECT_EQ(lines[0].at("event"), "connect");
    EXPECT_EQ(lines[0].at("identity"), "alice");
    EXPECT_EQ(lines[0].at("seq"), 1);
    EXPECT_EQ(lines[1].at("seq"), 2);
    EXPECT_EQ(lines[1].at("pairs_sent"), 3);
    EXPECT_EQ(lines[0].at("time").get<std::string>().size(), std::string("2026-12-23T22:15:03.123Z").size());
    EXPECT_EQ(log->linesWritten(), 2u);
    EXPECT_EQ(fs::status(mPath).permissions() & (fs::perms::group_all | fs::perms::others_all),
              fs::perms::none)
        << "the audit log is made readable by its owner only";
}

TEST_F(AuditLogTest, AppendsToAnExistingLog) {
    std::ofstream(mPath) << "{\"seq\":0,\"event\":\"earlier\"}\n";
    auto log = openLog();
    record(*log, 1);
    EXPECT_EQ(readLines(mPath).size(), 2u);
}

TEST_F(AuditLogTest, AFailedWriteIsKeptAndWrittenInOrderOnceTheFileTakesWritesAgain) {
    fs::create_symlink("/dev/full", mPath);  // every write fails: ENOSPC
    auto log = openLog();
    ASSERT_TRUE(log);
    auto failed = log->record({{"event", "connect"}});
    ASSERT_FALSE(failed.hasValue());
    EXPECT_NE(failed.error().message.find("No space left"), std::string::npos) << failed.error().message;
    EXPECT_NE(log->unavailableReason().find(mPath.string()), std::string::npos);
    EXPECT_FALSE(log->record({{"event", "connect"}}).hasValue());
    EXPECT_FALSE(log->retry().hasValue());
    // The disk has room again (here: the path is a file again) and the log is reopened (SIGHUP).
    fs::remove(mPath);
    ASSERT_TRUE(log->reopen().hasValue());
    EXPECT_EQ(log->unavailableReason(), "");
    record(*log, 3);
    const auto lines = readLines(mPath);
    ASSERT_EQ(lines.size(), 3u);
    for (std::size_t i = 0; i < lines.size(); ++i) {
        EXPECT_EQ(lines[i].at("seq"), i + 1) << "kept lines come first, in order";
    }
}

TEST_F(AuditLogTest, MoveAndReopenLosesNoLine) {
    auto log = openLog();
    for (int i = 0; i < 5; ++i) {
        record(*log, i);
    }
    fs::rename(mPath, mDir / "audit.log.1");
    record(*log, 5);  // before the SIGHUP: still the moved file's
    ASSERT_TRUE(log->reopen().hasValue());
    for (int i = 6; i < 9; ++i) {
        record(*log, i);
    }
    EXPECT_EQ(readLines(mDir / "audit.log.1").size(), 6u);
    EXPECT_EQ(readLines(mPath).size(), 3u);
    expectEverySeq({mDir / "audit.log.1", mPath}, 9);
}

TEST_F(AuditLogTest, CopyTruncateLosesNoLineWrittenBetweenTheCopyAndTheTruncation) {
    auto log = openLog();
    for (int i = 0; i < 4; ++i) {
        record(*log, i);
    }
    // logrotate copytruncate: copy, then truncate. A line written between the two is in neither.
    fs::copy_file(mPath, mDir / "audit.log.1");
    record(*log, 4);
    fs::resize_file(mPath, 0);
    record(*log, 5);
    const std::string after = readAll(mPath);
    EXPECT_EQ(after.find('\0'), std::string::npos) << "O_APPEND: no hole where the old end was";
    expectEverySeq({mDir / "audit.log.1", mPath}, 6);
    // Whole duplicate lines at most: identical text for one seq.
    std::set<std::string> distinct;
    std::size_t total = 0;
    for (const auto& f : {mDir / "audit.log.1", mPath}) {
        std::ifstream in(f);
        for (std::string line; std::getline(in, line); ++total) {
            distinct.insert(line);
        }
    }
    EXPECT_EQ(distinct.size(), 6u) << "a line written again is the same line";
    EXPECT_GE(total, 6u);
}

TEST_F(AuditLogTest, KeptLinesAreBoundedAndTheDroppedCounted) {
    fs::create_symlink("/dev/full", mPath);
    auto log = openLog();
    for (std::size_t i = 0; i < AuditLog::MAX_PENDING + 5; ++i) {
        (void)log->record({{"event", "connect"}});
    }
    EXPECT_EQ(log->linesDropped(), 5u);
}

}  // namespace
}  // namespace slabcast::access
