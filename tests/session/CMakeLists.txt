slabcast_add_gtest(QualityLadderTest SOURCES QualityLadderTest.cpp LIBS slabcast::session LABELS unit)
