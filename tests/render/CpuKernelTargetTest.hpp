#pragma once
// The fixture of the CPU renderer's tests that run on every kernel target (RefinedRenderTest,
// SliceKnotsTest, WindowCullingTest): the parameter names the target ("best", "avx2", "sse4",
// "scalar"), forced for the test and restored after it; a target this CPU lacks skips the test.

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <utility>

#include "render/cpu/CpuRenderer.hpp"
#include "render/cpu/RayCastKernel.hpp"

namespace slabcast::rendertest {

class CpuKernelTargetTest : public ::testing::TestWithParam<std::string> {
  protected:
    // Forces the target and makes a two-thread renderer holding `volume`; call from SetUp.
    void startWith(std::shared_ptr<const volume::Volume> volume) {
        if (GetParam() != "best") {
            mForced = true;
            if (!render::cpu::forceKernelTarget(GetParam())) {
                GTEST_SKIP() << "kernel target " << GetParam() << " is not available here";
            }
        }
        mRenderer = std::make_unique<render::cpu::CpuRenderer>(2);
        auto id = mRenderer->addVolume(std::move(volume));
        ASSERT_TRUE(id);
        mId = *id;
    }
    void TearDown() override {
        if (mForced) {
            EXPECT_TRUE(render::cpu::forceKernelTarget("best"));
        }
    }

    payload::StereoPair renderIt(const proto::View& v, render::RenderOptions o,
                                 render::RenderStats* stats = nullptr) {
        auto pair = mRenderer->render(mId, v, o, stats);
        EXPECT_TRUE(pair) << (pair ? "" : pair.error().message);
        return pair ? std::move(pair).value() : payload::StereoPair{};
    }

    std::unique_ptr<render::cpu::CpuRenderer> mRenderer;
    int mId = 0;
    bool mForced = false;
};

// INSTANTIATE_TEST_SUITE_P(Targets, Suite, CPU_KERNEL_TARGETS, kernelTargetName).
inline const auto CPU_KERNEL_TARGETS = ::testing::Values("best", "avx2", "sse4", "scalar");
inline std::string kernelTargetName(const ::testing::TestParamInfo<std::string>& i) {
    return i.param;
}

}  // namespace slabcast::rendertest
