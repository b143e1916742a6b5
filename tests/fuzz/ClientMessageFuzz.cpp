// The client-message parser (proto/MessageCodec) and what the server does with a checked message:
// a view is applied to a session's view, settings to its stream settings. Any text a client sends.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

#include <nlohmann/json.hpp>

#include "session/StreamSettings.hpp"
#include "slabcast/proto/MessageCodec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    using namespace slabcast;
    std::optional<uint32_t> seq;
    auto message =
        proto::parseClientMessage(std::string_view(reinterpret_cast<const char*>(data), size), seq);
    if (!message) {
        // As the server sends it (StreamServer.cpp): the parser lets invalid UTF-8 through inside
        // strings and keys, and an error quoting them must still be sendable.
        (void)proto::errorMessage(message.error(), seq)
            .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
        return 0;
    }
    if (message->type == "view") {
        proto::View view;
        (void)proto::applyViewCommand(view, *message);
    } else if (message->type == "settings") {
        session::StreamSettings settings;
        session::applySettings(settings, message->body);
        (void)session::settingsToJson(settings).dump(-1, ' ', false,
                                                     nlohmann::json::error_handler_t::replace);
    }
    return 0;
}
