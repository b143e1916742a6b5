#pragma once
// The parts of proto/messages.json that are data rather than checks: the websocket endpoint, the pair
// encodings, the named window presets and the server limits with their defaults and ranges. Parsed
// once from the embedded copy of messages.json on first use; immutable afterwards, so any thread may
// call these.

#include <chrono>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "slabcast/proto/Result.hpp"

namespace slabcast::proto {

// The whole parsed messages.json.
const nlohmann::json& protocolDefinition();

int protocolVersion();

// The least time between two keyframes a client may ask for (messages.client.keyframe's
// keyframe_interval_ms): the server answers at most one request an interval, a client asks no more.
std::chrono::milliseconds keyframeInterval();

// "/stream", "slabcast", how a token travels, and the query parameter naming the volume (for routers).
struct Endpoint {
    std::string path;
    std::string subprotocol;
    std::string tokenQueryParameter;
    std::string tokenSubprotocolPrefix;
    std::string volumeQueryParameter;
    int reconnectFirstMs = 0;  // a lost connection's first wait, doubling to reconnectMaxMs
    int reconnectMaxMs = 0;
};
const Endpoint& endpoint();

// The wire ids are the enum values (messages.json "encodings" ids; never renumbered).
enum class Encoding : int { Raw = 0, Zstd = 1, ZstdDelta = 2, Png = 3, Jpeg = 4, H264 = 5, JpegLs = 6 };
inline constexpr int ENCODING_COUNT = 7;

std::string_view encodingName(Encoding encoding);
// Every encoding's name, in id order (messages.json "encodings"): the CLIs' --encoding choices.
const std::vector<std::string>& encodingNames();
std::optional<Encoding> encodingFromName(std::string_view name);
std::optional<Encoding> encodingFromId(int id);
bool encodingIsLossless(Encoding encoding);

// A named starting point of a reading: its window, and for some a projection mode and a slab
// thickness (emphysema: a thin MinIP; angio: a thick MIP) that it sets too.
struct WindowPreset {
    std::string name;
    double level = 0;                   // HU
    double width = 0;                   // HU
    std::optional<std::string> mode;    // "mip", "minip" or "mean"; empty: the mode is kept
    std::optional<double> thicknessMm;  // empty: the slab is kept
};
// The partial view (messages.json "view") a preset stands for: {"window": ..., ["mode"], ["slab"]},
// applied with applyViewPatch wherever a preset is applied (server, clients), so all agree.
nlohmann::json presetViewPatch(const WindowPreset& preset);
const std::vector<WindowPreset>& windowPresets();
std::optional<WindowPreset> findWindowPreset(std::string_view name);

// One server limit: its default and its allowed range (messages.json "limits").
struct LimitSpec {
    std::string name;
    double defaultValue = 0;
    double min = 0;
    double max = 0;
    std::string unit;
    std::string doc;
};
const std::vector<LimitSpec>& limitSpecs();
// The deepest array/object nesting a client message may have (messages.json "messages.max_json_depth").
int maxJsonDepth();
// Throws std::out_of_range for a name messages.json does not define (a bug, not input).
const LimitSpec& limitSpec(std::string_view name);
// Checks a configured value against its range; the error names the limit, its range and the value.
Result<void> checkLimit(std::string_view name, double value);

}  // namespace slabcast::proto
