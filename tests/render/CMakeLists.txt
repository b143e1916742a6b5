# The float64 reference renderer against closed-form expectations, and the extremes of every field.
slabcast_add_gtest(ReferenceRendererTest SOURCES ReferenceRendererTest.cpp LIBS slabcast::render LABELS render)
slabcast_add_gtest(ReferenceExtremesTest SOURCES ReferenceExtremesTest.cpp LIBS slabcast::render LABELS render)
# Every renderer (GL on EGL and OSMesa and its variants, CPU and its kernel targets) against the
# float64 reference on generated volumes, one suite over one list of renderers (Mesa llvmpipe in CI).
slabcast_add_gtest(RendererConformanceTest SOURCES RendererConformanceTest.cpp ConformanceViews.cpp LIBS slabcast::render
                   LABELS render TIMEOUT 600)
# What only GL has (names, flags, limits, EGL platforms, shader errors) and the factory.
slabcast_add_gtest(GlRendererTest SOURCES GlRendererTest.cpp ConformanceViews.cpp LIBS slabcast::render LABELS render TIMEOUT 300)
# --backend auto's choice on fake candidates and a fake clock, then the real probe.
slabcast_add_gtest(BackendProbeTest SOURCES BackendProbeTest.cpp LIBS slabcast::render LABELS render TIMEOUT 120)
# The factory's EGL -> OSMesa fallback: glvnd pointed at no EGL vendor makes EGL fail as it does on a
# machine without one.
add_test(NAME GlAutoFallbackTest COMMAND GlRendererTest --gtest_filter=RendererFactoryTest.AutoFallsBackToOsMesaWhenEglFails)
set_tests_properties(GlAutoFallbackTest PROPERTIES LABELS render TIMEOUT 120
                     ENVIRONMENT "SLABCAST_TEST_NO_EGL=1;__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent/egl_vendor.json")
slabcast_add_gtest(ProjectionCacheTest SOURCES ProjectionCacheTest.cpp LIBS slabcast::render LABELS unit render)
slabcast_add_gtest(WindowMapTest SOURCES WindowMapTest.cpp LIBS slabcast::render LABELS unit render)

# The EGL device platform (a GPU). Not a gtest: it exits 77, ctest's skip code, where there is no
# EGL device that is a GPU, so a CI without one reads "skipped", not "passed".
add_executable(GlDeviceTest GlDeviceTest.cpp)
target_link_libraries(GlDeviceTest PRIVATE slabcast::render slabcast_warnings)
target_include_directories(GlDeviceTest PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
add_test(NAME GlDeviceTest COMMAND GlDeviceTest)
set_tests_properties(GlDeviceTest PROPERTIES LABELS gpu TIMEOUT 300 SKIP_RETURN_CODE 77)
# The GL cast's screen rectangle against a per-pixel walk of the slab's planes (no GL).
slabcast_add_gtest(SlabScreenRectTest SOURCES SlabScreenRectTest.cpp LIBS slabcast::render LABELS unit render)
# The CPU renderer's adaptive refinement against its own accurate render (exact where it casts).
slabcast_add_gtest(RefinedRenderTest SOURCES RefinedRenderTest.cpp LIBS slabcast::render LABELS unit render TIMEOUT 300)
slabcast_add_gtest(SliceKnotsTest SOURCES SliceKnotsTest.cpp LIBS slabcast::render LABELS unit render TIMEOUT 300)
slabcast_add_gtest(WindowCullingTest SOURCES WindowCullingTest.cpp LIBS slabcast::render LABELS unit render TIMEOUT 300)
# The CPU renderer's brick skip: every conformance view the same bits with and without it.
slabcast_add_gtest(BrickSkipTest SOURCES BrickSkipTest.cpp ConformanceViews.cpp LIBS slabcast::render LABELS unit render TIMEOUT 600)
slabcast_add_gtest(FootprintScratchTest SOURCES FootprintScratchTest.cpp ConformanceViews.cpp LIBS slabcast::render LABELS unit render TIMEOUT 600)
slabcast_add_gtest(BackendsMatchSchemaTest SOURCES BackendsMatchSchemaTest.cpp LIBS slabcast::render LABELS unit TIMEOUT 60)
