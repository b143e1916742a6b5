// The main of every GoogleTest suite here: gtest_main's, except that a run in which every test that ran
// was skipped (GTEST_SKIP: no GL backend, no nginx, no EGL device) exits 77, ctest's skip code
// (SKIP_RETURN_CODE in tests/CMakeLists.txt), so ctest reads it as "skipped", not "passed".

#include <cstdio>

#include <gtest/gtest.h>

int main(int argc, char** argv) {
    ::testing::InitGoogleTest(&argc, argv);
    const int failed = RUN_ALL_TESTS();
    const ::testing::UnitTest& run = *::testing::UnitTest::GetInstance();
    if (failed == 0 && run.test_to_run_count() > 0 && run.skipped_test_count() == run.test_to_run_count()) {
        std::printf("SKIP: all %d tests were skipped\n", run.skipped_test_count());
        return 77;
    }
    return failed;
}
