// FaultInjection's spec and schedule: which render and encoding fail, on which worker, and that a
// lost context stays lost until the worker makes its renderer again.

#include <gtest/gtest.h>

#include "session/FaultInjection.hpp"

namespace slabcast::session {
namespace {

TEST(FaultInjection, EmptySpecIsNoFaults) {
    auto f = FaultInjection::parse("");
    ASSERT_TRUE(f.hasValue());
    EXPECT_FALSE(f.value()->any());
    EXPECT_EQ(f.value()->describe(), "none");
    for (int i = 0; i < 10; ++i) {
        EXPECT_FALSE(f.value()->beforeRender(0));
        EXPECT_FALSE(f.value()->beforeEncode());
    }
}

TEST(FaultInjection, BadSpecsNameTheItem) {
    for (const char* spec : {"context_lost", "context_lost=0", "context_lost=2@x", "context_lost=2x0",
                             "encode_failure=-1", "gpu_on_fire=1", "encode_failure=2,context_lost=q"}) {
        auto f = FaultInjection::parse(spec);
        ASSERT_FALSE(f.hasValue()) << spec;
        EXPECT_NE(f.error().message.find("SLABCAST_FAULTS: "), std::string::npos) << f.error().message;
    }
}

TEST(FaultInjection, ALostContextFailsEveryRenderOfItsWorkerUntilTheRendererIsMadeAgain) {
    auto parsed = FaultInjection::parse("context_lost=3@1");
    ASSERT_TRUE(parsed.hasValue());
    FaultInjection& f = *parsed.value();
    EXPECT_EQ(f.describe(), "worker 1 loses its context at render 3 (1 time(s))");
    EXPECT_FALSE(f.beforeRender(1));
    EXPECT_FALSE(f.beforeRender(1));
    for (int i = 0; i < 3; ++i) {
        auto e = f.beforeRender(1);
        ASSERT_TRUE(e);
        EXPECT_EQ(e->code, proto::ErrorCode::BackendError);
        EXPECT_TRUE(isContextLost(*e)) << e->message;
        EXPECT_FALSE(f.beforeRender(0)) << "another worker's context is fine";
    }
    f.rendererMade(1);
    for (int i = 0; i < 5; ++i) {
        EXPECT_FALSE(f.beforeRender(1)) << "lost once only";
    }
}

TEST(FaultInjection, AContextLostKTimesIsLostAgainAfterEachRemake) {
    auto parsed = FaultInjection::parse("context_lost=1x2");
    ASSERT_TRUE(parsed.hasValue());
    FaultInjection& f = *parsed.value();
    EXPECT_TRUE(f.beforeRender(0));
    f.rendererMade(0);
    EXPECT_TRUE(f.beforeRender(0));
    f.rendererMade(0);
    EXPECT_FALSE(f.beforeRender(0));
}

TEST(FaultInjection, TheNthEncodingFailsOnce) {
    auto parsed = FaultInjection::parse("encode_failure=2");
    ASSERT_TRUE(parsed.hasValue());
    FaultInjection& f = *parsed.value();
    EXPECT_FALSE(f.beforeEncode());
    auto e = f.beforeEncode();
    ASSERT_TRUE(e);
    EXPECT_FALSE(isContextLost(*e));
    EXPECT_FALSE(f.beforeEncode());
}

TEST(FaultInjection, RealContextLossesAreRecognised) {
    EXPECT_TRUE(
        isContextLost(proto::makeError(proto::ErrorCode::BackendError, "gl: render: GL_CONTEXT_LOST")));
    EXPECT_TRUE(
        isContextLost(proto::makeError(proto::ErrorCode::BackendError, "eglMakeCurrent: EGL_CONTEXT_LOST")));
    EXPECT_FALSE(
        isContextLost(proto::makeError(proto::ErrorCode::BackendError, "gl: render: GL_OUT_OF_MEMORY")));
}

}  // namespace
}  // namespace slabcast::session
