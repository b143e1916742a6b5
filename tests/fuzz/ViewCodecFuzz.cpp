// The view codec (proto/ViewCodec): a partial view as JSON text (the CLI's --view, a message's body),
// applied to the schema's default view and written back; what it writes must read back the same.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include <nlohmann/json.hpp>

#include "slabcast/proto/ViewCodec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
    using namespace slabcast::proto;
    View view = View::defaults();
    if (!applyViewPatchText(view, std::string(reinterpret_cast<const char*>(data), size))) {
        return 0;
    }
    View again = View::defaults();
    if (!applyViewPatch(again, viewToJson(view)) || viewToJson(again) != viewToJson(view)) {
        std::abort();  // the codec cannot read back what it wrote
    }
    return 0;
}
