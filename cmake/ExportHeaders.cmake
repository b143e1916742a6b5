# slabcast_export_headers(<target> <folder> [PRIVATE <header> ...])
# The server's libraries name their headers by folder ("render/Renderer.hpp", "volume/Volume.hpp").
# Exporting server/ for that put every server header on the path of whoever linked any server
# library, so a missing link went unnoticed. Instead each library exports a folder of the build tree,
# exported-headers/<folder>/<folder>/, that holds one link per public header of its own source folder
# (every *.hpp there but the PRIVATE ones, which are named relative to the folder, e.g.
# "cpu/TbbHandOver.hpp"): a dependent sees the public headers of the libraries it links and no
# others, and the includes keep their spelling. The library itself also sees its private headers,
# through private-headers/<folder>/, which is not passed on. Libraries of one folder (slabcast_volume
# and slabcast_volume_dicom) pass the same PRIVATE list and share the links, so a header has one path.
# A header added to the folder is exported at the next build (the glob is CONFIGURE_DEPENDS).
function(slabcast_export_headers target folder)
  cmake_parse_arguments(E "" "" "PRIVATE" ${ARGN})
  set(public ${CMAKE_BINARY_DIR}/exported-headers/${folder})
  set(private ${CMAKE_BINARY_DIR}/private-headers/${folder})
  file(MAKE_DIRECTORY ${private})
  file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR} ${private}/${folder} SYMBOLIC)
  # A build folder configured before headers were exported one by one holds a link to the whole
  # source folder here: remove that link (only the link; file(REMOVE) does not follow it).
  if(IS_SYMLINK ${public}/${folder})
    file(REMOVE ${public}/${folder})
  endif()
  file(GLOB_RECURSE headers CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
       ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp)
  foreach(missing IN LISTS E_PRIVATE)
    if(NOT missing IN_LIST headers)
      message(FATAL_ERROR "slabcast_export_headers(${target}): no header ${missing} in ${CMAKE_CURRENT_SOURCE_DIR}")
    endif()
  endforeach()
  # Links left from an earlier configure whose header is gone or now private.
  file(GLOB_RECURSE linked LIST_DIRECTORIES false RELATIVE ${public}/${folder} ${public}/${folder}/*)
  foreach(header IN LISTS linked)
    if(NOT header IN_LIST headers OR header IN_LIST E_PRIVATE)
      file(REMOVE ${public}/${folder}/${header})
    endif()
  endforeach()
  foreach(header IN LISTS headers)
    if(NOT header IN_LIST E_PRIVATE)
      get_filename_component(dir ${public}/${folder}/${header} DIRECTORY)
      file(MAKE_DIRECTORY ${dir})
      file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/${header} ${public}/${folder}/${header} SYMBOLIC)
    endif()
  endforeach()
  target_include_directories(${target} PUBLIC ${public} PRIVATE ${private})
endfunction()
