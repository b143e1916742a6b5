# The browser client needs no build; this only assembles its web root in the build tree, so that
# slabcast-server --web-root <build>/web serves the page together with the protocol definition it
# reads (proto/messages.json, and proto/js when present) from the one source, never a copy in git.
file(GLOB_RECURSE web_files CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
  *.html *.js *.mjs *.css *.wasm *.LICENSE.txt)
file(GLOB_RECURSE proto_js CONFIGURE_DEPENDS RELATIVE ${CMAKE_SOURCE_DIR}/proto ${CMAKE_SOURCE_DIR}/proto/js/*.js
  ${CMAKE_SOURCE_DIR}/proto/js/*.mjs)
set(SLABCAST_WEB_ROOT ${CMAKE_BINARY_DIR}/web CACHE INTERNAL "The assembled browser client")
# js/interaction.js: the interaction constants shared with slabcast-view, from proto/interaction.json.
include(InteractionConstants)
slabcast_interaction_constants(JS ${SLABCAST_WEB_ROOT}/js/interaction.js)

set(outputs)
foreach(f IN LISTS web_files)
  list(APPEND sources ${CMAKE_CURRENT_SOURCE_DIR}/${f})
  list(APPEND outputs ${SLABCAST_WEB_ROOT}/${f})
endforeach()
foreach(f IN LISTS proto_js ITEMS messages.json)
  list(APPEND sources ${CMAKE_SOURCE_DIR}/proto/${f})
  list(APPEND outputs ${SLABCAST_WEB_ROOT}/proto/${f})
endforeach()
foreach(src dst IN ZIP_LISTS sources outputs)
  add_custom_command(OUTPUT ${dst} COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src} ${dst} DEPENDS ${src}
    COMMENT "web root: ${dst}" VERBATIM)
endforeach()
add_custom_target(slabcast-web ALL DEPENDS ${outputs})
