#pragma once
// JSON <-> View, driven by the "view" section of proto/messages.json: every field's type and range
// is read from that file, so the documented range and the enforced one cannot disagree.
// Thread-safe: the schema is parsed once, on first use, and is immutable afterwards.

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "slabcast/proto/Result.hpp"
#include "slabcast/proto/View.hpp"

namespace slabcast::proto {

struct FieldSpec {
    std::string path;  // dotted, e.g. "window.level"
    std::string type;  // number | integer | enum | number_array
    std::string unit;
    std::string doc;
    double min = 0;
    double max = 0;
    bool nullable = false;
    int length = 0;                    // number_array only
    std::vector<std::string> names;    // enum only
    std::vector<int> allowedIntegers;  // integer with "values"
};

// Every leaf field of the view, in file order.
const std::vector<FieldSpec>& viewFieldSpecs();

// Applies a partial view object: only the fields it names change. On error the view is unchanged and
// the message names the field, its range and the value received. Unknown fields are ignored (the
// protocol's evolution rule) and listed in `ignored` when it is given.
Result<void> applyViewPatch(View& view, const nlohmann::json& patch,
                            std::vector<std::string>* ignored = nullptr);

// Parses JSON text and applies it (the CLI's --view).
Result<void> applyViewPatchText(View& view, const std::string& text,
                                std::vector<std::string>* ignored = nullptr);

// The full view as JSON, in the protocol's field names.
nlohmann::json viewToJson(const View& view);

}  // namespace slabcast::proto
