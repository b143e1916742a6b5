#pragma once
// What the server sends, checked against messages.json "messages.server": every field declared,
// none missing, each of its type and in its range (a full view for a field of type "view"). The one
// description of the replies: ServerRepliesMatchSchemaTest runs every kind the real server sends
// through it, and a reply that gains an undeclared field fails there. Pure functions, any thread.

#include <nlohmann/json_fwd.hpp>

#include "slabcast/proto/Result.hpp"

namespace slabcast::proto {

// Ok, or the first thing wrong, named by its path ("hello.volumes[0].dims: ...").
Result<void> checkServerMessage(const nlohmann::json& message);

}  // namespace slabcast::proto
