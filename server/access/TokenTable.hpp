#pragma once
// The tokens a server accepts and the name each stands for (the session's identity in the audit log
// and the per-identity counters). Read from --token-file (lines of NAME:TOKEN; a bare TOKEN is named
// "default"; '#' comments and blank lines are skipped) or made from --token. Immutable once read, so
// any thread may use one; a reload (SIGHUP) builds a new table and swaps it in whole, and a file that
// fails to read leaves the old one in force.
//
// No message this class makes holds a token, whole or in part: errors name the file and the line
// number only.

#include <optional>
#include <string>
#include <vector>

#include "slabcast/proto/Result.hpp"

namespace slabcast::access {

struct TokenEntry {
    std::string name;   // [A-Za-z0-9_.@-], 1 to MAX_NAME_LENGTH characters, unique in the table
    std::string token;  // printable, no spaces, 1 to MAX_TOKEN_LENGTH characters, unique in the table
};

class TokenTable {
  public:
    static constexpr const char* DEFAULT_NAME = "default";
    static constexpr std::size_t MAX_NAME_LENGTH = 64;
    static constexpr std::size_t MAX_TOKEN_LENGTH = 256;  // the handshake's ?token= holds at most 511 bytes

    TokenTable() = default;  // no tokens: every client is admitted (loopback, or --allow-no-token)

    // One token named "default" (--token T).
    static TokenTable single(std::string token);
    // The text of a token file; `source` names it in errors ("--token-file /etc/x: line 3: ...").
    static proto::Result<TokenTable> parse(const std::string& text, const std::string& source);
    // Reads and parses a file, refusing one that others (not its owner or group) may read (the error names
    // the file, its mode and the chmod that fixes it) or that is not a regular file.
    static proto::Result<TokenTable> readFile(const std::string& path);

    bool empty() const { return mEntries.empty(); }
    std::size_t size() const { return mEntries.size(); }
    // The name of the token presented, compared in time independent of where it differs; nothing when
    // it matches none (or is empty).
    std::optional<std::string> identityOf(const std::string& presented) const;
    std::vector<std::string> names() const;

  private:
    std::vector<TokenEntry> mEntries;
};

}  // namespace slabcast::access
