// The renderer options' choices (--filter, --texture-precision) are the ones messages.json
// "renderer_options" documents, in its order: the C++ table adds only each choice's help line.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "render/Backends.hpp"
#include "slabcast/proto/ProtocolDefinition.hpp"

namespace slabcast::render {
namespace {

std::vector<std::string> schemaValues(const char* option) {
    return proto::protocolDefinition()
        .at("renderer_options")
        .at(option)
        .at("values")
        .get<std::vector<std::string>>();
}

TEST(BackendsMatchSchema, FiltersAndPrecisionsAreTheSchemasChoices) {
    EXPECT_EQ(specNames(FILTERS), schemaValues("filter"));
    EXPECT_EQ(specNames(PRECISIONS), schemaValues("texture_precision"));
    EXPECT_EQ(
        std::string(FILTERS[0].name),
        proto::protocolDefinition().at("renderer_options").at("filter").at("default").get<std::string>());
    EXPECT_EQ(std::string(PRECISIONS[0].name), proto::protocolDefinition()
                                                   .at("renderer_options")
                                                   .at("texture_precision")
                                                   .at("default")
                                                   .get<std::string>());
}

}  // namespace
}  // namespace slabcast::render
