// The catalogue's ids: the phantom's spec, else opaque (no file or folder name in them, which may
// be a patient's) and the same on every server that mounts the catalogue, anywhere; catalog.json
// gives entries ids and display names of its own, and a malformed one is an error.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "ScratchDir.hpp"
#include "session/Catalog.hpp"

namespace slabcast::session {
namespace {

namespace fs = std::filesystem;

class CatalogTest : public ::testing::Test {
  protected:
    void SetUp() override {
        for (const char* mount : {"a", "b"}) {
            fs::create_directories(mDir / mount / "SMITH_JOHN_19700101");
            std::ofstream(mDir / mount / "DOE_JANE.nii.gz") << "not read by listing";
        }
    }

    Catalog list(const std::string& dir, std::vector<std::string>* warnings = nullptr) const {
        auto c = Catalog::list({}, (mDir / dir).string(), [&](const std::string& w) {
            if (warnings) {
                warnings->push_back(w);
            }
        });
        EXPECT_TRUE(c.hasValue()) << (c ? "" : c.error().message);
        return c ? c.value() : Catalog{};
    }

    slabcast::testing::ScratchDir mScratch{"catalog"};
    const fs::path mDir = mScratch.path();
};

TEST_F(CatalogTest, ThePhantomsIdIsItsSpec) {
    auto c = Catalog::list({"phantom", "phantom:64x64x16"}, "", {});
    ASSERT_TRUE(c.hasValue());
    EXPECT_EQ(c->entries()[0].id, "phantom");
    EXPECT_EQ(c->entries()[1].id, "phantom-64x64x16");
}

TEST_F(CatalogTest, AFilesIdIsOpaqueAndItsNameIsTheDisplayName) {
    const Catalog c = list("a");
    ASSERT_EQ(c.entries().size(), 2u);
    for (const auto& e : c.entries()) {
        EXPECT_EQ(e.id.size(), 13u) << e.id;
        EXPECT_EQ(e.id[0], 'v');
        EXPECT_EQ(e.id.find("smith"), std::string::npos);
        EXPECT_EQ(e.id.find("doe"), std::string::npos);
    }
    EXPECT_EQ(c.entries()[0].name, "DOE_JANE");
    EXPECT_EQ(c.entries()[1].name, "SMITH_JOHN_19700101");
    EXPECT_NE(c.entries()[0].id, c.entries()[1].id);
}

TEST_F(CatalogTest, IdsAreTheSameWhereverTheCatalogueIsMounted) {
    const Catalog a = list("a");
    const Catalog b = list("b");
    ASSERT_EQ(a.entries().size(), b.entries().size());
    for (std::size_t i = 0; i < a.entries().size(); ++i) {
        EXPECT_EQ(a.entries()[i].id, b.entries()[i].id) << "routing by ?volume= needs one id per volume";
    }
    auto named = Catalog::list({(mDir / "a" / "DOE_JANE.nii.gz").string()}, "", {});
    ASSERT_TRUE(named.hasValue());
    EXPECT_EQ(named->entries()[0].id.find("doe"), std::string::npos) << "--volume FILE: opaque too";
    EXPECT_EQ(named->entries()[0].name, "DOE_JANE");
}

TEST_F(CatalogTest, CatalogJsonGivesIdsAndDisplayNames) {
    std::ofstream(mDir / "a" / Catalog::CATALOG_FILE)
        << R"({"volumes": {"SMITH_JOHN_19700101": {"id": "chest-01", "name": "Chest CT, follow-up"},
                           "DOE_JANE.nii.gz": {"name": "Brain MRI"}}})";
    std::vector<std::string> warnings;
    const Catalog c = list("a", &warnings);
    ASSERT_EQ(c.entries().size(), 2u) << "catalog.json is no volume";
    EXPECT_TRUE(warnings.empty()) << warnings.front();
    EXPECT_EQ(c.entries()[0].name, "Brain MRI");
    EXPECT_EQ(c.entries()[0].id, list("b").entries()[0].id) << "no id given: the opaque one";
    EXPECT_EQ(c.entries()[1].id, "chest-01");
    EXPECT_EQ(c.entries()[1].name, "Chest CT, follow-up");
    EXPECT_EQ(c.find("chest-01"), 1);
}

TEST_F(CatalogTest, AMalformedCatalogJsonIsAnError) {
    for (const char* text :
         {"{not json", R"({"volumes": {"DOE_JANE.nii.gz": {"id": "Has Spaces"}}})",
          R"({"volumes": {"DOE_JANE.nii.gz": {"id": "x"}, "SMITH_JOHN_19700101": {"id": "x"}}})",
          R"({"volumes": {"DOE_JANE.nii.gz": {"name": ""}}})"}) {
        std::ofstream(mDir / "a" / Catalog::CATALOG_FILE) << text;
        auto c = Catalog::list({}, (mDir / "a").string(), {});
        ASSERT_FALSE(c.hasValue()) << text;
        EXPECT_NE(c.error().message.find("catalog.json"), std::string::npos) << c.error().message;
    }
}

}  // namespace
}  // namespace slabcast::session
