# Checks of deploy/: what a router needs from the server (/readyz, /stream?volume=), --config with
# the shipped configuration files, routing through Debian's nginx in front of three servers, the
# nginx configuration's syntax, the systemd unit, the Containerfiles and the Kubernetes manifests.
# The scripts exit 77 (skipped) when their tool is missing.
slabcast_add_gtest(VolumeUrlAndReadinessTest SOURCES VolumeUrlAndReadinessTest.cpp LIBS slabcast_test_net
  LABELS integration TIMEOUT 120)
add_dependencies(VolumeUrlAndReadinessTest slabcast-server)

slabcast_add_gtest(ConfigFileTest SOURCES ConfigFileTest.cpp LIBS slabcast_test_net LABELS integration TIMEOUT 120)
target_compile_definitions(ConfigFileTest PRIVATE SLABCAST_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(ConfigFileTest slabcast-server)

find_program(SLABCAST_NGINX nginx PATHS /usr/sbin /sbin)
if(SLABCAST_NGINX)
  slabcast_add_gtest(NginxRoutingTest SOURCES NginxRoutingTest.cpp NginxProcess.cpp
    LIBS slabcast_test_net slabcast::load LABELS integration TIMEOUT 180)
  target_compile_definitions(NginxRoutingTest PRIVATE SLABCAST_NGINX_PATH="${SLABCAST_NGINX}"
                                                      SLABCAST_NGINX_CONFIG_DIR="${CMAKE_SOURCE_DIR}/deploy/nginx")
  add_dependencies(NginxRoutingTest slabcast-server slabcast-load)
else()
  message(STATUS "nginx (nginx-light) not found: NginxRoutingTest is not registered")
endif()

add_test(NAME NginxConfigCheck COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check-nginx-config.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(NginxConfigCheck PROPERTIES LABELS "unit;static" TIMEOUT 60 SKIP_RETURN_CODE 77)

add_test(NAME SystemdUnitCheck
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check-systemd-unit.sh ${CMAKE_SOURCE_DIR} $<TARGET_FILE:slabcast-server>)
set_tests_properties(SystemdUnitCheck PROPERTIES LABELS unit TIMEOUT 60 SKIP_RETURN_CODE 77)

add_test(NAME ContainerfileCheck
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check-containerfiles.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(ContainerfileCheck PROPERTIES LABELS unit TIMEOUT 120 SKIP_RETURN_CODE 77)

# The manifests against the real schemas (npm kubernetes-models; `npm ci` here installs them).
find_program(SLABCAST_NODE node)
if(SLABCAST_NODE)
  add_test(NAME K8sManifestsCheck COMMAND ${SLABCAST_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/ValidateManifests.mjs
                                          ${CMAKE_SOURCE_DIR}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(K8sManifestsCheck PROPERTIES LABELS "unit;static" TIMEOUT 300 SKIP_RETURN_CODE 77)
else()
  message(STATUS "node not found: K8sManifestsCheck is not registered")
endif()

# The metric table against the server's /metrics text and the HPA manifest's names.
slabcast_add_gtest(MetricNamesTest SOURCES MetricNamesTest.cpp LIBS slabcast::session LABELS unit TIMEOUT 60)
target_compile_definitions(MetricNamesTest PRIVATE SLABCAST_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
