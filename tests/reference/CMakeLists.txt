slabcast_add_gtest(ReferenceRendererTest SOURCES ReferenceRendererTest.cpp LIBS slabcast::render LABELS render)
slabcast_add_gtest(ReferenceExtremesTest SOURCES ReferenceExtremesTest.cpp LIBS slabcast::render LABELS render)
