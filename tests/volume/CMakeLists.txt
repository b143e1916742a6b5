slabcast_add_gtest(ChestPhantomTest SOURCES ChestPhantomTest.cpp LIBS slabcast::volume LABELS unit)
