#pragma once
// Client control messages, checked against proto/messages.json "messages.client": each type's fields
// with their type, whether required, and their range. The browser's codec (proto/js) reads the same
// section, and the conformance vectors (proto/vectors) hold both to the same answers.
// Thread-safe: the schema is parsed once, on first use.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "slabcast/proto/Result.hpp"
#include "slabcast/proto/View.hpp"

namespace slabcast::proto {

struct ClientMessage {
    std::string type;     // a type messages.json defines
    nlohmann::json body;  // the whole object, every named field checked; unknown fields left in
    std::optional<uint32_t> seq;
};

// Parses and checks one text message. `seq` receives the message's seq as soon as it is readable
// (also when a later check fails), so that an error reply can carry it.
// bad_json: not JSON (or not UTF-8); bad_message: nested deeper than 32 levels (checked before
// parsing), not an object, no string type, a required field missing; unknown_type; bad_field: a field of the
// wrong type; out_of_range.
Result<ClientMessage> parseClientMessage(std::string_view text, std::optional<uint32_t>& seq);

// Applies a checked "view" message to a view: its preset's window first, then its partial view.
// Nothing changes unless all of it is valid.
Result<void> applyViewCommand(View& view, const ClientMessage& message);

// {"type": "error", "code": ..., "message": ..., "seq": ...} (seq only when known).
nlohmann::json errorMessage(const Error& error, std::optional<uint32_t> seq);

}  // namespace slabcast::proto
