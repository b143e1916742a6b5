// Lazy volume residency through RenderService on fake renderers and a fake loader: a catalogue volume
// is loaded on its first open, kept in an LRU bounded by bytes (volumes a session has open are never
// dropped), loaded at start with preload; a load that fails answers the open with an error naming
// the file and the others are served.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "FakeRendering.hpp"

namespace slabcast::testing {
namespace {

constexpr uint64_t VOLUME_BYTES = 32 * 32 * 8 * 2;  // the fake loader's volumes

nlohmann::json entry(const nlohmann::json& volumes, const std::string& id) {
    for (const auto& v : volumes) {
        if (v.at("id") == id) {
            return v;
        }
    }
    return nullptr;
}

TEST(VolumeResidencyTest, ACatalogueVolumeIsLoadedOnItsFirstOpen) {
    ServiceHarness h(1, {{"a", true}, {"b", true}});
    ASSERT_TRUE(h.start());
    EXPECT_EQ(h.loadsOf("a"), 0);
    EXPECT_EQ(h.loadsOf("b"), 0);
    auto volumes = h.service->volumesJson();
    EXPECT_EQ(entry(volumes, "a").at("resident"), false);
    EXPECT_FALSE(entry(volumes, "a").contains("dims"));

    const uint64_t s = h.service->addSession();
    h.service->submit(s, ServiceHarness::request(0, 3, 1), false);
    auto d = h.next(s);
    ASSERT_TRUE(d && d->pair) << (d && d->error ? d->error->message : "nothing");
    EXPECT_EQ(ServiceHarness::levelOf(*d->pair), 3);
    EXPECT_EQ(h.loadsOf("a"), 1);
    EXPECT_EQ(h.loadsOf("b"), 0);
    volumes = h.service->volumesJson();
    EXPECT_EQ(entry(volumes, "a").at("resident"), true);
    EXPECT_EQ(entry(volumes, "a").at("dims"), nlohmann::json::array({32, 32, 8}));
    EXPECT_EQ(h.metrics.volumeLoads.load(), 1u);
    EXPECT_EQ(h.metrics.volumesResidentBytes.load(), VOLUME_BYTES);
    EXPECT_EQ(h.metrics.worker(0).residentBytes.load(), VOLUME_BYTES);
}

TEST(VolumeResidencyTest, TheLeastRecentlyUsedUnopenedVolumeIsEvicted) {
    session::RenderServiceOptions options;
    options.residentBudgetBytes = 2 * VOLUME_BYTES;
    ServiceHarness h(1, {{"a", true}, {"b", true}, {"c", true}}, options);
    ASSERT_TRUE(h.start());
    const uint64_t s1 = h.service->addSession();
    const uint64_t s2 = h.service->addSession();
    h.service->submit(s1, ServiceHarness::request(0, 1, 1), false);
    ASSERT_TRUE(h.next(s1)->pair);
    h.service->submit(s2, ServiceHarness::request(1, 2, 1), false);
    ASSERT_TRUE(h.next(s2)->pair);
    // s1 leaves a for c: three would be over the budget, and a is open no more.
    h.service->submit(s1, ServiceHarness::request(2, 3, 2), false);
    ASSERT_TRUE(h.next(s1)->pair);
    EXPECT_FALSE(h.service->store().resident(0));
    EXPECT_TRUE(h.service->store().resident(1));
    EXPECT_TRUE(h.service->store().resident(2));
    EXPECT_EQ(h.metrics.volumeEvictions.load(), 1u);
    EXPECT_EQ(h.metrics.volumesResidentBytes.load(), 2 * VOLUME_BYTES);
    // The worker lets go of its copy before its next render: its renderer is made again with b and c.
    h.service->submit(s2, ServiceHarness::request(1, 4, 2), true);
    ASSERT_TRUE(h.next(s2)->pair);
    EXPECT_EQ(h.metrics.worker(0).residentBytes.load(), 2 * VOLUME_BYTES);
    {
        std::lock_guard lock(h.log.mutex);
        EXPECT_EQ(h.log.made[0], 2);
    }
    // a again: loaded again; b and c are open, so nothing can go and the budget is exceeded until
    // a session leaves.
    const uint64_t s3 = h.service->addSession();
    h.service->submit(s3, ServiceHarness::request(0, 5, 1), false);
    auto d = h.next(s3);
    ASSERT_TRUE(d && d->pair);
    EXPECT_EQ(ServiceHarness::levelOf(*d->pair), 5);
    EXPECT_EQ(h.loadsOf("a"), 2);
    EXPECT_EQ(h.metrics.volumeEvictions.load(), 1u);
    EXPECT_EQ(h.metrics.volumesResidentBytes.load(), 3 * VOLUME_BYTES);
    h.service->removeSession(s2);  // b is open no more and the least recently used
    EXPECT_FALSE(h.service->store().resident(1));
    EXPECT_EQ(h.metrics.volumeEvictions.load(), 2u);
    EXPECT_EQ(h.metrics.volumesResidentBytes.load(), 2 * VOLUME_BYTES);
}

TEST(VolumeResidencyTest, AFailingLoadAnswersTheOpenWithAnErrorNamingTheFile) {
    ServiceHarness h(1, {{"good", true}, {"bad.nii", true}}, {}, {"bad.nii"});
    ASSERT_TRUE(h.start());
    const uint64_t bad = h.service->addSession();
    const uint64_t good = h.service->addSession();
    h.service->submit(bad, ServiceHarness::request(1, 1, 7), false);
    const auto e = h.nextError(bad, proto::ErrorCode::CorruptData);
    ASSERT_TRUE(e);
    EXPECT_NE(e->message.find("bad.nii: truncated pixel data"), std::string::npos) << e->message;
    EXPECT_EQ(e->message.find("/data/catalogue"), std::string::npos) << e->message;
    // The others are served.
    h.service->submit(good, ServiceHarness::request(0, 2, 1), false);
    auto g = h.next(good);
    ASSERT_TRUE(g && g->pair);
    // A view command of the failed volume is told again without another load; a new open tries again.
    h.service->submit(bad, ServiceHarness::request(1, 3, 8), true);
    auto d = h.next(bad);
    ASSERT_TRUE(d && d->error);
    EXPECT_EQ(h.loadsOf("bad.nii"), 1);
    h.service->submit(bad, ServiceHarness::request(1, 4, 9), false);
    d = h.next(bad);
    ASSERT_TRUE(d && d->error);
    EXPECT_EQ(h.loadsOf("bad.nii"), 2);
    EXPECT_EQ(h.metrics.volumeLoadFailures.load(), 2u);
    EXPECT_EQ(h.service->workersUp(), 1);
}

TEST(VolumeResidencyTest, PreloadLoadsTheCatalogueAtStart) {
    session::RenderServiceOptions options;
    options.preload = true;
    std::vector<std::string> warnings;
    options.warn = [&](const std::string& w) { warnings.push_back(w); };
    ServiceHarness h(1, {{"a", true}, {"b", true}, {"bad", true}}, options, {"bad"});
    ASSERT_TRUE(h.start());
    EXPECT_EQ(h.loadsOf("a"), 1);
    EXPECT_EQ(h.loadsOf("b"), 1);
    EXPECT_EQ(h.loadsOf("bad"), 1);
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("bad: truncated"), std::string::npos) << warnings[0];
    const uint64_t s = h.service->addSession();
    h.service->submit(s, ServiceHarness::request(1, 6, 1), false);
    ASSERT_TRUE(h.next(s)->pair);
    EXPECT_EQ(h.loadsOf("b"), 1);
}

TEST(VolumeResidencyTest, AVolumeNamedOnTheCommandLineMustLoadAtStart) {
    ServiceHarness h(1, {{"a", false}, {"missing", false}}, {}, {"missing"});
    auto started = h.start();
    ASSERT_FALSE(started);
    EXPECT_NE(started.error().message.find("missing"), std::string::npos) << started.error().message;
}

}  // namespace
}  // namespace slabcast::testing
