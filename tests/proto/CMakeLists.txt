slabcast_add_gtest(ViewCodecTest SOURCES ViewCodecTest.cpp LIBS slabcast::proto nlohmann_json::nlohmann_json LABELS unit protocol)
slabcast_add_gtest(GeometryTest SOURCES GeometryTest.cpp LIBS slabcast::proto LABELS unit)
