// The token file: NAME:TOKEN lines, bare tokens named default, comments; each malformed line, a
// duplicate name or token, and a file others may read is refused with the line number or the mode,
// and no message ever holds a token.

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "access/TokenTable.hpp"

namespace slabcast::access {
namespace {

namespace fs = std::filesystem;

constexpr const char* SECRET = "Zq8-secret-token-4711";

TEST(TokenTable, ReadsNamesTokensCommentsAndABareDefault) {
    auto t = TokenTable::parse(
        "# reading room tokens\n\n  alice : tok-a  \nbob:tok-b\r\n" + std::string(SECRET) + "\n", "test");
    ASSERT_TRUE(t.hasValue()) << t.error().message;
    EXPECT_EQ(t->size(), 3u);
    EXPECT_EQ(t->identityOf("tok-a"), "alice");
    EXPECT_EQ(t->identityOf("tok-b"), "bob");
    EXPECT_EQ(t->identityOf(SECRET), TokenTable::DEFAULT_NAME);
    EXPECT_FALSE(t->identityOf("tok-"));
    EXPECT_FALSE(t->identityOf("tok-aa"));
    EXPECT_FALSE(t->identityOf(""));
    EXPECT_EQ(t->names(), (std::vector<std::string>{"alice", "bob", "default"}));
}

TEST(TokenTable, ATokenMayHoldColonsAfterTheName) {
    auto t = TokenTable::parse("svc:a:b:c\n", "test");
    ASSERT_TRUE(t.hasValue());
    EXPECT_EQ(t->identityOf("a:b:c"), "svc");
}

TEST(TokenTable, RefusesMalformedLinesWithTheirNumberAndNeverTheToken) {
    struct Case {
        std::string text;
        std::string expected;
    };
    const std::string s = SECRET;
    for (const Case& c : std::vector<Case>{
             {"alice:tok-a\n:" + s + "\n", "test: line 2: a name must be"},
             {"# c\nal ice:" + s + "\n", "test: line 2: a name must be"},
             {"alice:\n", "test: line 1: the token of alice must be"},
             {"alice:" + s + " x\n", "test: line 1: the token of alice must be"},
             {"alice:" + s + "\n\nalice:other\n", "test: line 3: the name alice is given twice"},
             {"alice:" + s + "\nbob:" + s + "\n", "test: line 2: the token of bob is an earlier line's too"},
             {s + "\nanother-bare-token\n", "test: line 2: the name default is given twice"},
             {"# only comments\n\n", "test: holds no token"},
             {"svc:" + std::string(300, 'x') + "\n", "test: line 1: the token of svc must be 1 to 256"},
         }) {
        auto t = TokenTable::parse(c.text, "test");
        ASSERT_FALSE(t.hasValue()) << c.text;
        EXPECT_EQ(t.error().message.rfind(c.expected, 0), 0u) << t.error().message;
        EXPECT_EQ(t.error().message.find(s), std::string::npos)
            << "a token in an error: " << t.error().message;
        EXPECT_EQ(t.error().message.find("Zq8"), std::string::npos) << "part of a token in an error";
    }
}

class TokenFileTest : public ::testing::Test {
  protected:
    void SetUp() override {
        mDir = fs::temp_directory_path() / ("slabcast-tokens-" + std::to_string(::getpid()));
        fs::create_directories(mDir);
    }
    void TearDown() override { fs::remove_all(mDir); }
    fs::path write(const std::string& text, fs::perms perms) {
        const fs::path p = mDir / "tokens";
        std::ofstream(p) << text;
        fs::permissions(p, perms);
        return p;
    }
    fs::path mDir;
};

TEST_F(TokenFileTest, ReadsAFileOnlyItsOwnerAndGroupMayRead) {
    const auto path =
        write("alice:tok-a\n", fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
    auto t = TokenTable::readFile(path.string());
    ASSERT_TRUE(t.hasValue()) << t.error().message;
    EXPECT_EQ(t->identityOf("tok-a"), "alice");
}

TEST_F(TokenFileTest, RefusesAFileOthersMayReadNamingItAndItsMode) {
    const auto path = write("alice:" + std::string(SECRET) + "\n",
                            fs::perms::owner_read | fs::perms::owner_write | fs::perms::others_read);
    auto t = TokenTable::readFile(path.string());
    ASSERT_FALSE(t.hasValue());
    EXPECT_NE(t.error().message.find(path.string()), std::string::npos) << t.error().message;
    EXPECT_NE(t.error().message.find("mode 0604"), std::string::npos) << t.error().message;
    EXPECT_EQ(t.error().message.find(SECRET), std::string::npos);
}

TEST_F(TokenFileTest, RefusesAMissingFileAndAFolder) {
    EXPECT_FALSE(TokenTable::readFile((mDir / "none").string()).hasValue());
    auto folder = TokenTable::readFile(mDir.string());
    ASSERT_FALSE(folder.hasValue());
    EXPECT_NE(folder.error().message.find("not a regular file"), std::string::npos);
}

TEST_F(TokenFileTest, AMalformedLineInAFileNamesTheFileAndTheLine) {
    const auto path = write("alice:tok-a\nbob tok-b\n", fs::perms::owner_read | fs::perms::owner_write);
    auto t = TokenTable::readFile(path.string());
    ASSERT_FALSE(t.hasValue());
    EXPECT_EQ(t.error().message.rfind("token file " + path.string() + ": line 2: ", 0), 0u)
        << t.error().message;
}

}  // namespace
}  // namespace slabcast::access
