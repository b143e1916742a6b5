#include "access/TokenTable.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

namespace slabcast::access {

using proto::ErrorCode;
using proto::makeError;

namespace {

bool nameCharacter(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '.' || c == '@' || c == '-';
}

// Printable ASCII but space: a token travels in a URL argument, a subprotocol or a header.
bool tokenCharacter(char c) {
    return c > ' ' && c < 127;
}

// Compares every byte of both (the longer one's length), so the time says nothing of where they
// differ; only the lengths' equality shows.
bool equalConstantTime(const std::string& a, const std::string& b) {
    unsigned char diff = a.size() == b.size() ? 0 : 1;
    const std::size_t n = std::max(a.size(), b.size());
    for (std::size_t i = 0; i < n; ++i) {
        const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
        const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
        diff |= static_cast<unsigned char>(x ^ y);
    }
    return diff == 0;
}

std::string trimmed(const std::string& s) {
    const auto b = s.find_first_not_of(" \t\r");
    if (b == std::string::npos) {
        return {};
    }
    const auto e = s.find_last_not_of(" \t\r");
    return s.substr(b, e - b + 1);
}

// One non-blank, non-comment line as an entry, or what is wrong with it (never quoting the token).
proto::Result<TokenEntry> parseLine(const std::string& line) {
    const auto colon = line.find(':');
    TokenEntry entry;
    if (colon == std::string::npos) {
        entry.name = TokenTable::DEFAULT_NAME;
        entry.token = line;
    } else {
        entry.name = trimmed(line.substr(0, colon));
        entry.token = trimmed(line.substr(colon + 1));
    }
    if (entry.name.empty() || entry.name.size() > TokenTable::MAX_NAME_LENGTH ||
        !std::all_of(entry.name.begin(), entry.name.end(), nameCharacter)) {
        return makeError(ErrorCode::BadField,
                         "a name must be 1 to " + std::to_string(TokenTable::MAX_NAME_LENGTH) +
                             " characters of A-Z a-z 0-9 _ . @ - (lines are NAME:TOKEN or a bare TOKEN)");
    }
    if (entry.token.empty() || entry.token.size() > TokenTable::MAX_TOKEN_LENGTH ||
        !std::all_of(entry.token.begin(), entry.token.end(), tokenCharacter)) {
        return makeError(ErrorCode::BadField, "the token of " + entry.name + " must be 1 to " +
                                                  std::to_string(TokenTable::MAX_TOKEN_LENGTH) +
                                                  " printable characters without spaces");
    }
    return entry;
}

}  // namespace

TokenTable TokenTable::single(std::string token) {
    TokenTable table;
    table.mEntries.push_back({DEFAULT_NAME, std::move(token)});
    return table;
}

proto::Result<TokenTable> TokenTable::parse(const std::string& text, const std::string& source) {
    TokenTable table;
    std::istringstream in(text);
    std::string raw;
    std::set<std::string> names;
    std::set<std::string> tokens;
    for (int number = 1; std::getline(in, raw); ++number) {
        const std::string line = trimmed(raw);
        if (line.empty() || line.front() == '#') {
            continue;
        }
        auto entry = parseLine(line);
        auto fail = [&](const std::string& why) {
            return makeError(ErrorCode::BadField, source + ": line " + std::to_string(number) + ": " + why);
        };
        if (!entry) {
            return fail(entry.error().message);
        }
        if (!names.insert(entry->name).second) {
            return fail("the name " + entry->name + " is given twice");
        }
        if (!tokens.insert(entry->token).second) {
            return fail("the token of " + entry->name +
                        " is an earlier line's too (each name needs its own)");
        }
        table.mEntries.push_back(std::move(entry.value()));
    }
    if (table.mEntries.empty()) {
        return makeError(ErrorCode::BadField,
                         source + ": holds no token (lines are NAME:TOKEN or a bare TOKEN)");
    }
    return table;
}

proto::Result<TokenTable> TokenTable::readFile(const std::string& path) {
    const std::string source = "token file " + path;
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) {
        return makeError(ErrorCode::NotFound, source + ": " + std::strerror(errno));
    }
    if (!S_ISREG(st.st_mode)) {
        return makeError(ErrorCode::BadField, source + ": not a regular file");
    }
    // Others (not the owner, not the group) may not touch it. The group may read: Kubernetes mounts a
    // Secret as root's with the pod's fsGroup (deploy/k8s: defaultMode 0440).
    if ((st.st_mode & S_IRWXO) != 0) {
        char mode[8];
        std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
        return makeError(ErrorCode::Unauthorized,
                         source + ": others may read or write it (mode " + mode + "); chmod o= " + path);
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        return makeError(ErrorCode::IoError, source + ": cannot be read");
    }
    std::ostringstream text;
    text << in.rdbuf();
    return parse(text.str(), source);
}

std::optional<std::string> TokenTable::identityOf(const std::string& presented) const {
    if (presented.empty()) {
        return std::nullopt;
    }
    // Every entry is compared, whichever matches, so the time does not say which name it was.
    std::optional<std::string> found;
    for (const auto& entry : mEntries) {
        if (equalConstantTime(presented, entry.token)) {
            found = entry.name;
        }
    }
    return found;
}

std::vector<std::string> TokenTable::names() const {
    std::vector<std::string> out;
    out.reserve(mEntries.size());
    for (const auto& entry : mEntries) {
        out.push_back(entry.name);
    }
    return out;
}

}  // namespace slabcast::access
