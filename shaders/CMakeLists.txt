# Shaders are files here, embedded into the binaries at build time (slabcast::shaders namespace).
file(GLOB SLABCAST_SHADER_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.vert ${CMAKE_CURRENT_SOURCE_DIR}/*.frag
     ${CMAKE_CURRENT_SOURCE_DIR}/*.glsl)
slabcast_embed_files(slabcast_shaders slabcast::shaders ${SLABCAST_SHADER_FILES})
add_library(slabcast::shaders ALIAS slabcast_shaders)
