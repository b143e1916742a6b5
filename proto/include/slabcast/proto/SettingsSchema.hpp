#pragma once
// The settings message's fields as messages.json "messages.client.settings" declares them: each
// one's type, range and default. The server's defaults (session/StreamSettings), the command line's
// choices and ranges (slabcast-server, slabcast-view), and the rule that a fixed knob clears the
// targets all come from here. Thread-safe: read once from the embedded schema.

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace slabcast::proto {

struct SettingSpec {
    std::string name;
    std::string type;  // enum | integer | number | boolean
    std::string doc;
    nlohmann::json defaultValue;  // null: unset (a target)
    double min = 0;               // integer and number, when hasRange
    double max = 0;
    bool hasRange = false;
    bool nullable = false;
    std::vector<std::string> names;    // enum
    std::vector<int> allowedIntegers;  // integer with "values"
    bool fixedKnob = false;            // a fixed interactive setting: without a target, clears the targets
    bool target = false;               // an adaptive target (interactive_target_ms, max_error_counts)
};

// Every field but seq, in file order.
const std::vector<SettingSpec>& settingSpecs();
// Throws std::out_of_range for a name the schema does not define (a bug in the caller).
const SettingSpec& settingSpec(std::string_view name);

// Whether a settings message, or a command line, that names these fields (present(name)) sets a
// fixed knob without a target, and so clears the targets.
bool clearsTargets(const std::function<bool(std::string_view)>& present);

}  // namespace slabcast::proto
