#pragma once
// How a field's allowed values read in an error message ("one of \"mip\" \"minip\"", "one of 1 2 4"):
// one wording for the view's fields (ViewCodec) and every other message's (MessageCodec), so that a
// client sees the same text whichever codec refused its value.

#include <string>

namespace slabcast::proto::detail {

template <typename Values, typename Format>
std::string oneOfText(const Values& values, Format format) {
    std::string s = "one of";
    for (const auto& v : values) {
        s += " " + format(v);
    }
    return s;
}

inline std::string quoted(const std::string& name) {
    return "\"" + name + "\"";
}

}  // namespace slabcast::proto::detail
