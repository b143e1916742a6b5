# The helpers every test that runs the real server shares: ServerProcess (slabcast-server on a free
# loopback port, --port 0 and its readiness line), TestClient (a websocket client on the clients'
# own client/connection), HandshakeStorm and IntegrationSupport.hpp (the phantom ids and the
# open-a-session steps). The integration, connection, deploy and e2e tests link it.
add_library(slabcast_test_net STATIC HandshakeStorm.cpp ServerProcess.cpp TestClient.cpp)
target_include_directories(slabcast_test_net PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(slabcast_test_net
  PUBLIC slabcast::proto slabcast::connection slabcast::load GTest::gtest nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE slabcast_warnings)
target_compile_definitions(slabcast_test_net PUBLIC SLABCAST_SERVER_PATH="$<TARGET_FILE:slabcast-server>"
                                                    SLABCAST_LOAD_PATH="$<TARGET_FILE:slabcast-load>")
