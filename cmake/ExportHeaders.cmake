# slabcast_export_headers(<target> <folder>)
# The server's libraries name their headers by folder ("render/Renderer.hpp", "volume/Volume.hpp").
# Exporting server/ for that put every server header on the path of whoever linked any server
# library, so a missing link went unnoticed. Instead each library exports a folder of the build tree
# that holds one link, named <folder>, to its own source folder: a dependent sees the headers of the
# libraries it links and no others, and the includes keep their spelling. Libraries of one folder
# (slabcast_volume and slabcast_volume_dicom) share its link, so a header has one path.
function(slabcast_export_headers target folder)
  set(dir ${CMAKE_BINARY_DIR}/exported-headers/${folder})
  file(MAKE_DIRECTORY ${dir})
  file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR} ${dir}/${folder} SYMBOLIC)
  target_include_directories(${target} PUBLIC ${dir})
endfunction()
